# Unit tests of densik_core. One executable so that the build links once; ctest lists each
# test case separately through gtest_discover_tests.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(densik_core_tests
  se2_test.cc
  manipulator_test.cc
  density_test.cc
  large_pages_test.cc
  map_io_test.cc
  rotated_grid_test.cc
  collision_test.cc
  sectors_test.cc
  solver_test.cc
  search_test.cc
  fewest_switches_test.cc
  transition_test.cc
  path_search_test.cc
  module_kinds_test.cc
  arm_model_test.cc
  density_memory_test.cc
  base_override_test.cc
  frame_memo_test.cc
)
# frame_memo_test.cc tests an internal header of the core.
target_include_directories(densik_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_link_libraries(densik_core_tests PRIVATE densik::core densik::io GTest::gtest GTest::gtest_main)
target_compile_definitions(densik_core_tests PRIVATE
  DENSIK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
gtest_discover_tests(densik_core_tests DISCOVERY_TIMEOUT 60)

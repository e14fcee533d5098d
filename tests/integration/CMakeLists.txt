# Integration tests of densik-server: in-process servers on ephemeral ports, driven through the
# generated stubs. One ctest per suite, so that a suite shares its server (and its density
# build) across its cases.
find_package(GTest REQUIRED)
find_package(OpenSSL REQUIRED)

add_executable(densik_integration_tests
  service_test.cc
  validation_test.cc
  startup_cache_test.cc
  shutdown_test.cc
  search_service_test.cc
  error_details_test.cc
  manipulator_files_test.cc
  fewest_switches_service_test.cc
  transition_service_test.cc
  solve_path_test.cc
)
target_link_libraries(densik_integration_tests PRIVATE
  densik::service densik::proto densik::core densik::io OpenSSL::Crypto GTest::gtest GTest::gtest_main)
target_compile_definitions(densik_integration_tests PRIVATE
  DENSIK_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/bench"
  DENSIK_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/manipulators"
  DENSIK_SERVER_BINARY="$<TARGET_FILE:densik-server>")
add_dependencies(densik_integration_tests densik-server)

densik_add_gtests(EXECUTABLE densik_integration_tests PREFIX integration
  NAMES ServiceTest ServiceMetricsTest ValidationTest StartupTest CacheTest ShutdownTest SearchServiceTest
        ErrorDetailsTest ManipulatorFilesTest ManipulatorFilesConfigTest MovingBaseTest
        FewestSwitchesServiceTest
  TIMEOUT 300 LABELS integration)

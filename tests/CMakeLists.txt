find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests of densik_core. One executable so that the build links once; ctest lists each
# test case separately through gtest_discover_tests.
add_executable(densik_core_tests
  unit/se2_test.cc
  unit/manipulator_test.cc
  unit/density_test.cc
  unit/large_pages_test.cc
  unit/map_io_test.cc
  unit/collision_test.cc
  unit/sectors_test.cc
  unit/solver_test.cc
  unit/search_test.cc
  unit/module_kinds_test.cc
  unit/arm_model_test.cc
  unit/density_memory_test.cc
)
target_link_libraries(densik_core_tests PRIVATE densik::core GTest::gtest GTest::gtest_main)
target_compile_definitions(densik_core_tests PRIVATE
  DENSIK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(densik_core_tests DISCOVERY_TIMEOUT 60)

add_subdirectory(io)

# densik_client, densik-cli and densik-loadtest against in-process servers.
if(DENSIK_BUILD_SERVER)
  add_subdirectory(client)
  add_subdirectory(server)
  add_subdirectory(replicas)
  add_subdirectory(security)
  add_subdirectory(reliability)
  add_subdirectory(wire)
endif()

# densik-sim end to end on a slice of the benchmark, every variant, with the JSON report and the
# trade-off plot (whose label placement once looped forever on a rounding: a hang fails the
# timeout).
if(TARGET densik-sim)
  add_test(NAME densik_sim.every_variant_with_plot
           COMMAND densik-sim --maps ${CMAKE_CURRENT_SOURCE_DIR}/data/bench/map_1000.yaml
                   --targets ${CMAKE_CURRENT_SOURCE_DIR}/data/bench/targets.csv --limit 300
                   --variants all --time-budget-ms 20
                   --json ${CMAKE_CURRENT_BINARY_DIR}/densik_sim_smoke.json
                   --plot ${CMAKE_CURRENT_BINARY_DIR}/densik_sim_smoke.svg)
  set_tests_properties(densik_sim.every_variant_with_plot PROPERTIES TIMEOUT 120)
endif()

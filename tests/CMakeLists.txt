# Every test folder, registered here only. The root adds this folder when DENSIK_BUILD_TESTS is
# on, or for the libFuzzer targets alone when only DENSIK_FUZZ is.
include(cmake/densik_gtests.cmake)

if(DENSIK_BUILD_TESTS)
  add_subdirectory(unit)
  add_subdirectory(io)

  # densik-sim end to end on a slice of the benchmark, every variant, with the JSON report and
  # the trade-off plot (whose label placement once looped forever on a rounding: a hang fails
  # the timeout).
  if(TARGET densik-sim)
    add_test(NAME densik_sim.every_variant_with_plot
             COMMAND densik-sim --maps ${CMAKE_CURRENT_SOURCE_DIR}/data/bench/map_1000.yaml
                     --targets ${CMAKE_CURRENT_SOURCE_DIR}/data/bench/targets.csv --limit 300
                     --variants all --time-budget-ms 20
                     --json ${CMAKE_CURRENT_BINARY_DIR}/densik_sim_smoke.json
                     --plot ${CMAKE_CURRENT_BINARY_DIR}/densik_sim_smoke.svg)
    set_tests_properties(densik_sim.every_variant_with_plot PROPERTIES TIMEOUT 120)
    # --paths with planned transitions and SolvePath's search, on a few paths.
    add_test(NAME densik_sim.paths_with_transitions
             COMMAND densik-sim --maps ${CMAKE_CURRENT_SOURCE_DIR}/data/bench/map_1000.yaml
                     --paths ${CMAKE_CURRENT_SOURCE_DIR}/data/bench/paths.csv --limit 4
                     --time-budget-ms 15 --transitions
                     --json ${CMAKE_CURRENT_BINARY_DIR}/densik_sim_paths.json)
    set_tests_properties(densik_sim.paths_with_transitions PROPERTIES TIMEOUT 300)
    # The exact search without a time budget on random targets over a random circle field.
    add_test(NAME densik_sim.random_targets_exact_without_budget
             COMMAND densik-sim --circles 1 --seed 77 --random-targets 400
                     --variants BALANCED,EXACT,EXACT-FREE --time-budget-ms 0
                     --json ${CMAKE_CURRENT_BINARY_DIR}/densik_sim_random.json)
    set_tests_properties(densik_sim.random_targets_exact_without_budget PROPERTIES TIMEOUT 300)
  endif()

  if(DENSIK_BUILD_SERVER)
    # densik_client, densik-cli and densik-loadtest against in-process servers.
    add_subdirectory(client)
    add_subdirectory(replicas)
    add_subdirectory(security)
    add_subdirectory(reliability)
    # densik-server: in-process servers driven through the generated stubs.
    add_subdirectory(integration)
    # The server's parts, one at a time.
    add_subdirectory(server)
    # The conversions between core types and messages, and the error details.
    add_subdirectory(wire)
  endif()
endif()

# The replays of the fuzz targets are tests; the targets themselves build with DENSIK_FUZZ=ON.
if(DENSIK_BUILD_SERVER)
  add_subdirectory(fuzz)
endif()

# ThreadSanitizer: every executable that links the gRPC-based libraries gets the annotations
# of tests/tsan/grpc_annotations.cc (the uninstrumented gRPC's synchronization made visible),
# and the canary checks that a race in handler code is still reported. Last, so that every
# executable of the tree exists when tests/tsan annotates them.
if(DENSIK_SANITIZE MATCHES "thread" AND DENSIK_BUILD_SERVER AND DENSIK_BUILD_TESTS)
  add_subdirectory(tsan)
endif()

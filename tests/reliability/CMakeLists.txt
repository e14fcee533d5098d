# Reliability (issue 6): deadlines and cancellation, every limit gone over by one, kill -9 of
# the server binary mid-load and mid-cache-write, and a short soak. Timing in these tests is
# only ever a generous bound.
find_package(GTest REQUIRED)

add_executable(densik_reliability_tests
  deadline_test.cc
  limits_test.cc
  kill9_test.cc
  map_store_restart_test.cc
  client_retry_test.cc
  sigterm_test.cc
)
target_link_libraries(densik_reliability_tests PRIVATE
  densik::service densik::client densik::proto densik::io densik::core GTest::gtest
  GTest::gtest_main)
target_compile_definitions(densik_reliability_tests PRIVATE
  DENSIK_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/bench"
  DENSIK_SERVER_BINARY="$<TARGET_FILE:densik-server>"
  # Shared by the in-process servers of the suite: the first builds the densities.
  DENSIK_TEST_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/density-cache"
  DENSIK_TEST_LOG_DIR="${CMAKE_CURRENT_BINARY_DIR}/logs")
add_dependencies(densik_reliability_tests densik-server)

# One ctest per suite. The kill -9 tests run server processes under load on two cores: alone
# among the server tests, under the lock the client and replica tests take.
densik_add_gtests(EXECUTABLE densik_reliability_tests PREFIX reliability
  NAMES DeadlineTest StreamCancelTest LimitsTest ClientRetryTest
  TIMEOUT 120 LABELS reliability server)
densik_add_gtests(EXECUTABLE densik_reliability_tests PREFIX reliability NAMES Kill9Test
  TIMEOUT 180 LABELS reliability server EXCLUSIVE)
# Registered maps across a kill -9 (read back from --cache-dir/maps by the restarted server).
densik_add_gtests(EXECUTABLE densik_reliability_tests PREFIX reliability NAMES MapStoreRestartTest
  TIMEOUT 120 LABELS reliability server EXCLUSIVE)
# SIGTERM of the server binary right after SERVING (its table build is cancelled).
densik_add_gtests(EXECUTABLE densik_reliability_tests PREFIX reliability NAMES SigtermTest
  TIMEOUT 120 LABELS reliability server EXCLUSIVE)

# The soak in its short form: scripts/soak.sh 30 (RSS growth under 1% after warm-up, no error).
# The allocator settles over the first ~15 s (+1-2% in the 300 s runs), so the short form warms
# up for half of its run; the long form (scripts/soak.sh 300) warms up for its first fifth.
add_test(NAME reliability.soak
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/soak.sh 30
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(reliability.soak PROPERTIES
  TIMEOUT 120 RESOURCE_LOCK densik_client_server PROCESSORS 2 LABELS "soak;reliability;server"
  ENVIRONMENT "WARMUP=15;DENSIK_SERVER=$<TARGET_FILE:densik-server>;DENSIK_LOADTEST=$<TARGET_FILE:densik-loadtest>;DENSIK_HEALTH_PROBE=$<TARGET_FILE:densik-health-probe>;SOAK_DIR=${CMAKE_CURRENT_BINARY_DIR}/soak")

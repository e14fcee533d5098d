# Horizontal scale (issue 5): three densik-server processes on local ports behind one
# round_robin densik::Client; SIGKILL and SIGTERM of replicas in the middle of a load run;
# rolling restarts (issue 24).
find_package(GTest REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_executable(densik_replica_tests replicas_test.cc loadtest_restart_test.cc)
target_link_libraries(densik_replica_tests PRIVATE densik::client densik::core densik::io GTest::gtest
                      GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(densik_replica_tests PRIVATE
  DENSIK_SERVER_BINARY="$<TARGET_FILE:densik-server>"
  DENSIK_LOADTEST_BINARY="$<TARGET_FILE:densik-loadtest>"
  DENSIK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  # Shared by the replicas: the first builds the densities, the others load them.
  DENSIK_REPLICA_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/density-cache"
  DENSIK_REPLICA_LOG_DIR="${CMAKE_CURRENT_BINARY_DIR}/logs")
add_dependencies(densik_replica_tests densik-server densik-loadtest)

# One ctest per case; they run alone among the server tests (three servers and a load on two
# cores), under the lock the client tests take.
densik_add_gtests(EXECUTABLE densik_replica_tests PREFIX replicas CASE_OF ReplicaTest
  NAMES EveryReplicaServesAndAnswersEqualOneServers SigkillMidLoadFailsNoCall
        SigkillThenSigtermMidLoadFailNoCall RollingRestartWithSigtermFailsNoCall
        RollingRestartWithSigkillFailsNoCall
  TIMEOUT 120 LABELS replicas server EXCLUSIVE)
# Issue 24's bar through the tool: densik-loadtest across a kill -9 and restart of its server.
densik_add_gtests(EXECUTABLE densik_replica_tests PREFIX replicas NAMES LoadtestRestartTest
  TIMEOUT 120 LABELS replicas server EXCLUSIVE)

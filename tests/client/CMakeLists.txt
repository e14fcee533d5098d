# Tests of client/: densik_client, densik-cli and densik-loadtest.
find_package(GTest REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PNG REQUIRED)
include(GoogleTest)

set(DENSIK_CLIENT_TEST_DEFINITIONS
  DENSIK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  # Shared by every test process: the first server builds the densities, the others load them.
  DENSIK_TEST_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/density-cache"
  DENSIK_CLI="$<TARGET_FILE:densik-cli>"
  DENSIK_LOADTEST="$<TARGET_FILE:densik-loadtest>"
  DENSIK_OPENSSL_EXIT_PROBE="$<TARGET_FILE:densik_openssl_exit_probe>")

# Returns from main while its own thread uses OpenSSL (openssl_exit_test.cc).
add_executable(densik_openssl_exit_probe openssl_exit_probe.cc)
target_link_libraries(densik_openssl_exit_probe PRIVATE densik::client densik::service
                      OpenSSL::Crypto Threads::Threads)

# No densik server needed: latency statistics, the digest against the server's, CLI usage
# errors, OpenSSL at exit, map recovery against a fake service.
add_executable(densik_client_unit_tests stats_test.cc digest_test.cc usage_test.cc
                                        answer_wire_test.cc openssl_exit_test.cc
                                        map_recovery_test.cc)
target_link_libraries(densik_client_unit_tests PRIVATE densik_loadstats densik::client
                      densik_client_tools densik::service GTest::gtest GTest::gtest_main)
target_compile_definitions(densik_client_unit_tests PRIVATE ${DENSIK_CLIENT_TEST_DEFINITIONS})
add_dependencies(densik_client_unit_tests densik-cli densik-loadtest densik_openssl_exit_probe)
gtest_discover_tests(densik_client_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS client)

# Against in-process servers on 127.0.0.1 ephemeral ports. Each test starts its own servers,
# so they run one at a time (the machine has two cores).
add_executable(densik_client_tests client_test.cc tools_test.cc loadtest_paths_test.cc)
target_link_libraries(densik_client_tests PRIVATE densik::client densik::service
                      densik_client_tools densik_map_corpus_testlib PNG::PNG
                      nlohmann_json::nlohmann_json GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(densik_client_tests PRIVATE ${DENSIK_CLIENT_TEST_DEFINITIONS})
add_dependencies(densik_client_tests densik-cli densik-loadtest)
gtest_discover_tests(densik_client_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 RESOURCE_LOCK densik_client_server LABELS "client;server")

# A consumer project built against the installed package (find_package(densik)).
add_test(NAME densik_client_install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-prefix
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DCONSUMER_BINARY=${CMAKE_CURRENT_BINARY_DIR}/consumer-build
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(densik_client_install_consumer PROPERTIES TIMEOUT 600 LABELS "client;install")

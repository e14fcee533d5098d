# Unit tests of server/ (no network, no densities).
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(densik_server_metrics_tests metrics_test.cc)
target_link_libraries(densik_server_metrics_tests PRIVATE densik::service GTest::gtest
                      GTest::gtest_main)
gtest_discover_tests(densik_server_metrics_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)

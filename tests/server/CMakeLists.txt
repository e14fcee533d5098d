# Unit tests of the server's parts (server/), each on its own: no densik-server, no client.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(densik_server_unit_tests
  map_registry_test.cc
  thread_pool_test.cc
  density_cache_test.cc
  map_store_test.cc
  health_test.cc
  metrics_test.cc
  stream_follow_test.cc
)
target_link_libraries(densik_server_unit_tests PRIVATE
  densik::service densik::core GTest::gtest GTest::gtest_main Threads::Threads)
gtest_discover_tests(densik_server_unit_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 LABELS server)

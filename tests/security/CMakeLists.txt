# Security tests: TLS and mutual TLS (certificates made by openssl at test time), the TLS flags
# of every tool, reflection and the metrics endpoint's exposure.
find_package(GTest REQUIRED)
include(GoogleTest)
find_program(DENSIK_OPENSSL_PROGRAM openssl REQUIRED)

add_executable(densik_security_tests tls_test.cc exposure_test.cc tools_test.cc)
target_link_libraries(densik_security_tests PRIVATE
  densik::client densik::service GTest::gtest GTest::gtest_main)
target_compile_definitions(densik_security_tests PRIVATE
  DENSIK_OPENSSL="${DENSIK_OPENSSL_PROGRAM}"
  DENSIK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  # Shared by every test process: the first server builds the densities, the others load them.
  DENSIK_TEST_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/density-cache"
  DENSIK_TEST_LOG_DIR="${CMAKE_CURRENT_BINARY_DIR}/logs"
  DENSIK_SERVER_BINARY="$<TARGET_FILE:densik-server>"
  DENSIK_CLI="$<TARGET_FILE:densik-cli>"
  DENSIK_LOADTEST="$<TARGET_FILE:densik-loadtest>"
  DENSIK_HEALTH_PROBE="$<TARGET_FILE:densik-health-probe>"
  DENSIK_BENCH_CLIENT="$<TARGET_FILE:densik-bench-client>")
add_dependencies(densik_security_tests
  densik-server densik-cli densik-loadtest densik-health-probe densik-bench-client)
gtest_discover_tests(densik_security_tests DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 180 LABELS security)

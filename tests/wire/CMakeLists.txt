# Unit tests of densik_wire: request validation field by field, round trips of poses, grids and
# enums, names, error details and the map digest. No server.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(densik_wire_tests
  digest_test.cc
  enums_test.cc
  error_reason_test.cc
  geometry_test.cc
  request_validation_test.cc
  response_test.cc
)
target_link_libraries(densik_wire_tests PRIVATE densik::wire GTest::gtest GTest::gtest_main)
gtest_discover_tests(densik_wire_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS wire)

# Unit tests of densik_io: the manipulator description files, the examples and map_server maps.
find_package(GTest REQUIRED)
find_package(PNG REQUIRED)
include(GoogleTest)

add_executable(densik_io_tests
  manipulator_file_test.cc
  bad_manipulator_file_test.cc
  paper_file_test.cc
  example_files_test.cc
  map_file_test.cc
  map_corpus_test.cc
)
target_link_libraries(densik_io_tests PRIVATE densik::io densik::core PNG::PNG GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(densik_io_tests PRIVATE
  DENSIK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  DENSIK_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/manipulators")
gtest_discover_tests(densik_io_tests DISCOVERY_TIMEOUT 60)

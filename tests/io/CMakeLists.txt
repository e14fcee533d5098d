# Unit tests of densik_io: the manipulator description files, the examples and map_server maps.
find_package(GTest REQUIRED)
find_package(PNG REQUIRED)
include(GoogleTest)

# The map corpus with its generated images and pixel-level collision check, shared with the
# client tests (which load the corpus through densik-cli put-map).
add_library(densik_map_corpus_testlib STATIC map_corpus.cc)
target_include_directories(densik_map_corpus_testlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(densik_map_corpus_testlib PUBLIC densik::core PNG::PNG)

add_executable(densik_io_tests
  manipulator_file_test.cc
  bad_manipulator_file_test.cc
  paper_file_test.cc
  example_files_test.cc
  map_file_test.cc
  map_corpus_test.cc
)
target_link_libraries(densik_io_tests PRIVATE densik::io densik::core densik_map_corpus_testlib
                      PNG::PNG GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(densik_io_tests PRIVATE
  DENSIK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  DENSIK_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/manipulators")
gtest_discover_tests(densik_io_tests DISCOVERY_TIMEOUT 60)

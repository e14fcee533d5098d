# densik_add_gtests: one ctest per GoogleTest suite, or per case of one suite, of a test
# executable, named <PREFIX>.<name> and running `<EXECUTABLE> --gtest_filter=<filter>`.
#
#   densik_add_gtests(EXECUTABLE exe PREFIX prefix NAMES name... [CASE_OF suite]
#                     TIMEOUT seconds LABELS label... [EXCLUSIVE])
#
# The filter is <name>.* (a whole suite), or <suite>.<name> with CASE_OF. EXCLUSIVE marks tests
# that run server processes under load on the two cores: they take both processors and the lock
# the client tests hold, so that none of them runs beside another.
function(densik_add_gtests)
  cmake_parse_arguments(ARG "EXCLUSIVE" "EXECUTABLE;PREFIX;CASE_OF;TIMEOUT" "NAMES;LABELS" ${ARGN})
  foreach(name IN LISTS ARG_NAMES)
    if(ARG_CASE_OF)
      set(filter "${ARG_CASE_OF}.${name}")
    else()
      set(filter "${name}.*")
    endif()
    set(test_name "${ARG_PREFIX}.${name}")
    add_test(NAME ${test_name} COMMAND ${ARG_EXECUTABLE} --gtest_filter=${filter})
    set_tests_properties(${test_name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
    if(ARG_EXCLUSIVE)
      set_tests_properties(${test_name} PROPERTIES RESOURCE_LOCK densik_client_server PROCESSORS 2)
    endif()
  endforeach()
endfunction()

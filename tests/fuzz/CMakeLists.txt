# Fuzz targets (docs/FUZZING.md). Each target's LLVMFuzzerTestOneInput is built twice:
#   densik_fuzz_replay_<target>: a plain executable (replay_main.cc) that the regular and the
#       sanitizer builds run as a ctest over the seed corpus and the regression inputs;
#   fuzz_<target>: with DENSIK_FUZZ=ON (clang), linked with libFuzzer (scripts/fuzz.sh).
set(DENSIK_FUZZ_TARGETS solve solve_batch solve_path put_obstacle_map map_io density_cache
    manipulator_file)
set(DENSIK_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_library(densik_fuzz_support STATIC fuzz_support.cc)
target_link_libraries(densik_fuzz_support PUBLIC densik::service densik::client densik::core densik::io)

foreach(target IN LISTS DENSIK_FUZZ_TARGETS)
  if(DENSIK_BUILD_TESTS)
    add_executable(densik_fuzz_replay_${target} fuzz_${target}.cc replay_main.cc)
    target_link_libraries(densik_fuzz_replay_${target} PRIVATE densik_fuzz_support)
    add_test(NAME fuzz_replay.${target}
             COMMAND densik_fuzz_replay_${target} ${DENSIK_FUZZ_DIR}/corpus/${target}
                     ${DENSIK_FUZZ_DIR}/regressions/${target})
    set_tests_properties(fuzz_replay.${target} PROPERTIES TIMEOUT 300 LABELS fuzz)
  endif()
  if(DENSIK_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cc)
    target_link_libraries(fuzz_${target} PRIVATE densik_fuzz_support)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# Writes the seed corpus (tests/fuzz/corpus) from code, so that it can be regenerated when the
# formats change: densik-fuzz-corpus <corpus folder>.
if(DENSIK_BUILD_TESTS)
  add_executable(densik-fuzz-corpus make_corpus.cc)
  target_link_libraries(densik-fuzz-corpus PRIVATE densik_fuzz_support)
  target_compile_definitions(densik-fuzz-corpus PRIVATE
    DENSIK_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/bench"
    DENSIK_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/manipulators")
endif()

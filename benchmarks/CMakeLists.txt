find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(benchmark REQUIRED)

add_executable(densik-sim densik_sim.cc sim_report.cc sim_variant.cc sim_paths.cc)
target_link_libraries(densik-sim PRIVATE densik::core densik::io densik::svg CLI11::CLI11
                                         nlohmann_json::nlohmann_json)

add_executable(densik-microbench microbench.cc)
target_link_libraries(densik-microbench PRIVATE densik::core densik::io benchmark::benchmark)
target_compile_definitions(densik-microbench PRIVATE
  DENSIK_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/bench")

# Greedy solves on cold caches, for cachegrind (benchmarks/cold_solve.cc).
add_executable(densik-coldsolve cold_solve.cc)
target_link_libraries(densik-coldsolve PRIVATE densik::core densik::io CLI11::CLI11)
target_compile_definitions(densik-coldsolve PRIVATE
  DENSIK_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/bench")

# A Solve answer's encoding and decoding (densik_wire), without
# the transport.
if(DENSIK_BUILD_SERVER)
  add_executable(densik-wirebench wire_bench.cc)
  target_link_libraries(densik-wirebench PRIVATE densik::service densik::io densik::client
                                                 benchmark::benchmark)
  target_compile_definitions(densik-wirebench PRIVATE
    DENSIK_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/bench")
endif()

# Density build time and memory of a manipulator description file.
add_executable(densik-densitybuild density_build.cc)
target_link_libraries(densik-densitybuild PRIVATE densik::io densik::core CLI11::CLI11)

find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(benchmark REQUIRED)

add_executable(densik-sim densik_sim.cc)
target_link_libraries(densik-sim PRIVATE densik::core CLI11::CLI11 nlohmann_json::nlohmann_json)

# The client-side tool support (obstacle and target sources, the TLS flags) and the
# two client tools scripts use: wait for SERVING; run the paper's experiment through the server.
add_library(densik_client_tools STATIC grid_source.cc)
target_include_directories(densik_client_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(densik_client_tools PUBLIC densik::core densik::io densik::proto densik::wire)

add_executable(densik-health-probe health_probe.cc)
target_link_libraries(densik-health-probe PRIVATE densik::client densik_client_tools
                                                  CLI11::CLI11)
add_executable(densik-bench-client bench_client.cc)
target_link_libraries(densik-bench-client PRIVATE
  densik::core densik::client densik_client_tools densik_loadstats CLI11::CLI11 nlohmann_json::nlohmann_json)

# densik_client (the C++ client library), densik-cli and densik-loadtest (docs/DESIGN.md section 1).
find_package(Protobuf REQUIRED)  # module mode: Debian ships no protobuf CMake config
find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_library(densik_client
  src/call_retry.cc
  src/channel.cc
  src/client.cc
  src/client_async.cc
  src/map_recovery.cc
  src/results.cc
  src/solve_session.cc
  src/tls.cc
)
add_library(densik::client ALIAS densik_client)
target_include_directories(densik_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(densik_client
  PUBLIC densik::core densik::proto densik::wire gRPC::grpc++
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
set_target_properties(densik_client PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME client)

# Latency statistics of the load tester (percentiles, histogram): no gRPC, unit-tested alone.
add_library(densik_loadstats STATIC loadtest/stats.cc)
target_include_directories(densik_loadstats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/loadtest)

add_subdirectory(tools)

add_executable(densik-cli cli/main.cc)
target_link_libraries(densik-cli PRIVATE densik::client densik_client_tools densik::svg CLI11::CLI11
                                         nlohmann_json::nlohmann_json)

add_executable(densik-loadtest loadtest/main.cc loadtest/loops.cc loadtest/measure.cc
                               loadtest/report.cc loadtest/workload.cc loadtest/path_tally.cc
                               loadtest/path_follower.cc loadtest/path_streams.cc
                               loadtest/path_report.cc)
target_link_libraries(densik-loadtest PRIVATE densik::client densik_client_tools densik_loadstats densik::svg
                                              CLI11::CLI11 nlohmann_json::nlohmann_json
                                              absl::synchronization Threads::Threads)

include(cmake/install.cmake)
install(TARGETS densik-cli densik-loadtest RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

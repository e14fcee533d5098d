# densik-server: the gRPC transport adapter over densik_core (DESIGN.md section 1).
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
# Debian 12's civetweb CMake config references /usr/bin/civetweb, which libcivetweb-dev does not
# install, so the library is found directly.
find_library(CIVETWEB_LIBRARY NAMES civetweb REQUIRED)
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
add_library(densik_civetweb INTERFACE)
target_link_libraries(densik_civetweb INTERFACE ${CIVETWEB_LIBRARY})
target_include_directories(densik_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
find_package(spdlog CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_library(densik_service
  density_cache.cc
  engine.cc
  health.cc
  map_registry.cc
  metrics.cc
  server.cc
  service.cc
  thread_pool.cc
  tls.cc
)
add_library(densik::service ALIAS densik_service)
target_include_directories(densik_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(densik_service PUBLIC DENSIK_VERSION="${PROJECT_VERSION}")
target_link_libraries(densik_service
  PUBLIC densik::core densik::proto densik::wire gRPC::grpc++ fmt::fmt
  PRIVATE gRPC::grpc++_reflection OpenSSL::Crypto densik_civetweb spdlog::spdlog
          Threads::Threads)

add_executable(densik-server main.cc)
target_link_libraries(densik-server PRIVATE densik::service CLI11::CLI11 spdlog::spdlog
                                            absl::synchronization)

# Tools for scripts: wait for SERVING; run the paper's experiment through the server.
find_package(nlohmann_json 3 REQUIRED)
add_executable(densik-health-probe tools/health_probe.cc)
# Their channels (and TLS flags) come from the client library (client/).
target_link_libraries(densik-health-probe PRIVATE densik::client densik_client_tools
                                                  CLI11::CLI11)
add_executable(densik-bench-client tools/bench_client.cc)
target_link_libraries(densik-bench-client PRIVATE
  densik::core densik::client densik_client_tools CLI11::CLI11 nlohmann_json::nlohmann_json)

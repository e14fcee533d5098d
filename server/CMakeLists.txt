# densik-server: the gRPC transport adapter over densik_core (docs/DESIGN.md section 1).
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_library(densik_service
  atomic_file.cc
  density_cache.cc
  engine.cc
  health.cc
  map_registry.cc
  map_store.cc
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
  PUBLIC densik::core densik::proto densik::wire gRPC::grpc++ fmt::fmt prometheus-cpp::core
  PRIVATE densik::io gRPC::grpc++_reflection OpenSSL::Crypto prometheus-cpp::pull spdlog::spdlog
          Threads::Threads)

add_executable(densik-server main.cc)
target_link_libraries(densik-server PRIVATE densik::service CLI11::CLI11 spdlog::spdlog
                                            absl::synchronization)

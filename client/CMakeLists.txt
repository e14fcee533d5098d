# densik_client (the C++ client library), densik-cli and densik-loadtest (DESIGN.md section 1).
find_package(Protobuf REQUIRED)  # module mode: Debian ships no protobuf CMake config
find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)

add_library(densik_client
  src/client.cc
  src/map_digest.cc
)
add_library(densik::client ALIAS densik_client)
target_include_directories(densik_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(densik_client
  PUBLIC densik::core densik::proto gRPC::grpc++
  PRIVATE OpenSSL::Crypto)
set_target_properties(densik_client PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME client)

include(cmake/install.cmake)

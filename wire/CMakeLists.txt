# densik_wire: every conversion between densik_core's types and the densik.v1 messages, in both
# directions (request validation, answers, enums and their names, poses and grids, the map
# digest), and the error model's details, shared by the server, the client library and the
# tools.
find_package(Protobuf REQUIRED)  # module mode: Debian ships no protobuf CMake config
find_package(gRPC CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(fmt CONFIG REQUIRED)

add_library(densik_wire STATIC
  src/digest.cc
  src/enums.cc
  src/error_reason.cc
  src/geometry.cc
  src/manipulator.cc
  src/obstacle_map.cc
  src/option_names.cc
  src/request_validation.cc
  src/response.cc
  src/solve_request.cc
  src/status_names.cc
)
add_library(densik::wire ALIAS densik_wire)
target_include_directories(densik_wire PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(densik_wire
  PUBLIC densik::core densik::proto gRPC::grpc++ OpenSSL::Crypto
  PRIVATE fmt::fmt absl::status)
set_target_properties(densik_wire PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME wire)

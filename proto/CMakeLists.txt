# densik_proto: C++ messages and gRPC stubs generated from the .proto files by protoc and
# grpc_cpp_plugin at build time.
find_package(Protobuf REQUIRED)  # module mode: Debian ships no protobuf CMake config
find_package(gRPC CONFIG REQUIRED)

set(DENSIK_PROTOS
  densik/v1/inverse_kinematics.proto
  grpc/health/v1/health.proto
  google/rpc/status.proto
  google/rpc/error_details.proto
)
set(DENSIK_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${DENSIK_PROTO_OUT})

set(DENSIK_PROTO_SOURCES "")
foreach(proto IN LISTS DENSIK_PROTOS)
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  set(outputs
    ${DENSIK_PROTO_OUT}/${stem}.pb.cc ${DENSIK_PROTO_OUT}/${stem}.pb.h
    ${DENSIK_PROTO_OUT}/${stem}.grpc.pb.cc ${DENSIK_PROTO_OUT}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${DENSIK_PROTO_OUT}
      --grpc_out=${DENSIK_PROTO_OUT}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${proto}"
    VERBATIM)
  list(APPEND DENSIK_PROTO_SOURCES ${outputs})
endforeach()

# Generated code only: the conversions to and from core types are densik_wire's (wire/).
add_library(densik_proto STATIC ${DENSIK_PROTO_SOURCES})
add_library(densik::proto ALIAS densik_proto)
# SYSTEM: the generated headers are not ours to keep warning-free under -Wpedantic.
target_include_directories(densik_proto SYSTEM PUBLIC ${DENSIK_PROTO_OUT})
target_link_libraries(densik_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(densik_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

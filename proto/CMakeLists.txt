# pace::proto — the generated pace.v1 messages and services, plus the conversions to core/ types.
# Only server/, client/ (and their tests) link this.
set(PACE_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/pace/v1/common.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/pace/v1/forecaster.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/pace/v1/language.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/pace/v1/fleet.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto
)
set(PACE_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${PACE_PROTO_OUT})  # protobuf_generate needs its output directory to exist

# Generated code builds without the project's warning flags.
add_library(pace_proto_gen STATIC ${PACE_PROTOS})
target_include_directories(pace_proto_gen SYSTEM PUBLIC ${PACE_PROTO_OUT})
target_link_libraries(pace_proto_gen PUBLIC protobuf::libprotobuf gRPC::grpc++)
protobuf_generate(TARGET pace_proto_gen LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${PACE_PROTO_OUT})
protobuf_generate(TARGET pace_proto_gen LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${PACE_PROTO_OUT})

add_library(pace_proto src/convert.cpp)
add_library(pace::proto ALIAS pace_proto)
target_include_directories(pace_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pace_proto PUBLIC pace_proto_gen pace::core gRPC::grpc++)
pace_warnings(pace_proto)

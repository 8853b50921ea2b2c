# The one schema for files and the wire: generated C++ for every message in ero/v1, and the
# gRPC services of service.proto.
add_library(ero_proto
  ero/v1/genome.proto
  ero/v1/evaluation.proto
  ero/v1/spec.proto
  ero/v1/results.proto
  ero/v1/service.proto
  ero/v1/checkpoint.proto
  ero/v1/replay.proto
  grpc/health/v1/health.proto)
protobuf_generate(TARGET ero_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET ero_proto LANGUAGE grpc
  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/ero/v1/service.proto
         ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
# SYSTEM: warnings in generated code are not ours to fix.
target_include_directories(ero_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ero_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

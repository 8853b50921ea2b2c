# What the server, the workers and the client share about the wire: status codes, the task
# codec, the protocol version.
add_library(ero_rpc task_codec.cpp auth.cpp project_state.cpp version.cpp)
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS "ERO_VERSION=\"${PROJECT_VERSION}\"")
target_include_directories(ero_rpc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_rpc
  PUBLIC ero_proto ero_evaluation ero_genome ero_status gRPC::grpc++
  PRIVATE ero_io ero_warnings fmt::fmt)

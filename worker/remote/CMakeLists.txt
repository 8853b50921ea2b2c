# ero-worker's loop: register, lease, evaluate, send results, heartbeats, back-off.
add_library(ero_remote_worker remote_worker.cpp task_run.cpp)
target_include_directories(ero_remote_worker PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_remote_worker
  PUBLIC ero_rpc
  PRIVATE ero_sim ero_proto gRPC::grpc++ spdlog::spdlog ero_warnings fmt::fmt)

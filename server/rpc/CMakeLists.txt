# ero-server's gRPC side: the two services over the server's core (server/core), the server.
add_library(ero_server_rpc
  health_port.cpp
  project_service.cpp
  server_app.cpp
  worker_service.cpp)
target_include_directories(ero_server_rpc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_server_rpc
  PUBLIC ero_server_core ero_dashboard ero_metrics ero_scheduler ero_project ero_state ero_rpc ero_proto gRPC::grpc++ ero_status
  PRIVATE ero_web ero_io spdlog::spdlog ero_warnings fmt::fmt)

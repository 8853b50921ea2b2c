# The `ero` command line client. Commands live in a library so tests can run them.
add_library(ero_commands
  commands/experiment_command.cpp
  commands/interrupt.cpp
  commands/local_run.cpp
  commands/remote_commands.cpp
  commands/report_command.cpp
  commands/run_command.cpp
  commands/run_folder.cpp
  commands/creature_input.cpp
  commands/simulate_command.cpp
  commands/trajectory_writer.cpp
  commands/view_command.cpp)
target_include_directories(ero_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_commands
  PUBLIC ero_spec ero_project ero_scheduler ero_server_core ero_state ero_dashboard ero_sim ero_genome ero_io ero_status ero_concurrency ero_stats ero_rpc
  PRIVATE ero_web ero_proto gRPC::grpc++ ero_warnings fmt::fmt)

add_executable(ero main.cpp)
target_link_libraries(ero PRIVATE ero_commands CLI11::CLI11 spdlog::spdlog ero_allocator ero_warnings)

# The coordinating server without its RPC layer: the results store on the data dir, checkpoint
# encoding, and projects submitted, removed and recovered over the scheduler.
add_library(ero_server_core
  checkpoint_codec.cpp
  results_store.cpp
  server_core.cpp
  stored_project.cpp)
target_include_directories(ero_server_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_server_core
  PUBLIC ero_scheduler ero_project ero_state ero_proto ero_status
  PRIVATE ero_spec ero_rpc ero_io spdlog::spdlog ero_warnings fmt::fmt)

add_subdirectory(control)
add_subdirectory(sim)
add_subdirectory(remote)

# ero-worker: flags and signals around RunRemoteWorker.
add_executable(ero-worker main.cpp)
target_link_libraries(ero-worker PRIVATE ero_remote_worker ero_concurrency ero_cli CLI11::CLI11 spdlog::spdlog ero_allocator ero_warnings)

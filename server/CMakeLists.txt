add_subdirectory(neat)
add_subdirectory(project)
add_subdirectory(scheduler)
add_subdirectory(state)
add_subdirectory(core)
add_subdirectory(metrics)
add_subdirectory(rpc)
add_subdirectory(http)

# ero-server: flags and signals; everything else is ServerApp.
add_executable(ero-server main.cpp)
target_link_libraries(ero-server PRIVATE ero_server_rpc ero_cli CLI11::CLI11 spdlog::spdlog ero_allocator ero_warnings)

# What every binary shares at its command line: exit codes (a header) and the log's format.
add_library(ero_cli logging.cpp)
target_include_directories(ero_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_cli PUBLIC ero_status PRIVATE ero_io spdlog::spdlog fmt::fmt ero_warnings)

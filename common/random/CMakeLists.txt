# Deterministic seeds and random streams.
add_library(ero_random INTERFACE)
target_include_directories(ero_random INTERFACE ${PROJECT_SOURCE_DIR})

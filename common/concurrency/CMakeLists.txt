# Threads for parallel loops.
add_library(ero_concurrency thread_pool.cpp)
target_include_directories(ero_concurrency PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_concurrency PUBLIC Threads::Threads PRIVATE ero_warnings)

# Status and StatusOr: the error type of every boundary.
add_library(ero_status status.cpp)
target_include_directories(ero_status PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_status PRIVATE ero_warnings)

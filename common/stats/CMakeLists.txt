# Statistics for experiment summaries.
add_library(ero_stats statistics.cpp)
target_include_directories(ero_stats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_stats PRIVATE ero_warnings)

# File helpers shared by every boundary that reads or writes files.
add_library(ero_io file.cpp)
target_include_directories(ero_io PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(ero_io PUBLIC ero_status PRIVATE ero_warnings fmt::fmt)

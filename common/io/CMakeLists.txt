# File helpers and the JSON form of protobuf messages, shared by every boundary.
add_library(ero_io file.cpp proto_json.cpp csv.cpp dir_lock.cpp)
target_include_directories(ero_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_io PUBLIC ero_status protobuf::libprotobuf PRIVATE ero_warnings fmt::fmt)

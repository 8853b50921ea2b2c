# The server's state on disk: one SQLite database per project (docs/reliability.md).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET GLOBAL sqlite3)
add_library(ero_state state_db.cpp)
target_include_directories(ero_state PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_state
  PUBLIC ero_proto ero_status
  PRIVATE PkgConfig::SQLITE3 ero_warnings fmt::fmt)

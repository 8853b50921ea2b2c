# The live dashboard over HTTP: cpp-httplib (Debian's libcpp-httplib-dev, built with OpenSSL),
# shared by ero-server and `ero run`.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
add_library(ero_dashboard dashboard.cpp)
target_include_directories(ero_dashboard PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_dashboard
  PUBLIC ero_scheduler ero_rpc ero_status
  PRIVATE ero_web ero_io ero_project ero_proto PkgConfig::HTTPLIB Threads::Threads
          ero_warnings fmt::fmt)

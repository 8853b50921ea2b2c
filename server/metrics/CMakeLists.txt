# Prometheus metrics on `ero-server --metrics ADDR`: Debian's prometheus-cpp (core and pull).
find_package(prometheus-cpp CONFIG REQUIRED)
add_library(ero_metrics metrics.cpp)
target_include_directories(ero_metrics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_metrics
  PUBLIC ero_scheduler ero_status
  PRIVATE prometheus-cpp::core prometheus-cpp::pull ero_rpc ero_proto ero_warnings fmt::fmt)

# Benchmarks and calibration tools: they print numbers, they assert nothing.
add_executable(calibrate calibrate.cpp)
target_link_libraries(calibrate PRIVATE ero_sim ero_genome ero_neat ero_concurrency ero_io ero_proto ero_allocator ero_warnings)

add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE ero_sim ero_phenotype ero_allocator ero_warnings)

add_executable(generation_bench generation_bench.cpp)
target_link_libraries(generation_bench PRIVATE ero_neat ero_io ero_proto ero_allocator ero_warnings)

add_executable(learning_bench learning_bench.cpp)
target_link_libraries(learning_bench PRIVATE ero_sim ero_concurrency ero_io ero_proto ero_allocator ero_warnings)

add_executable(dispatch_bench dispatch_bench.cpp)
target_link_libraries(dispatch_bench PRIVATE ero_server_rpc ero_rpc ero_project ero_proto gRPC::grpc++ spdlog::spdlog ero_allocator ero_warnings)

add_executable(queue_bench queue_bench.cpp)
target_link_libraries(queue_bench PRIVATE ero_scheduler ero_allocator ero_warnings)

# The lease protocol's event model (efficiency_bench; tested in tests/lease_model_test.cpp).
add_library(ero_lease_model lease_model.cpp)
target_include_directories(ero_lease_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ero_lease_model PRIVATE ero_scheduler ero_warnings)
add_executable(efficiency_bench efficiency_bench.cpp)
target_link_libraries(efficiency_bench PRIVATE ero_lease_model ero_scheduler ero_project ero_sim ero_neat ero_io ero_proto ero_allocator ero_warnings)

# Several projects on one pool, in the same model (generations saved by efficiency_bench).
add_executable(pool_bench pool_bench.cpp)
target_link_libraries(pool_bench PRIVATE ero_lease_model ero_warnings)

add_executable(wire_bench wire_bench.cpp)
find_package(ZLIB REQUIRED)  # (Debian's zlib1g-dev, which libprotobuf-dev depends on)
target_link_libraries(wire_bench PRIVATE ero_project ero_sim ero_rpc ero_spec ero_io ero_proto ZLIB::ZLIB
                      ero_allocator ero_warnings)

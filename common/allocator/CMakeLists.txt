# The programs' allocator: jemalloc (Debian's libjemalloc-dev). The server's dispatch and a
# generation's serial part are many small allocations from many threads (protobuf messages,
# genomes); glibc's malloc was a fifth of the server's CPU in `perf` of dispatch_bench
# (docs/performance.md, "Dispatch through one server"). Linked into the programs only (ero,
# ero-server, ero-worker, the benchmarks), never the libraries or the tests; off with
# -DERO_JEMALLOC=OFF, and under the fuzzers' AddressSanitizer. Its settings are in
# malloc_conf.cpp, compiled into each program that links this target.
option(ERO_JEMALLOC "Link the programs with jemalloc" ON)
add_library(ero_allocator INTERFACE)
if(ERO_JEMALLOC AND NOT ERO_FUZZ)
  pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)
  target_link_libraries(ero_allocator INTERFACE PkgConfig::JEMALLOC)
  target_sources(ero_allocator INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/malloc_conf.cpp)
endif()

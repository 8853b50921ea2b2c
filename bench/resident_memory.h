// The process's resident memory, for the benchmarks that report it (generation_bench,
// dispatch_bench --soak).
#pragma once

#include <unistd.h>

#include <cstdio>

namespace ero::bench {

// Bytes of this process resident in memory now (/proc/self/statm), or 0 when unknown.
inline double ResidentBytes() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

}  // namespace ero::bench

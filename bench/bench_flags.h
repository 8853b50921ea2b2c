// Flag values the model benchmarks share (efficiency_bench, pool_bench): each prints what was
// wrong with a value, naming its flag, and returns false.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace ero::bench {

// Calls `take(flag, value)` for each "--flag value" pair of argv in turn; false, saying so, when
// a flag has no value, or as soon as `take` returns false (having said why).
template <typename Take>
bool ForEachFlag(int argc, char** argv, Take take) {
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s: a value is missing\n", flag.c_str());
      return false;
    }
    if (!take(flag, std::string(argv[i + 1]))) return false;
  }
  return true;
}

// --latency-ms: a round trip in milliseconds, as seconds.
inline bool LatencyFlag(const std::string& value, double* seconds) {
  char* end = nullptr;
  const double ms = std::strtod(value.c_str(), &end);
  if (end == value.c_str() || *end != '\0' || !(ms >= 0.0)) {
    std::fprintf(stderr, "--latency-ms: '%s' is not a round trip in milliseconds\n", value.c_str());
    return false;
  }
  *seconds = ms / 1000.0;
  return true;
}

// A comma-separated list of counts from 1 to 100 000 (workers, projects).
inline bool CountsFlag(const std::string& flag, const std::string& value, std::vector<int>* out) {
  out->clear();
  std::stringstream list(value);
  for (std::string item; std::getline(list, item, ',');) {
    char* end = nullptr;
    const long n = std::strtol(item.c_str(), &end, 10);
    if (end == item.c_str() || *end != '\0' || n < 1 || n > 100000) {
      std::fprintf(stderr, "%s: '%s' is not a count from 1 to 100000\n", flag.c_str(),
                   item.c_str());
      return false;
    }
    out->push_back(static_cast<int>(n));
  }
  if (out->empty()) std::fprintf(stderr, "%s: no count given\n", flag.c_str());
  return !out->empty();
}

}  // namespace ero::bench

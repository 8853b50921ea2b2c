// One modelled generation's tasks in a file (efficiency_bench --save-generation, read by
// pool_bench): a line per task in queue order, its seconds, when it is queued after the
// generation's start (0: with the others) and 1 or 0 for whether it runs its full length.
#pragma once

#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bench/lease_model.h"

namespace ero::bench {

inline constexpr char kGenerationFileHeader[] =
    "# ero efficiency_bench generation: seconds queued runs_to_end";

inline bool WriteGeneration(const std::string& path, const std::vector<QueuedTask>& tasks) {
  std::ofstream out(path);
  out << kGenerationFileHeader << "\n";
  char line[96];
  for (const QueuedTask& t : tasks) {
    std::snprintf(line, sizeof line, "%.9g %.9g %d\n", t.seconds, t.queued, t.runs_to_end ? 1 : 0);
    out << line;
  }
  out.close();
  return static_cast<bool>(out);
}

// The tasks of `path`; nothing, and `error` says why, for a file that cannot be read, is not
// one of these, or has a line that is not a task (its number named).
inline std::optional<std::vector<QueuedTask>> ReadGeneration(const std::string& path,
                                                             std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = "cannot be read";
    return std::nullopt;
  }
  std::string line;
  if (!std::getline(in, line) || line != kGenerationFileHeader) {
    *error = "is not a generation written by efficiency_bench --save-generation";
    return std::nullopt;
  }
  std::vector<QueuedTask> tasks;
  for (int number = 2; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    QueuedTask t;
    int to_end = 0;
    std::string rest;
    if (!(fields >> t.seconds >> t.queued >> to_end) || (fields >> rest) || !(t.seconds >= 0.0) ||
        !(t.queued >= 0.0) || (to_end != 0 && to_end != 1)) {
      *error = "line " + std::to_string(number) + " is not 'seconds queued runs_to_end'";
      return std::nullopt;
    }
    t.runs_to_end = to_end == 1;
    tasks.push_back(t);
  }
  if (tasks.empty()) {
    *error = "has no tasks";
    return std::nullopt;
  }
  return tasks;
}

}  // namespace ero::bench

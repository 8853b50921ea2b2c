// One modelled generation's tasks in a file (efficiency_bench --save-generation, read by
// pool_bench): a line per task in queue order, its seconds, when it is queued after the
// generation's start (0: with the others) and 1 or 0 for whether it runs its full length.
#pragma once

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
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
    std::snprintf(line, sizeof line, "%.17g %.17g %d\n", t.seconds, t.queued,
                  t.runs_to_end ? 1 : 0);
    out << line;
  }
  out.close();
  return static_cast<bool>(out);
}

// The tasks of `path`; nothing, and `error` says why, for a file that cannot be read, is not
// one of these, has a line that is not a task (its number named), or tasks that take no time.
// Blank lines and Windows line ends are passed over.
inline std::optional<std::vector<QueuedTask>> ReadGeneration(const std::string& path,
                                                             std::string* error) {
  std::error_code code;
  if (!std::filesystem::is_regular_file(path, code)) {
    *error = std::filesystem::exists(path, code) ? "is not a file" : "cannot be read";
    return std::nullopt;
  }
  std::ifstream in(path);
  if (!in) {
    *error = "cannot be read";
    return std::nullopt;
  }
  std::string line;
  const auto next = [&in, &line] {
    if (!std::getline(in, line)) return false;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  if (!next() || line != kGenerationFileHeader) {
    *error = "is not a generation written by efficiency_bench --save-generation";
    return std::nullopt;
  }
  std::vector<QueuedTask> tasks;
  double seconds = 0.0;
  for (int number = 2; next(); ++number) {
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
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
    seconds += t.seconds;
    tasks.push_back(t);
  }
  if (tasks.empty() || !(seconds > 0.0)) {
    *error = tasks.empty() ? "has no tasks" : "has tasks that take no time";
    return std::nullopt;
  }
  return tasks;
}

}  // namespace ero::bench

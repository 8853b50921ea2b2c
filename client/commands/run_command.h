// `ero run SPEC`: a whole project in this process, evaluated on local threads, with a progress
// line per generation and a results folder (server/project/results_writer.h).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

namespace ero {

struct RunArgs {
  std::string spec_path;
  int threads = 0;                           // 0: one per hardware thread
  std::optional<int> generations;            // overrides the spec
  std::optional<std::uint64_t> seed;         // overrides the spec
  std::optional<int> population;             // overrides the spec
  std::string algorithm;                     // overrides the spec: neat, ga or random
  std::string out;                           // default: results/<name>
  bool overwrite = false;                    // replace a run already in `out`
  bool quiet = false;                        // no progress lines
};

// Runs the project; progress to `out`, problems to `err`. 0 on success, 1 when the spec or an
// option is unusable or the results cannot be written.
int RunProject(const RunArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero

// `ero run SPEC`: a whole project in this process, evaluated on local threads, with a progress
// line per generation and a results folder (server/project/results_writer.h).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "common/spec/spec_overrides.h"

namespace ero {

struct RunArgs {
  std::string spec_path;
  int threads = 0;                           // 0: one per hardware thread
  SpecOverrides overrides;                   // --generations, --population, --seed, --algorithm
  std::string out;                           // default: results/<name>
  bool overwrite = false;                    // replace a run already in `out`
  bool quiet = false;                        // no progress lines
  std::string http;                          // the live dashboard's host:port; empty: none
  bool tty = false;                          // `out` is a terminal: a progress bar as well
};

// Runs the project; progress to `out`, problems to `err`. 0 on success, 1 when the spec or an
// option is unusable or the results cannot be written.
int RunProject(const RunArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero

// `ero run SPEC`: a whole project in this process, evaluated on local threads, with a progress
// line per generation and a results folder (server/project/results_writer.h).
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "common/spec/spec_overrides.h"
#include "common/status/status.h"

namespace ero {

struct RunArgs {
  std::string spec_path;
  int threads = 0;                           // 0: one per hardware thread
  SpecOverrides overrides;                   // --generations, --population, --seed, --algorithm
  std::string out;                           // default: results/<name>
  bool overwrite = false;                    // replace a run already in `out`
  bool resume = false;                       // `out` must hold an unfinished run to go on with
  bool quiet = false;                        // no progress lines
  std::string http;                          // the live dashboard's host:port; empty: none
  bool tty = false;                          // `out` is a terminal: a progress bar as well
  const std::atomic<bool>* interrupted = nullptr;  // set: stop, keeping the state (a signal)
};

// Runs the project, or goes on with the unfinished run in its folder; progress to `out`,
// problems to `err`. Exit codes as client/commands/exit_codes.h: 1 for a bad option, 2 for an
// unusable spec or results folder, 8 when the run stopped on an error, 130 when interrupted.
int RunProject(const RunArgs& args, std::ostream& out, std::ostream& err);

// The exit code of a local run that did not finish: interrupted, an unusable folder, an error.
int RunExitCode(const Status& status);

}  // namespace ero

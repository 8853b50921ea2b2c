// `ero simulate GENOME.json...`: evaluate saved creatures and report their fitness.
//
// A file may hold a genome (ero.v1.Genome) or an individual a run recorded
// (ero.v1.IndividualRecord, e.g. results/NAME/best/gen_0042.json). With `project` naming the
// run's results folder (or a spec file), the evaluation uses the project's settings and every
// environment (the minimum fitness counts, 3.4), and a recorded individual is evaluated with its
// recorded seed, which reproduces its recorded fitness exactly.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace ero {

struct SimulateArgs {
  std::vector<std::string> genome_paths;  // one: a detailed report; several: a table
  std::string project;                    // a results folder or a spec file
  std::optional<std::string> environment; // water | sea-floor | low-viscosity (default water)
  std::optional<double> seconds;          // default 60, or the project's
  std::optional<std::string> fitness;     // distance | speed (default distance, or the project's)
  std::optional<std::uint64_t> seed;      // default: the recorded seed, else 0
  bool json = false;                      // print each result as one line of JSON
  std::string trajectory_path;            // one genome, one environment: every pose as CSV
  // The integration check (docs/physics.md) instead of one test: the fitness at each of
  // `check_substeps` ODE steps per step, over `check_seeds` physics seeds, on `threads` threads.
  bool check = false;
  std::vector<int> check_substeps = {1, 2, 4, 16};
  int check_seeds = 10;
  int threads = 0;  // 0: every core
};

// Runs the command; prints results to `out` and problems to `err`. Returns the exit code
// (common/cli/exit_codes.h): 0 on success, 1 for an unusable option, 2 for an unusable genome
// or file (nothing is simulated then), 7 when a recorded individual's fitness was not
// reproduced.
int RunSimulate(const SimulateArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero

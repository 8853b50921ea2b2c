// `ero simulate GENOME.json...`: evaluate saved creatures and report their fitness.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace ero {

struct SimulateArgs {
  std::vector<std::string> genome_paths;  // one: a detailed report; several: a table
  std::string environment = "water";  // water | sea-floor | low-viscosity
  double seconds = 60.0;
  std::string fitness = "distance";   // distance | speed
  std::uint64_t seed = 0;             // evaluation seed (solver ordering)
  bool json = false;                  // print each result as one line of JSON
  std::string trajectory_path;        // one genome only: write every pose per step as CSV
};

// Runs the command; prints results to `out` and problems to `err`. Returns the exit code:
// 0 on success, 1 when a genome or an option is unusable (nothing is simulated then).
int RunSimulate(const SimulateArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero

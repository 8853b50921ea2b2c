// `ero simulate GENOME.json`: evaluate one saved creature and report its fitness.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

namespace ero {

struct SimulateArgs {
  std::string genome_path;
  std::string environment = "water";  // water | sea-floor | low-viscosity
  double seconds = 60.0;
  std::string fitness = "distance";   // distance | speed
  std::uint64_t seed = 0;             // evaluation seed (solver ordering)
  bool json = false;                  // print the result as JSON
  std::string trajectory_path;        // when set, write every pose per step as CSV
};

// Runs the command; prints the result to `out` and problems to `err`. Returns the exit code:
// 0 on success, 1 when the genome or an option is unusable.
int RunSimulate(const SimulateArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero

// `ero report RESULTS_DIR`: one HTML file that opens offline in any browser (docs/report.md):
// the run's facts, the fitness graph (thesis Fig. 2.17), the speciation graph (Fig. 2.18),
// behaviour coverage and final positions (Figs. 4.5, 4.6), the trajectories of the replayed
// creatures (Fig. 4.3), and the 3D replay of the best creature of chosen generations.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace ero {

struct ReportArgs {
  std::string results_dir;
  std::string output;               // -o: default RESULTS_DIR/report.html
  int replays = 6;                  // --replays: how many generations' bests to replay
  std::vector<int> generations;     // --generations: exactly these instead
  int steps_per_frame = 4;          // --frame-steps: replays at 15 frames a second
};

// Writes the report; says what it wrote to `out`, problems to `err`. 0 on success, 1 when the
// folder is not a finished or running results folder, a flag is unusable or the file cannot be
// written. A run still going (no final population yet) is reported as far as it got.
int RunReport(const ReportArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero

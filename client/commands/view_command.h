// `ero view CREATURE.json`: simulate a creature here and write a page that plays it in 3D
// (docs/replay.md). A file may hold a genome or an individual a run recorded
// (results/NAME/best/gen_0042.json); with `project` it is the run's own evaluation (its
// settings and recorded seed), so the replay shows the recorded fitness.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "client/commands/creature_input.h"

namespace ero {

struct ViewArgs {
  std::string genome_path;
  EvaluationFlags evaluation;           // --project, --env, --seconds, --fitness
  std::optional<std::uint64_t> seed;    // default: the recorded seed, else 0
  std::string output;                   // -o: the page (default: the file's stem + .html)
  std::string replay_path;              // --replay: also the replay itself (.json or binary)
  int steps_per_frame = 2;              // --frame-steps: a frame every this many steps
};

// Runs the command; prints what it wrote to `out` and problems to `err`. Returns 0 on success,
// 1 when the creature, a flag or an output file is unusable, 3 when a recorded individual's
// fitness was not reproduced (the page is written all the same).
int RunView(const ViewArgs& args, std::ostream& out, std::ostream& err);

}  // namespace ero

// How much of a creature's fitness is the integration's (docs/physics.md, "The integration
// check"): the same test at several ODE steps per simulation step (PhysicsOptions::substeps,
// the controller held over them) and over several physics seeds (the solver's constraint
// order). A creature whose distance survives a finer step and another seed swims; one that
// loses it was exploiting the 60 Hz step (thesis 2.2.4). Pure, like Evaluate.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "common/evaluation/evaluation_spec.h"
#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome.h"

namespace ero {

struct IntegrationCheckOptions {
  std::vector<int> substeps = {1, 2, 4, 16};  // ODE steps per step, each tested
  int seeds = 10;                             // physics seeds at each, the creature's own first
};

// One row of the check: the fitness at `substeps` with each seed (the first the creature's own),
// the minimum over the plan's environments as in a run (3.4).
struct IntegrationRow {
  int substeps = 1;
  std::vector<double> fitness;  // per seed
  double mean = 0.0;
  double cv = 0.0;    // standard deviation over the mean (0 when the mean is 0)
  double kept = 0.0;  // fitness with the creature's own seed over the plan's (substeps as planned)
};

struct IntegrationCheck {
  double fitness = 0.0;  // with the plan's substeps and the creature's own seed: its fitness
  std::vector<IntegrationRow> rows;
  // The row of `substeps`, or null.
  const IntegrationRow* Row(int substeps) const;
};

// The i-th physics seed of a check of a creature whose own is `seed` (0: itself).
EvaluationSeed CheckSeed(const EvaluationSeed& seed, int i);

// Runs the check: every (substeps, seed, environment) test through `run_all`, which evaluates
// the jobs it is given in any order or in parallel (the caller's threads), each job writing
// its own slot.
using CheckJobs = std::function<void(std::vector<std::function<void()>>&)>;
// `seeds` holds the creature's own seed in each environment of the plan (a project's TaskSeed).
IntegrationCheck CheckIntegration(const Genome& genome, const EvaluationPlan& plan,
                                  const std::vector<EvaluationSeed>& seeds,
                                  const IntegrationCheckOptions& options, const CheckJobs& run_all);

}  // namespace ero

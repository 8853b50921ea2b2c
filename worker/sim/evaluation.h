// Fitness evaluation of one creature (thesis 2.2.4): validity test, then simulation for the
// test's duration, then the fitness of the centre of mass's displacement. Pure apart from the
// optional observer: the result depends only on the genome, the options and the seed.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include <vector>

#include "common/evaluation/evaluation_options.h"
#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome.h"
#include "common/random/random.h"
#include "worker/sim/simulation.h"
#include "worker/sim/watchdog.h"

namespace ero {

// Sees the simulation at the start (step 0) and after every step, e.g. to record a trajectory.
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void OnStep(const Simulation& simulation) = 0;
};

// Evaluates `genome` (already validated by ValidateGenome) under `options` (already validated
// by ValidateEvaluationOptions). With learning, Algorithm 3.2.1: `steps` short tests of randomly
// adjusted block sizes, hill climbing from the genome's, then the full test with the best sizes;
// the genome itself is not changed (Darwinian). The observer sees the full test only.
// With `stop`: once another thread sets it, the evaluation ends at its next step, and what it
// returns is incomplete, for the caller to drop (ero-worker: a task taken over by another worker
// or back by the server while it runs). Left unset, it changes nothing.
EvaluationResult Evaluate(const Genome& genome, const EvaluationOptions& options,
                          EvaluationSeed seed, StepObserver* observer = nullptr,
                          const std::atomic<bool>* stop = nullptr);

// The fitness of a finished test under `options` (4.2.1 distance, 3.3 speed, Eq. 4.2 target).
double FitnessOf(const EvaluationResult& result, const EvaluationOptions& options);

// Algorithm 3.2.1's RANDOMLYADJUST: every side of every block moved by U(-a, a), kept at most
// `max_side`; a block whose volume would fall below `min_volume` keeps its size.
std::vector<Eigen::Vector3d> AdjustSizes(const std::vector<Eigen::Vector3d>& sizes,
                                         const LearningOptions& learning, Random& rng);

}  // namespace ero

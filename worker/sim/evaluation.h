// Fitness evaluation of one creature (thesis 2.2.4): validity test, then simulation for the
// test's duration, then the fitness of the centre of mass's displacement. Pure apart from the
// optional observer: the result depends only on the genome, the options and the seed.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "genome/genome.h"
#include "evaluation/evaluation_options.h"
#include "evaluation/evaluation_result.h"
#include "sim/simulation.h"
#include "sim/watchdog.h"

namespace ero {

// Sees the simulation at the start (step 0) and after every step, e.g. to record a trajectory.
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void OnStep(const Simulation& simulation) = 0;
};

// Evaluates `genome` (already validated by ValidateGenome) under `options` (already validated
// by ValidateEvaluationOptions); `seed` identifies the evaluation (it seeds the solver's
// constraint ordering).
EvaluationResult Evaluate(const Genome& genome, const EvaluationOptions& options,
                          std::uint64_t seed, StepObserver* observer = nullptr);

}  // namespace ero

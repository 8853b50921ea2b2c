// Fitness evaluation of one creature (thesis 2.2.4): validity test, then simulation for the
// test's duration, then the fitness of the centre of mass's displacement. Pure apart from the
// optional observer: the result depends only on the genome, the options and the seed.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "genome/genome.h"
#include "sim/sim_options.h"
#include "sim/simulation.h"
#include "sim/watchdog.h"

namespace ero {

struct EvaluationResult {
  double fitness = 0.0;  // zero when invalid or stopped by the watchdog
  StopReason stop_reason = StopReason::kFinished;
  std::string stop_detail;
  Eigen::Vector3d start_centre = Eigen::Vector3d::Zero();  // centre of mass at the start
  Eigen::Vector3d final_centre = Eigen::Vector3d::Zero();  // ... at the end (the behaviour, 4.1)
  int steps = 0;      // steps simulated
  int max_steps = 0;  // steps of the full test
  int parts = 0;      // phenotype parts
  double volume = 0.0;  // total phenotype volume, m^3
};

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

#include "worker/sim/evaluation.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "common/math/obb.h"
#include "common/phenotype/phenotype.h"
#include "common/phenotype/validity.h"
#include "common/random/seed.h"
#include "worker/sim/ode_runtime.h"

namespace ero {

double FitnessOf(const EvaluationResult& r, const EvaluationOptions& options) {
  const double distance = (r.final_centre - r.start_centre).norm();
  switch (options.fitness) {
    case FitnessMeasure::kDistance:
      return distance;
    case FitnessMeasure::kSpeed: {
      const double seconds = r.steps / static_cast<double>(options.physics.steps_per_second);
      return seconds > 0.0 ? distance / seconds : 0.0;
    }
    case FitnessMeasure::kTarget: {
      // The target is placed relative to the start (the origin of the barrier container).
      const Eigen::Vector3d target =
          options.environment.barrier ? options.environment.barrier->target() : r.start_centre;
      return std::max(0.0, (target - r.start_centre).norm() - (target - r.final_centre).norm());
    }
  }
  return 0.0;
}

namespace {

bool Stopped(const std::atomic<bool>* stop) {
  return stop != nullptr && stop->load(std::memory_order_relaxed);
}

// One trial: a test of `seconds` with the given block sizes (the genome's when null).
EvaluationResult RunTrial(const Genome& genome, const std::vector<Eigen::Vector3d>* sizes,
                          const EvaluationOptions& options, double seconds, std::uint64_t seed,
                          StepObserver* observer, const std::atomic<bool>* stop) {
  EvaluationResult result;
  result.max_steps = static_cast<int>(std::llround(seconds * options.physics.steps_per_second));

  // 2.2.5: invalid creatures are never simulated.
  const Phenotype phenotype = BuildPhenotype(genome, options.validity.max_parts, sizes);
  result.parts = static_cast<int>(phenotype.parts.size());
  for (const PhenotypePart& p : phenotype.parts) result.volume += p.volume();
  const BodyPlan plan = BodyPlanOf(phenotype);
  result.reflection = plan.reflection;
  result.recursion = plan.recursion;
  ValidityResult validity = TestValidity(phenotype, options.validity);
  // Nor are creatures that start inside the environment's walls.
  const std::vector<OrientedBox> walls = EnvironmentBoxes(options.environment);
  if (validity.valid && !walls.empty()) {
    const Eigen::Vector3d offset = StartOffset(phenotype, options.environment);
    for (std::size_t i = 0; i < phenotype.parts.size() && validity.valid; ++i) {
      const PhenotypePart& p = phenotype.parts[i];
      const OrientedBox box{p.position + offset, p.rotation(), p.half_extents};
      for (const OrientedBox& wall : walls) {
        if (Overlap(box, wall, options.validity.overlap_tolerance)) {
          validity = {false, fmt::format("part {} starts inside the {} environment's walls", i,
                                         options.environment.name)};
          break;
        }
      }
    }
  }
  if (!validity.valid) {
    result.stop_reason = StopReason::kInvalid;
    result.stop_detail = validity.reason;
    return result;
  }

  // The test's length is result.max_steps; the simulation never reads options.seconds.
  std::unique_ptr<Simulation> owned;
  try {
    owned = std::make_unique<Simulation>(genome, phenotype, options,
                                         static_cast<std::uint32_t>(SplitMix64(seed)));
  } catch (const OdeError& e) {
    result.stop_reason = StopReason::kInvalid;
    result.stop_detail = e.what();
    return result;
  }
  Simulation& simulation = *owned;
  simulation.ReserveGait(result.max_steps);
  result.start_centre = simulation.CentreOfMass();
  if (observer) observer->OnStep(simulation);
  while (simulation.steps() < result.max_steps && !Stopped(stop) && simulation.Step()) {
    if (observer) observer->OnStep(simulation);
  }
  result.steps = simulation.steps();
  result.simulated_steps = result.steps;
  result.final_centre = simulation.CentreOfMass();
  const Gait gait = simulation.gait();
  result.driven_joints = gait.driven_joints;
  result.max_turn = gait.max_turn;
  result.wave_joints = gait.wave_joints;
  result.max_gap = gait.max_gap;

  if (const auto& watchdog = simulation.stop()) {
    // 2.2.4: the watchdog's stop means zero fitness, with the reason.
    if (observer) observer->OnStep(simulation);
    result.stop_reason = watchdog->reason;
    result.stop_detail = watchdog->detail;
    return result;
  }
  result.fitness = FitnessOf(result, options);
  return result;
}

}  // namespace

std::vector<Eigen::Vector3d> AdjustSizes(const std::vector<Eigen::Vector3d>& sizes,
                                         const LearningOptions& learning, Random& rng) {
  std::vector<Eigen::Vector3d> out = sizes;
  for (Eigen::Vector3d& size : out) {
    Eigen::Vector3d moved = size;
    for (int axis = 0; axis < 3; ++axis) {
      moved[axis] = std::clamp(moved[axis] + rng.Uniform(-learning.adjustment, learning.adjustment),
                               1e-3, learning.max_side);
    }
    if (moved.prod() >= learning.min_volume) size = moved;
  }
  return out;
}

EvaluationResult Evaluate(const Genome& genome, const EvaluationOptions& options,
                          EvaluationSeed seed, StepObserver* observer,
                          const std::atomic<bool>* stop) {
  if (!options.learning.enabled || options.learning.steps == 0) {
    return RunTrial(genome, nullptr, options, options.seconds, seed.physics, observer, stop);
  }
  // Algorithm 3.2.1: hill climbing over the block sizes with short tests, from the genome's.
  std::vector<Eigen::Vector3d> best;
  for (const MorphNode& node : genome.nodes) best.push_back(node.size);
  double best_fitness = 0.0;
  long simulated = 0;
  Random rng(seed.learning);
  for (int step = 0; step < options.learning.steps && !Stopped(stop); ++step) {
    std::vector<Eigen::Vector3d> current = AdjustSizes(best, options.learning, rng);
    const EvaluationResult trial = RunTrial(genome, &current, options,
                                            options.learning.step_seconds, seed.physics, nullptr,
                                            stop);
    simulated += trial.steps;
    if (trial.fitness > best_fitness) {
      best_fitness = trial.fitness;
      best = std::move(current);
    }
  }
  // The final test with the best sizes found gives the fitness.
  EvaluationResult result =
      RunTrial(genome, &best, options, options.seconds, seed.physics, observer, stop);
  result.simulated_steps = simulated + result.steps;
  result.learned_sizes = std::move(best);
  return result;
}

}  // namespace ero

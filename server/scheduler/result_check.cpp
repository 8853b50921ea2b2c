#include "server/scheduler/result_check.h"

#include <cmath>

#include <fmt/format.h>

#include "common/phenotype/phenotype.h"

namespace ero {
namespace {

bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Farther than any creature swims in a test (the watchdog stops far slower ones).
constexpr double kFarthest = 1e6;

}  // namespace

std::string ResultProblem(const TaskOutcome& outcome, const Genome& genome,
                          const EvaluationOptions& options, double max_wall_seconds) {
  const EvaluationResult& r = outcome.result;
  if (!std::isfinite(r.fitness) || r.fitness < 0.0 || r.fitness > kFarthest) {
    return fmt::format("fitness: {} is no fitness a test gives", r.fitness);
  }
  if (!Finite(r.start_centre) || !Finite(r.final_centre) ||
      r.start_centre.cwiseAbs().maxCoeff() > kFarthest ||
      r.final_centre.cwiseAbs().maxCoeff() > kFarthest) {
    return "start_centre, final_centre: not finite, or farther than any test goes";
  }
  const int steps = static_cast<int>(std::llround(options.seconds * options.physics.steps_per_second));
  if (r.max_steps != 0 && r.max_steps != steps) {
    return fmt::format("max_steps: the test has {} steps, got {}", steps, r.max_steps);
  }
  if (r.steps < 0 || r.steps > steps) {
    return fmt::format("steps: must be in [0, {}], got {}", steps, r.steps);
  }
  if (r.simulated_steps < r.steps) {
    return fmt::format("simulated_steps: {} is fewer than the test's {} steps", r.simulated_steps,
                       r.steps);
  }
  if (!r.learned_sizes.empty() && r.learned_sizes.size() != genome.nodes.size()) {
    return fmt::format("learned_sizes: {} for a genome of {} nodes", r.learned_sizes.size(),
                       genome.nodes.size());
  }
  for (const Eigen::Vector3d& size : r.learned_sizes) {
    if (!Finite(size) || size.minCoeff() <= 0.0 || size.maxCoeff() > kFarthest) {
      return "learned_sizes: a side that is not a positive finite length";
    }
  }
  // The phenotype the genome makes (2.2.1; no simulation): its parts, and its volume with the
  // sizes the test used. A worker that could not read the task reports an invalid creature
  // of no parts.
  const bool unread = r.stop_reason == StopReason::kInvalid && r.parts == 0 && r.volume == 0.0;
  if (!unread) {
    const Phenotype phenotype = BuildPhenotype(
        genome, options.validity.max_parts, r.learned_sizes.empty() ? nullptr : &r.learned_sizes);
    if (r.parts != static_cast<int>(phenotype.parts.size())) {
      return fmt::format("parts: the genome makes {}, got {}", phenotype.parts.size(), r.parts);
    }
    double volume = 0.0;
    for (const PhenotypePart& p : phenotype.parts) volume += p.volume();
    if (!(std::abs(r.volume - volume) <= 1e-9 * std::max(1.0, volume))) {
      return fmt::format("volume: the genome's parts make {:.9g} m^3, got {}", volume, r.volume);
    }
  }
  if (!std::isfinite(outcome.wall_seconds) || outcome.wall_seconds < 0.0 ||
      outcome.wall_seconds > max_wall_seconds) {
    return fmt::format("wall_seconds: must be in [0, {:g}], got {}", max_wall_seconds,
                       outcome.wall_seconds);
  }
  return "";
}

bool SameResult(const EvaluationResult& a, const EvaluationResult& b) {
  return a.fitness == b.fitness && a.stop_reason == b.stop_reason &&
         a.start_centre == b.start_centre && a.final_centre == b.final_centre &&
         a.steps == b.steps && a.max_steps == b.max_steps && a.parts == b.parts &&
         a.volume == b.volume && a.learned_sizes == b.learned_sizes &&
         a.simulated_steps == b.simulated_steps;
}

}  // namespace ero

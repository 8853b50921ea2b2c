#include "sim/evaluation.h"

#include <cmath>
#include <memory>

#include "phenotype/phenotype.h"
#include "phenotype/validity.h"
#include "random/seed.h"
#include "sim/ode_runtime.h"

namespace ero {

EvaluationResult Evaluate(const Genome& genome, const EvaluationOptions& options,
                          std::uint64_t seed, StepObserver* observer) {
  EvaluationResult result;
  result.max_steps =
      static_cast<int>(std::llround(options.seconds * options.physics.steps_per_second));

  // 2.2.5: invalid creatures are never simulated.
  const Phenotype phenotype = BuildPhenotype(genome, options.validity.max_parts);
  result.parts = static_cast<int>(phenotype.parts.size());
  for (const PhenotypePart& p : phenotype.parts) result.volume += p.volume();
  const ValidityResult validity = TestValidity(phenotype, options.validity);
  if (!validity.valid) {
    result.stop_reason = StopReason::kInvalid;
    result.stop_detail = validity.reason;
    return result;
  }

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
  result.start_centre = simulation.CentreOfMass();
  if (observer) observer->OnStep(simulation);
  while (simulation.steps() < result.max_steps && simulation.Step()) {
    if (observer) observer->OnStep(simulation);
  }
  result.steps = simulation.steps();
  result.final_centre = simulation.CentreOfMass();

  if (const auto& stop = simulation.stop()) {
    // 2.2.4: the watchdog's stop means zero fitness, with the reason.
    if (observer) observer->OnStep(simulation);
    result.stop_reason = stop->reason;
    result.stop_detail = stop->detail;
    return result;
  }
  const double distance = (result.final_centre - result.start_centre).norm();
  const double seconds = result.steps / static_cast<double>(options.physics.steps_per_second);
  if (options.fitness == FitnessMeasure::kDistance) {
    result.fitness = distance;
  } else {
    result.fitness = seconds > 0.0 ? distance / seconds : 0.0;
  }
  return result;
}

}  // namespace ero

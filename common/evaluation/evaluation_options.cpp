#include "evaluation/evaluation_options.h"

#include <cmath>

#include <fmt/format.h>

namespace ero {

std::optional<Environment> Environment::Named(std::string_view name) {
  Environment env;
  env.name = std::string(name);
  if (name == "water") return env;
  if (name == "sea-floor") {
    // 3.4: a plane below the creature and a weak gravity of 2 m/s^2.
    env.gravity = 2.0;
    env.floor = true;
    return env;
  }
  if (name == "low-viscosity") {
    // 3.4: viscous forces at 50 %.
    env.drag_factor = 0.5;
    return env;
  }
  return std::nullopt;
}

}  // namespace ero

namespace ero {
namespace {

// OK when lo <= value <= hi (and value is a number).
Status Range(std::string_view name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    return InvalidArgumentError(fmt::format("{}: must be in [{:g}, {:g}], got {:g}", name, lo, hi, value));
  }
  return Status::Ok();
}

}  // namespace

Status ValidateEvaluationOptions(const EvaluationOptions& o) {
  const double inf = INFINITY;
  ERO_RETURN_IF_ERROR(Range("physics.steps_per_second", o.physics.steps_per_second, 1, 1000));
  ERO_RETURN_IF_ERROR(Range("seconds", o.seconds, 1.0 / o.physics.steps_per_second, 3600));
  ERO_RETURN_IF_ERROR(Range("physics.cfm", o.physics.cfm, 0, 1));
  ERO_RETURN_IF_ERROR(Range("physics.erp", o.physics.erp, 0, 1));
  ERO_RETURN_IF_ERROR(Range("physics.solver_iterations", o.physics.solver_iterations, 1, 1000));
  ERO_RETURN_IF_ERROR(Range("physics.density", o.physics.density, 1e-6, 1e6));
  ERO_RETURN_IF_ERROR(Range("physics.drag", o.physics.drag, 0, 1e6));
  ERO_RETURN_IF_ERROR(Range("physics.torque_per_mass", o.physics.torque_per_mass, 0, 1e6));
  ERO_RETURN_IF_ERROR(Range("physics.joint_limit", o.physics.joint_limit, 0.01, 3.14159));
  ERO_RETURN_IF_ERROR(Range("physics.friction", o.physics.friction, 0, 1e3));
  ERO_RETURN_IF_ERROR(Range("physics.effector_window", o.physics.effector_window, 1,
                            kMaxEffectorWindow));
  ERO_RETURN_IF_ERROR(Range("watchdog.max_separation", o.watchdog.max_separation, 0, inf));
  ERO_RETURN_IF_ERROR(Range("watchdog.max_linear_speed", o.watchdog.max_linear_speed, 0, inf));
  ERO_RETURN_IF_ERROR(Range("watchdog.max_angular_speed", o.watchdog.max_angular_speed, 0, inf));
  ERO_RETURN_IF_ERROR(Range("watchdog.oscillation_window", o.watchdog.oscillation_window, 1, 64));
  ERO_RETURN_IF_ERROR(Range("watchdog.max_reversals", o.watchdog.max_reversals, 0, 64));
  ERO_RETURN_IF_ERROR(
      Range("watchdog.oscillation_min_speed", o.watchdog.oscillation_min_speed, 0, inf));
  ERO_RETURN_IF_ERROR(
      Range("watchdog.oscillation_min_spin", o.watchdog.oscillation_min_spin, 0, inf));
  ERO_RETURN_IF_ERROR(Range("environment.gravity", o.environment.gravity, -1e3, 1e3));
  ERO_RETURN_IF_ERROR(Range("environment.drag_factor", o.environment.drag_factor, 0, 1e3));
  ERO_RETURN_IF_ERROR(Range("validity.max_parts", o.validity.max_parts, 1, 1000));
  ERO_RETURN_IF_ERROR(Range("validity.min_part_volume", o.validity.min_part_volume, 0, inf));
  ERO_RETURN_IF_ERROR(Range("validity.max_part_side", o.validity.max_part_side, 0, inf));
  ERO_RETURN_IF_ERROR(Range("validity.overlap_tolerance", o.validity.overlap_tolerance, 0, inf));
  return Status::Ok();
}

}  // namespace ero

#include "common/evaluation/evaluation_options.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "common/spec/spec_names.h"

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
  if (name == "barrier") {
    // 4.2.2: water in a closed container, a barrier over the start.
    env.barrier = BarrierContainer{};
    return env;
  }
  return std::nullopt;
}

const std::vector<std::string>& Environment::Names() {
  static const std::vector<std::string> names{"water", "sea-floor", "low-viscosity", "barrier"};
  return names;
}

std::string Environment::Unknown(std::string_view name) {
  return fmt::format("unknown environment '{}' (choose {}{})", name, OrList(Names()),
                     DidYouMean(name, Names()));
}

std::vector<OrientedBox> EnvironmentBoxes(const Environment& environment) {
  std::vector<OrientedBox> boxes;
  if (!environment.barrier) return boxes;
  const BarrierContainer& b = *environment.barrier;
  auto add = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
    boxes.push_back(OrientedBox{centre, Eigen::Matrix3d::Identity(), half});
  };
  // The container: six 1 m walls around its inside.
  const Eigen::Vector3d inside = b.container / 2.0;
  const double bottom = -b.floor_gap;
  const double middle = bottom + inside.z();
  const double t = 0.5;
  add({0, 0, bottom - t}, {inside.x() + 2 * t, inside.y() + 2 * t, t});
  add({0, 0, bottom + b.container.z() + t}, {inside.x() + 2 * t, inside.y() + 2 * t, t});
  add({inside.x() + t, 0, middle}, {t, inside.y() + 2 * t, inside.z()});
  add({-inside.x() - t, 0, middle}, {t, inside.y() + 2 * t, inside.z()});
  add({0, inside.y() + t, middle}, {inside.x(), t, inside.z()});
  add({0, -inside.y() - t, middle}, {inside.x(), t, inside.z()});
  // The cup: a top and four sides from its open bottom at z = 0 up.
  const Eigen::Vector3d cup = b.barrier / 2.0;
  const double w = b.wall / 2.0;
  const double side_half = (b.barrier.z() - b.wall) / 2.0;
  add({0, 0, b.barrier.z() - w}, {cup.x(), cup.y(), w});
  add({cup.x() - w, 0, side_half}, {w, cup.y(), side_half});
  add({-cup.x() + w, 0, side_half}, {w, cup.y(), side_half});
  add({0, cup.y() - w, side_half}, {cup.x() - 2 * w, w, side_half});
  add({0, -cup.y() + w, side_half}, {cup.x() - 2 * w, w, side_half});
  return boxes;
}

}  // namespace ero

namespace ero {
namespace {

// OK when lo <= value <= hi (and value is a number).
Status Range(std::string_view name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    return InvalidArgumentError(
        fmt::format("{}: must be in [{:g}, {:g}], got {:.12g}", name, lo, hi, value));
  }
  return Status::Ok();
}

}  // namespace

Status ValidateEvaluationOptions(const EvaluationOptions& o, std::string_view environment) {
  const auto env = [&](std::string_view field) { return fmt::format("{}.{}", environment, field); };
  const double inf = std::numeric_limits<double>::infinity();
  ERO_RETURN_IF_ERROR(Range("physics.steps_per_second", o.physics.steps_per_second, 1, 1000));
  ERO_RETURN_IF_ERROR(Range("seconds", o.seconds, 1.0 / o.physics.steps_per_second, 3600));
  ERO_RETURN_IF_ERROR(Range("physics.cfm", o.physics.cfm, 0, 1));
  ERO_RETURN_IF_ERROR(Range("physics.erp", o.physics.erp, 0, 1));
  ERO_RETURN_IF_ERROR(Range("physics.solver_iterations", o.physics.solver_iterations, 1, 1000));
  ERO_RETURN_IF_ERROR(Range("physics.substeps", o.physics.substeps, 1, 64));
  ERO_RETURN_IF_ERROR(Range("physics.density", o.physics.density, 1e-6, 1e6));
  ERO_RETURN_IF_ERROR(Range("physics.drag", o.physics.drag, 0, 1e6));
  ERO_RETURN_IF_ERROR(Range("physics.torque_per_mass", o.physics.torque_per_mass, 0, 1e6));
  // 0: no stops; otherwise a stop that ODE can hold (it ignores stops beyond +-pi).
  if (o.physics.joint_limit != 0.0) {
    ERO_RETURN_IF_ERROR(Range("physics.joint_limit", o.physics.joint_limit, 0.01, 3.14159));
  }
  ERO_RETURN_IF_ERROR(Range("physics.limit_spring", o.physics.limit_spring, 0, 1e4));
  if (o.physics.limit_spring > 0.0 && o.physics.joint_limit == 0.0) {
    return InvalidArgumentError(
        "physics.limit_spring: a soft limit needs physics.joint_limit, which is 0 (no limit)");
  }
  ERO_RETURN_IF_ERROR(Range("physics.spin_drag", o.physics.spin_drag, 0, 1));
  ERO_RETURN_IF_ERROR(Range("physics.max_joint_speed", o.physics.max_joint_speed, 0, 1e4));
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
  ERO_RETURN_IF_ERROR(Range(env("gravity"), o.environment.gravity, -1e3, 1e3));
  ERO_RETURN_IF_ERROR(Range(env("drag_factor"), o.environment.drag_factor, 0, 1e3));
  ERO_RETURN_IF_ERROR(Range("validity.max_parts", o.validity.max_parts, 1, 1000));
  ERO_RETURN_IF_ERROR(Range("validity.min_part_volume", o.validity.min_part_volume, 0, inf));
  ERO_RETURN_IF_ERROR(Range("validity.max_part_side", o.validity.max_part_side, 0, inf));
  ERO_RETURN_IF_ERROR(Range("validity.overlap_tolerance", o.validity.overlap_tolerance, 0, inf));
  ERO_RETURN_IF_ERROR(Range("learning.steps", o.learning.steps, 0, 1000));
  ERO_RETURN_IF_ERROR(Range("learning.step_seconds", o.learning.step_seconds,
                            1.0 / o.physics.steps_per_second, 3600));
  ERO_RETURN_IF_ERROR(Range("learning.adjustment", o.learning.adjustment, 0, 1));
  ERO_RETURN_IF_ERROR(Range("learning.max_side", o.learning.max_side, 1e-3, 100));
  ERO_RETURN_IF_ERROR(Range("learning.min_volume", o.learning.min_volume, 0, 1e6));
  if (o.fitness == FitnessMeasure::kTarget && !o.environment.barrier) {
    return InvalidArgumentError(fmt::format(
        "fitness: TARGET needs an environment with a target (barrier), got '{}'",
        o.environment.name));
  }
  if (const auto& b = o.environment.barrier) {
    ERO_RETURN_IF_ERROR(Range(env("barrier.container.x"), b->container.x(), 1, 1000));
    ERO_RETURN_IF_ERROR(Range(env("barrier.container.y"), b->container.y(), 1, 1000));
    ERO_RETURN_IF_ERROR(Range(env("barrier.container.z"), b->container.z(), 1, 1000));
    ERO_RETURN_IF_ERROR(Range(env("barrier.barrier.x"), b->barrier.x(), 0, b->container.x()));
    ERO_RETURN_IF_ERROR(Range(env("barrier.barrier.y"), b->barrier.y(), 0, b->container.y()));
    ERO_RETURN_IF_ERROR(Range(env("barrier.barrier.z"), b->barrier.z(), 0,
                              b->container.z() - b->floor_gap));
    ERO_RETURN_IF_ERROR(Range(env("barrier.floor_gap"), b->floor_gap, 0, b->container.z()));
    ERO_RETURN_IF_ERROR(Range(env("barrier.target_distance"), b->target_distance, 0,
                              b->container.z() - b->floor_gap));
    ERO_RETURN_IF_ERROR(Range(env("barrier.wall"), b->wall, 0.01, b->barrier.minCoeff() / 2));
  }
  return Status::Ok();
}

}  // namespace ero

#include "common/evaluation/evaluation_spec.h"

#include <fmt/format.h>

#include "common/genome/genome_proto.h"
#include "common/spec/spec_binding.h"

namespace ero {
namespace {

using spec::Io;
using spec::kInf;
using spec::Reading;
using spec::Writing;

// The ranges of these four are ValidateEvaluationOptions's, checked once the plan is whole
// (some depend on others: a step's length on steps_per_second).
void Bind(const Io<v1::PhysicsSpec>& io, PhysicsOptions& p) {
  using P = v1::PhysicsSpec;
  ERO_ANY(steps_per_second, p.steps_per_second);
  ERO_ANY(cfm, p.cfm);
  ERO_ANY(erp, p.erp);
  ERO_ANY(solver_iterations, p.solver_iterations);
  ERO_ANY(density, p.density);
  ERO_ANY(drag, p.drag);
  ERO_ANY(torque_per_mass, p.torque_per_mass);
  ERO_ANY(joint_limit, p.joint_limit);
  ERO_ANY(friction, p.friction);
  ERO_ANY(effector_window, p.effector_window);
  ERO_ANY(substeps, p.substeps);
  ERO_ANY(limit_spring, p.limit_spring);
  ERO_ANY(spin_drag, p.spin_drag);
  ERO_FLAG(finite_rotation, p.finite_rotation);
  ERO_ANY(max_joint_speed, p.max_joint_speed);
  ERO_FLAG(self_collision, p.self_collision);
  ERO_FLAG(exact_step, p.exact_step);
}

void Bind(const Io<v1::WatchdogSpec>& io, WatchdogOptions& w) {
  using P = v1::WatchdogSpec;
  ERO_ANY(max_separation, w.max_separation);
  ERO_ANY(max_linear_speed, w.max_linear_speed);
  ERO_ANY(max_angular_speed, w.max_angular_speed);
  ERO_ANY(oscillation_window, w.oscillation_window);
  ERO_ANY(max_reversals, w.max_reversals);
  ERO_ANY(oscillation_min_speed, w.oscillation_min_speed);
  ERO_ANY(oscillation_min_spin, w.oscillation_min_spin);
}

void Bind(const Io<v1::ValiditySpec>& io, ValidityOptions& v) {
  using P = v1::ValiditySpec;
  ERO_ANY(max_parts, v.max_parts);
  ERO_ANY(min_part_volume, v.min_part_volume);
  ERO_ANY(max_part_side, v.max_part_side);
  ERO_ANY(overlap_tolerance, v.overlap_tolerance);
}

void Bind(const Io<v1::LearningSpec>& io, LearningOptions& l) {
  using P = v1::LearningSpec;
  ERO_FLAG(enabled, l.enabled);
  ERO_ANY(steps, l.steps);
  ERO_ANY(step_seconds, l.step_seconds);
  ERO_ANY(adjustment, l.adjustment);
  ERO_ANY(max_side, l.max_side);
  ERO_ANY(min_volume, l.min_volume);
}

void Bind(const Io<v1::BarrierSpec>& io, BarrierContainer& b) {
  using P = v1::BarrierSpec;
  ERO_FIELD(floor_gap, b.floor_gap, 0, 1000);
  ERO_FIELD(target_distance, b.target_distance, 0, 1000);
  ERO_FIELD(wall, b.wall, 0.01, 100);
  // The two sizes are messages.
  if (io.out) {
    *io.out->mutable_container() = ToProto(b.container);
    *io.out->mutable_barrier() = ToProto(b.barrier);
    return;
  }
  if (io.in->has_container()) b.container = FromProto(io.in->container());
  if (io.in->has_barrier()) b.barrier = FromProto(io.in->barrier());
}

void Bind(const Io<v1::CheckSpec>& io, RunCheckOptions& c) {
  using P = v1::CheckSpec;
  ERO_FIELD(substeps, c.substeps, 0, 64);
  ERO_FIELD(alarm_loss, c.alarm_loss, 0, 1);
}

}  // namespace

EvaluationOptions EvaluationPlan::For(std::size_t index) const {
  EvaluationOptions options = base;
  options.environment = environments[index];
  return options;
}

StatusOr<EvaluationPlan> EvaluationFromSpec(const v1::EvaluationSpec& e, const std::string& path) {
  EvaluationPlan plan;
  Status status;
  EvaluationOptions& base = plan.base;
  if (e.has_seconds()) base.seconds = e.seconds();
  switch (e.fitness()) {
    case v1::EvaluationSpec::FITNESS_UNSPECIFIED:
    case v1::EvaluationSpec::DISTANCE:
      base.fitness = FitnessMeasure::kDistance;
      break;
    case v1::EvaluationSpec::SPEED:
      base.fitness = FitnessMeasure::kSpeed;
      break;
    case v1::EvaluationSpec::TARGET:
      base.fitness = FitnessMeasure::kTarget;
      break;
    default:
      return InvalidArgumentError(
          fmt::format("{}.fitness: unknown value {}", path, static_cast<int>(e.fitness())));
  }
  Bind(Reading(e.physics(), path + ".physics", &status), base.physics);
  Bind(Reading(e.watchdog(), path + ".watchdog", &status), base.watchdog);
  Bind(Reading(e.validity(), path + ".validity", &status), base.validity);
  Bind(Reading(e.learning(), path + ".learning", &status), base.learning);
  Bind(Reading(e.check(), path + ".check", &status), plan.check);
  if (e.environments_size() > 16) {
    return InvalidArgumentError(path + ".environments: at most 16");
  }
  for (int i = 0; i < e.environments_size(); ++i) {
    const v1::EnvironmentSpec& env = e.environments(i);
    const std::string where = fmt::format("{}.environments[{}]", path, i);
    std::optional<Environment> named = Environment::Named(env.name());
    if (!named) {
      return InvalidArgumentError(
          fmt::format("{}.name: {}", where, Environment::Unknown(env.name())));
    }
    if (env.has_gravity()) named->gravity = env.gravity();
    if (env.has_drag_factor()) named->drag_factor = env.drag_factor();
    if (env.has_floor()) named->floor = env.floor();
    if (env.has_barrier()) {
      if (!named->barrier) {
        return InvalidArgumentError(
            fmt::format("{}.barrier: only the barrier environment has one", where));
      }
      Bind(Reading(env.barrier(), fmt::format("{}.barrier", where), &status), *named->barrier);
    }
    plan.environments.push_back(*named);
  }
  if (plan.environments.empty()) plan.environments.push_back(Environment{});
  for (std::size_t i = 0; i < plan.environments.size() && status.ok(); ++i) {
    if (Status s = ValidateEvaluationOptions(plan.For(i), fmt::format("environments[{}]", i));
        !s.ok()) {
      status = InvalidArgumentError(fmt::format("{}.{}", path, s.message()));
    }
  }
  ERO_RETURN_IF_ERROR(status);
  return plan;
}

v1::EvaluationSpec SpecFromEvaluation(const EvaluationPlan& plan) {
  EvaluationPlan o = plan;  // Bind writes from mutable references
  Status unused;
  v1::EvaluationSpec spec;
  v1::EvaluationSpec* e = &spec;
  EvaluationOptions& base = o.base;
  e->set_seconds(base.seconds);
  e->set_fitness(base.fitness == FitnessMeasure::kSpeed    ? v1::EvaluationSpec::SPEED
                 : base.fitness == FitnessMeasure::kTarget ? v1::EvaluationSpec::TARGET
                                                           : v1::EvaluationSpec::DISTANCE);
  for (Environment& env : o.environments) {
    v1::EnvironmentSpec* out = e->add_environments();
    out->set_name(env.name);
    out->set_gravity(env.gravity);
    out->set_drag_factor(env.drag_factor);
    out->set_floor(env.floor);
    if (env.barrier) Bind(Writing(out->mutable_barrier(), "", &unused), *env.barrier);
  }
  Bind(Writing(e->mutable_learning(), "", &unused), base.learning);
  Bind(Writing(e->mutable_physics(), "", &unused), base.physics);
  Bind(Writing(e->mutable_watchdog(), "", &unused), base.watchdog);
  Bind(Writing(e->mutable_validity(), "", &unused), base.validity);
  Bind(Writing(e->mutable_check(), "", &unused), o.check);

  return spec;
}

}  // namespace ero

// Settings of one simulated evaluation: physics (2.2.4), watchdog (2.2.4), environment (2.2.4,
// 3.4) and fitness. Every field has the thesis value where the thesis gives one; the others
// are the open points the thesis leaves to us, chosen and justified in docs/physics.md.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "common/math/obb.h"
#include "common/phenotype/validity.h"
#include "common/status/status.h"

namespace ero {

// The longest effector average a simulation supports.
inline constexpr int kMaxEffectorWindow = 32;

struct PhysicsOptions {
  // 2.2.4.
  int steps_per_second = 60;  // simulation steps per simulated second
  double cfm = 0.01;          // ODE constraint force mixing
  double erp = 0.2;           // ODE error reduction parameter
  int solver_iterations = 20; // ODE QuickStep iterations (ODE's default)
  // ODE steps per simulation step, the controller's held over them: 1 is the thesis's; more
  // give a reference to measure the integration's error against (docs/physics.md, watchdog).
  int substeps = 1;
  // ODE's finite rotation mode: each body turns over a step by the exact rotation of its
  // angular velocity, not ODE's first-order update, whose error fast-turning parts feel most.
  bool finite_rotation = false;
  // ODE's big-matrix step (dWorldStep: the constraints solved exactly, a Dantzig LCP) instead of
  // QuickStep's iterations; the physics seed then orders nothing.
  bool exact_step = false;

  // Open points, calibrated against the thesis's results (docs/physics.md).
  double density = 1.0;          // kg/m^3 of every box
  double drag = 0.3;             // viscous force per m^2 of face and m/s of normal speed, N s/m^3
  double torque_per_mass = 8.0;  // effector torque at value 1 per kg of the lighter part, N m/kg
  double joint_limit = 1.4;      // stop on every rotational axis, +- radians; 0: none (Table 2.1)
  // 0: joint_limit is a hard ODE stop. > 0: Sims's soft limit instead, a restoring torque of
  // this many times the joint's torque at effector value 1 per radian beyond joint_limit.
  double limit_spring = 0.0;
  // Multiplies the drag against a box's rotation about its own centre: 1 integrates 2.2.4's
  // force over each face; 0 takes it at each face's centre ("the velocity of the face").
  double spin_drag = 1.0;
  // 0: an effector's torque does not depend on its joint's speed. > 0: a motor's torque-speed
  // line: the torque that drives a DOF the way it already turns falls with the DOF's speed, to
  // none at this many rad/s (braking torque is whole).
  double max_joint_speed = 8.0;
  // Whether parts that no joint joins collide with each other (the environment's walls and
  // floor always collide with every part).
  bool self_collision = true;
  double friction = 0.5;         // Coulomb friction coefficient of every contact
  int effector_window = 10;      // 2.2.2: effector values averaged over this many steps (1..32)
};

// 2.2.4's watchdog. The thresholds mark where ODE's 60 Hz integration stops being trustworthy
// (measured against runs at 16 ODE steps per step, docs/physics.md), not how fast a good
// swimmer may go.
struct WatchdogOptions {
  double max_separation = 0.05;     // distance between a joint's two anchor points, m
  double max_linear_speed = 10.0;   // of any part, m/s (1/6 m per step: no tunnelling)
  double max_angular_speed = 30.0;  // of any part, rad/s (1/2 rad per step)
  // Oscillation detector: a part whose velocity reverses more than `max_reversals` times within
  // `oscillation_window` steps, at speeds above `oscillation_min_speed`, oscillates too fast.
  // Both linear and angular velocity are watched.
  int oscillation_window = 60;  // steps, 1..64
  int max_reversals = 20;
  double oscillation_min_speed = 0.05;    // m/s
  double oscillation_min_spin = 0.5;      // rad/s
};

// 4.2.2, Fig. 4.1: a closed box of water with a hollow box over the start, its bottom face
// missing, and the target straight above the start at the top of the container. Coordinates
// are the start's: the creature's centre of mass starts at the origin, z is vertical (an open
// point, docs/physics.md), the cup's open bottom is at z = 0.
struct BarrierContainer {
  Eigen::Vector3d container{20.0, 20.0, 25.0};  // inner sizes, m
  Eigen::Vector3d barrier{10.0, 10.0, 5.0};     // outer sizes of the cup, m
  double floor_gap = 2.5;        // from the container's floor up to the cup's open bottom, m
  double target_distance = 20.0; // from the start straight up to the target, m
  double wall = 0.2;             // thickness of the cup's walls, m

  Eigen::Vector3d target() const { return {0.0, 0.0, target_distance}; }
};

// The world a creature is evaluated in (2.2.4 water; 3.4 sea floor and low viscosity; 4.2.2
// the barrier container).
struct Environment {
  std::string name = "water";
  double gravity = 0.0;      // m/s^2, along -z
  double drag_factor = 1.0;  // multiplies PhysicsOptions::drag
  bool floor = false;        // a plane at z = 0; the creature starts with its lowest point on it
  std::optional<BarrierContainer> barrier;

  // The named environments: "water", "sea-floor", "low-viscosity", "barrier".
  static std::optional<Environment> Named(std::string_view name);
  // The presets' names, and the error for a name that is none of them ("unknown environment
  // 'lava' (choose water, sea-floor, low-viscosity or barrier)", with a "did you mean").
  static const std::vector<std::string>& Names();
  static std::string Unknown(std::string_view name);
};

// The fixed boxes of an environment: the container's six walls and the cup's five.
std::vector<OrientedBox> EnvironmentBoxes(const Environment& environment);

enum class FitnessMeasure {
  kDistance,  // 4.2.1: distance between the centre of mass at start and end, m
  kSpeed,     // 3.3: that distance divided by the simulated time, m/s
  kTarget,    // Eq. 4.2: max(0, d(start, target) - d(end, target)), m (needs a target)
};

// Algorithm 3.2.1: hill climbing over the block sizes before the final test.
struct LearningOptions {
  bool enabled = false;
  int steps = 8;              // N (3.3)
  double step_seconds = 2.0;  // t_learn (3.3); the final test lasts EvaluationOptions::seconds
  double adjustment = 0.05;   // each side moves by U(-a, a) per step (3.4.1)
  double max_side = 1.0;      // 3.4.1: no side beyond this ...
  double min_volume = 0.008;  // ... and no block below this volume
};

struct EvaluationOptions {
  double seconds = 60.0;  // simulated time of the test (4.2.1)
  FitnessMeasure fitness = FitnessMeasure::kDistance;
  LearningOptions learning;
  Environment environment;
  PhysicsOptions physics;
  WatchdogOptions watchdog;
  ValidityOptions validity;
};

// The random streams of one evaluation.
struct EvaluationSeed {
  EvaluationSeed(std::uint64_t physics_seed = 0, std::uint64_t learning_seed = 0)  // NOLINT
      : physics(physics_seed), learning(learning_seed) {}
  std::uint64_t physics;   // the solver's constraint ordering
  std::uint64_t learning;  // lifetime learning's adjustments (3.2)
  friend bool operator==(const EvaluationSeed&, const EvaluationSeed&) = default;
};

// OK, or InvalidArgument naming the first field out of its range (e.g. a test shorter than one
// step, a non-positive density, an effector window beyond 32); the environment's fields are
// named under `environment` (a spec names them "environments[1]").
Status ValidateEvaluationOptions(const EvaluationOptions& options,
                                 std::string_view environment = "environment");

}  // namespace ero

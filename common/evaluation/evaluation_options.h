// Settings of one simulated evaluation: physics (2.2.4), watchdog (2.2.4), environment (2.2.4,
// 3.4) and fitness. Every field has the thesis value where the thesis gives one; the others
// are the open points of DESIGN.md, chosen and justified in docs/physics.md.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "phenotype/validity.h"
#include "status/status.h"

namespace ero {

// The longest effector average a simulation supports.
inline constexpr int kMaxEffectorWindow = 32;

struct PhysicsOptions {
  // 2.2.4.
  int steps_per_second = 60;  // simulation steps per simulated second
  double cfm = 0.01;          // ODE constraint force mixing
  double erp = 0.2;           // ODE error reduction parameter
  int solver_iterations = 20; // ODE QuickStep iterations (ODE's default)

  // Open points (docs/physics.md).
  double density = 1.0;         // kg/m^3 of every box
  double drag = 1.0;            // viscous force per m^2 of face and m/s of normal speed, N s/m^3
  double torque_per_mass = 32.0; // effector torque at value 1 per kg of the lighter part, N m/kg
  double joint_limit = 1.4;     // stop on every rotational axis of every joint, +- radians
  double friction = 0.5;        // Coulomb friction coefficient of every contact
  int effector_window = 10;     // 2.2.2: effector values averaged over this many steps (1..32)
};

struct WatchdogOptions {
  double max_separation = 0.2;      // distance between a joint's two anchor points, m
  double max_linear_speed = 20.0;   // of any part, m/s
  double max_angular_speed = 50.0;  // of any part, rad/s
  // Oscillation detector: a part whose velocity reverses more than `max_reversals` times within
  // `oscillation_window` steps, at speeds above `oscillation_min_speed`, oscillates too fast.
  // Both linear and angular velocity are watched.
  int oscillation_window = 60;  // steps, 1..64
  int max_reversals = 20;
  double oscillation_min_speed = 0.05;    // m/s
  double oscillation_min_spin = 0.5;      // rad/s
};

// The world a creature is evaluated in (2.2.4 water; 3.4 sea floor and low viscosity).
struct Environment {
  std::string name = "water";
  double gravity = 0.0;      // m/s^2, along -z
  double drag_factor = 1.0;  // multiplies PhysicsOptions::drag
  bool floor = false;        // a plane at z = 0; the creature starts with its lowest point on it

  // The named environments: "water", "sea-floor", "low-viscosity".
  static std::optional<Environment> Named(std::string_view name);
};

enum class FitnessMeasure {
  kDistance,  // 4.2.1: distance between the centre of mass at start and end, m
  kSpeed,     // 3.3: that distance divided by the simulated time, m/s
};

struct EvaluationOptions {
  double seconds = 60.0;  // simulated time of the test (4.2.1)
  FitnessMeasure fitness = FitnessMeasure::kDistance;
  Environment environment;
  PhysicsOptions physics;
  WatchdogOptions watchdog;
  ValidityOptions validity;
};

// OK, or InvalidArgument naming the first field out of its range (e.g. a test shorter than one
// step, a non-positive density, an effector window beyond 32).
Status ValidateEvaluationOptions(const EvaluationOptions& options);

}  // namespace ero

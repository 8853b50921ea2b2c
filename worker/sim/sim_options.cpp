#include "sim/sim_options.h"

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

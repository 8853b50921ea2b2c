// Neuron transfer functions of Table 2.2. Outputs lie in [-1, 1].
#pragma once

#include <cmath>
#include <numbers>

namespace ero {

// Table 2.2: 1 / (1 + e^{-5 (x - b)}).
inline double Sigmoid(double x, double bias) { return 1.0 / (1.0 + std::exp(-5.0 * (x - bias))); }

// Table 2.2: phase += x dt / 1.5, then 2 frac(phase) - 1.
inline double OscSaw(double x, double dt, double& phase) {
  phase += x * dt / 1.5;
  return 2.0 * (phase - std::floor(phase)) - 1.0;
}

// Table 2.2: phase += x dt / 1.5, then cos(2 pi phase).
inline double OscWave(double x, double dt, double& phase) {
  phase += x * dt / 1.5;
  return std::cos(2.0 * std::numbers::pi * phase);
}

}  // namespace ero

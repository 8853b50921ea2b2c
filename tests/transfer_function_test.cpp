#include "worker/control/transfer_function.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace ero {
namespace {

TEST(TransferFunctionTest, SigmoidMatchesTable22) {
  EXPECT_DOUBLE_EQ(Sigmoid(0.3, 0.3), 0.5);
  EXPECT_DOUBLE_EQ(Sigmoid(1.0, 0.2), 1.0 / (1.0 + std::exp(-5.0 * 0.8)));
  EXPECT_DOUBLE_EQ(Sigmoid(-1.0, 0.0), 1.0 / (1.0 + std::exp(5.0)));
}

TEST(TransferFunctionTest, OscillatorsIntegrateTheirPhase) {
  const double dt = 1.0 / 60.0;
  double saw = 0.0;
  double wave = 0.0;
  // Input 1.5 advances the phase by dt per step: one cycle per second.
  for (int step = 1; step <= 90; ++step) {
    const double s = OscSaw(1.5, dt, saw);
    const double w = OscWave(1.5, dt, wave);
    const double phase = step * dt;
    EXPECT_NEAR(saw, phase, 1e-12);
    EXPECT_NEAR(s, 2.0 * (phase - std::floor(phase)) - 1.0, 1e-9);
    EXPECT_NEAR(w, std::cos(2.0 * std::numbers::pi * phase), 1e-12);
    EXPECT_GE(s, -1.0);
    EXPECT_LE(s, 1.0);
  }
  // Negative input runs the phase backwards; the fractional part stays in [0, 1).
  double back = 0.0;
  EXPECT_NEAR(OscSaw(-1.5, 0.25, back), 2.0 * 0.75 - 1.0, 1e-12);
}

}  // namespace
}  // namespace ero

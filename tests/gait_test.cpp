#include "worker/sim/gait.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace ero {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDt = 1.0 / 15.0;  // the tracker's 15 Hz samples, 50 s

// A joint swinging at `hz` with `amplitude` rad, `lag` rad behind phase zero.
std::vector<float> Swing(double hz, double amplitude, double lag) {
  std::vector<float> out;
  for (int k = 0; k < 750; ++k) {
    out.push_back(static_cast<float>(amplitude * std::sin(2 * kPi * hz * k * kDt - lag)));
  }
  return out;
}

TEST(GaitTest, AWaveTravellingDownAChainCountsEveryJointOfIt) {
  // Joints 0 -> 1 -> 2 -> 3, each 60 degrees behind its parent.
  std::vector<std::vector<float>> joints;
  for (int j = 0; j < 4; ++j) joints.push_back(Swing(0.7, 0.5, j * kPi / 3));
  EXPECT_EQ(TravellingWaveJoints(joints, {-1, 0, 1, 2}, kDt), 4);
  // The same chain with the wave running the other way.
  std::vector<std::vector<float>> back;
  for (int j = 0; j < 4; ++j) back.push_back(Swing(0.7, 0.5, -j * kPi / 3));
  EXPECT_EQ(TravellingWaveJoints(back, {-1, 0, 1, 2}, kDt), 4);
}

TEST(GaitTest, JointsInPhaseOrInAntiPhaseAreNoWave) {
  const std::vector<int> chain = {-1, 0, 1};
  EXPECT_EQ(TravellingWaveJoints({Swing(0.7, 0.5, 0), Swing(0.7, 0.5, 0), Swing(0.7, 0.5, 0)},
                                 chain, kDt),
            0);
  EXPECT_EQ(TravellingWaveJoints({Swing(0.7, 0.5, 0), Swing(0.7, 0.5, kPi), Swing(0.7, 0.5, 0)},
                                 chain, kDt),
            0);
}

TEST(GaitTest, AWaveNeedsNeighboursThatSwingAtOneBeatAndSwingAtAll) {
  const std::vector<int> chain = {-1, 0, 1};
  // The middle joint beats at another frequency: no link on either side of it.
  EXPECT_EQ(TravellingWaveJoints(
                {Swing(0.7, 0.5, 0), Swing(1.9, 0.5, kPi / 2), Swing(0.7, 0.5, kPi)}, chain, kDt),
            0);
  // A joint that barely moves is no part of a wave.
  EXPECT_EQ(TravellingWaveJoints(
                {Swing(0.7, 0.5, 0), Swing(0.7, 0.5, kPi / 2), Swing(0.7, 0.02, kPi)}, chain, kDt),
            2);
  // Joints on two branches of the root do not make one chain.
  EXPECT_EQ(TravellingWaveJoints({Swing(0.7, 0.5, 0), Swing(0.7, 0.5, kPi / 2)}, {-1, -1}, kDt),
            0);
}

TEST(GaitTest, ALagThatChangesDirectionBreaksTheChain) {
  // 0 -> 1 lags +60 degrees, 1 -> 2 lags -60: two chains of two.
  EXPECT_EQ(TravellingWaveJoints(
                {Swing(0.7, 0.5, 0), Swing(0.7, 0.5, kPi / 3), Swing(0.7, 0.5, 0)}, {-1, 0, 1},
                kDt),
            2);
}

TEST(GaitTest, TheTrackerCountsWholeTurnsThroughTheWrappedReading) {
  // Part 1 hangs from the root on a hinge that turns 0.2 rad a step, one way, for 100 steps;
  // part 2 on a universal joint that swings inside +-0.3 rad and is never driven.
  GaitTracker tracker({-1, 0, 1}, {0, 1, 2});
  tracker.Reserve(100);
  double angle = 0.0;
  for (int step = 0; step < 100; ++step) {
    tracker.OnAngle(1, 0, std::remainder(angle, 2 * kPi));
    tracker.OnAngle(2, 0, 0.3 * std::sin(step * 0.3));
    tracker.OnAngle(2, 1, 0.0);
    tracker.NextStep();
    tracker.OnTorque(1, 0.8);
    tracker.OnTorque(2, 0.001);  // below the driven share
    tracker.OnGap(step == 50 ? 0.02 : 0.001);
    angle += 0.2;
  }
  const Gait gait = tracker.Summary(60);
  EXPECT_NEAR(gait.max_turn, 99 * 0.2, 1e-9);
  EXPECT_GT(gait.max_turn, kRotorTurn);
  EXPECT_EQ(gait.driven_joints, 1);
  EXPECT_DOUBLE_EQ(gait.max_gap, 0.02);
  EXPECT_EQ(gait.wave_joints, 0);
}

}  // namespace
}  // namespace ero

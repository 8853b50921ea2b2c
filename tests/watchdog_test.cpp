#include "worker/sim/watchdog.h"

#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ero {
namespace {

using ::testing::HasSubstr;

std::optional<Stop> CheckOne(Watchdog& w, const PartKinematics& k, const JointGap* gap = nullptr) {
  std::vector<PartKinematics> parts = {k};
  std::vector<JointGap> gaps;
  if (gap) gaps.push_back(*gap);
  return w.Check(parts, gaps);
}

TEST(WatchdogTest, QuietPartsPass) {
  Watchdog w(WatchdogOptions{}, 1);
  PartKinematics k;
  k.velocity = {1.0, 0.5, 0.0};
  k.angular_velocity = {3.0, 0.0, 0.0};
  JointGap gap{0, {0, 0, 0}, {0.02, 0, 0}};
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(CheckOne(w, k, &gap).has_value());
}

TEST(WatchdogTest, EachThresholdStopsWithItsReason) {
  const WatchdogOptions options;
  {
    Watchdog w(options, 1);
    PartKinematics k;
    k.position.x() = std::numeric_limits<double>::quiet_NaN();
    const auto stop = CheckOne(w, k);
    ASSERT_TRUE(stop);
    EXPECT_EQ(stop->reason, StopReason::kNotFinite);
  }
  {
    Watchdog w(options, 1);
    PartKinematics k;
    k.velocity = {0, options.max_linear_speed * 1.01, 0};
    const auto stop = CheckOne(w, k);
    ASSERT_TRUE(stop);
    EXPECT_EQ(stop->reason, StopReason::kLinearSpeed);
    EXPECT_THAT(stop->detail, HasSubstr("part 0 moves at"));
  }
  {
    Watchdog w(options, 1);
    PartKinematics k;
    k.angular_velocity = {0, 0, -options.max_angular_speed * 1.01};
    const auto stop = CheckOne(w, k);
    ASSERT_TRUE(stop);
    EXPECT_EQ(stop->reason, StopReason::kAngularSpeed);
  }
  {
    Watchdog w(options, 1);
    JointGap gap{3, {0, 0, 0}, {0, options.max_separation * 1.01, 0}};
    const auto stop = CheckOne(w, PartKinematics{}, &gap);
    ASSERT_TRUE(stop);
    EXPECT_EQ(stop->reason, StopReason::kSeparation);
    EXPECT_THAT(stop->detail, HasSubstr("the joint of part 3"));
  }
}

TEST(WatchdogTest, RapidOscillationStopsSlowOscillationDoesNot) {
  const WatchdogOptions options;
  // Reversing every step: stopped once the window holds more than max_reversals reversals.
  Watchdog fast(options, 1);
  PartKinematics k;
  int stopped_at = -1;
  for (int step = 0; step < options.oscillation_window && stopped_at < 0; ++step) {
    k.velocity = {step % 2 ? 1.0 : -1.0, 0, 0};
    const auto stop = CheckOne(fast, k);
    if (stop) {
      EXPECT_EQ(stop->reason, StopReason::kOscillation);
      stopped_at = step;
    }
  }
  EXPECT_EQ(stopped_at, options.max_reversals + 1);
  // A 3 Hz swing (a reversal every 10 steps) runs for ever.
  Watchdog slow(options, 1);
  for (int step = 0; step < 6000; ++step) {
    k.velocity = {(step / 10) % 2 ? 1.0 : -1.0, 0, 0};
    ASSERT_FALSE(CheckOne(slow, k).has_value()) << step;
  }
  // Spinning back and forth every step is oscillation too.
  Watchdog spin(options, 1);
  PartKinematics turning;
  bool spin_stopped = false;
  for (int step = 0; step < options.oscillation_window && !spin_stopped; ++step) {
    turning.angular_velocity = {0, 0, step % 2 ? 5.0 : -5.0};
    const auto stop = CheckOne(spin, turning);
    spin_stopped = stop.has_value();
    if (stop) {
      EXPECT_THAT(stop->detail, HasSubstr("spin"));
    }
  }
  EXPECT_TRUE(spin_stopped);
  // Jitter below the minimum speed is not oscillation.
  Watchdog still(options, 1);
  for (int step = 0; step < 600; ++step) {
    k.velocity = {step % 2 ? 0.01 : -0.01, 0, 0};
    ASSERT_FALSE(CheckOne(still, k).has_value());
  }
}

}  // namespace
}  // namespace ero

#include "worker/control/effector_filter.h"

#include <gtest/gtest.h>

namespace ero {
namespace {

TEST(EffectorFilterTest, ClipsThenAveragesTheLastTen) {
  EffectorFilter filter(10);
  // The history starts at zero: a step input ramps over ten steps.
  for (int i = 1; i <= 10; ++i) EXPECT_NEAR(filter.Push(1.0), i / 10.0, 1e-12);
  EXPECT_NEAR(filter.Push(1.0), 1.0, 1e-12);
  // Values beyond [-1, 1] count as -1 and 1.
  for (int i = 0; i < 10; ++i) filter.Push(-7.0);
  EXPECT_NEAR(filter.Push(-7.0), -1.0, 1e-12);
  // A mixture: the mean of exactly the last ten clipped values.
  EffectorFilter mixed(10);
  const double values[] = {0.5, 2.0, -0.3, 0.1, 0.9, -5.0, 0.0, 0.4, 0.2, 0.6, 0.7, -0.1};
  double last = 0.0;
  for (double v : values) last = mixed.Push(v);
  const double expected = (-0.3 + 0.1 + 0.9 - 1.0 + 0.0 + 0.4 + 0.2 + 0.6 + 0.7 - 0.1) / 10.0;
  EXPECT_NEAR(last, expected, 1e-12);
}

TEST(EffectorFilterTest, LongRunsDoNotDrift) {
  EffectorFilter filter(10);
  double out = 0.0;
  for (int i = 0; i < 100000; ++i) out = filter.Push((i % 7) * 0.1 - 0.3);
  double sum = 0.0;
  for (int i = 100000 - 10; i < 100000; ++i) sum += (i % 7) * 0.1 - 0.3;
  EXPECT_NEAR(out, sum / 10.0, 1e-12);
}

}  // namespace
}  // namespace ero

#include "common/stats/statistics.h"

#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

namespace ero {
namespace {

TEST(StatisticsTest, MeanAndSampleStandardDeviation) {
  const std::vector<double> v = {2, 4, 4, 4, 5, 5, 7, 9};
  EXPECT_DOUBLE_EQ(Mean(v), 5.0);
  EXPECT_NEAR(StandardDeviation(v), std::sqrt(32.0 / 7.0), 1e-12);
  EXPECT_EQ(StandardDeviation(std::vector<double>{3.0}), 0.0);
}

TEST(StatisticsTest, StudentPMatchesClosedForms) {
  // One degree of freedom is Cauchy: p = 1 - (2/pi) atan|t|; two: p = 1 - |t| / sqrt(2 + t^2).
  for (double t : {0.0, 0.3, 1.0, 2.5, 10.0}) {
    EXPECT_NEAR(StudentTwoSidedP(t, 1.0), 1.0 - 2.0 / std::numbers::pi * std::atan(t), 1e-10) << t;
    EXPECT_NEAR(StudentTwoSidedP(t, 2.0), 1.0 - t / std::sqrt(2.0 + t * t), 1e-10) << t;
  }
  // Many degrees of freedom approach the normal: p(1.96) = 0.05.
  EXPECT_NEAR(StudentTwoSidedP(1.959964, 1e7), 0.05, 1e-5);
}

TEST(StatisticsTest, WelchTTestByHand) {
  // a = {1, 3}, b = {4, 6}: means 2 and 5, sample variances 2 and 2, n = 2 each, so
  // se^2 = 2/2 + 2/2 = 2, t = -3 / sqrt(2), and df = 2^2 / (1^2/1 + 1^2/1) = 2, where the
  // two-sided p is 1 - |t| / sqrt(2 + t^2) = 1 - sqrt(4.5) / sqrt(6.5).
  const std::vector<double> a = {1, 3};
  const std::vector<double> b = {4, 6};
  const WelchResult r = WelchTTest(a, b);
  EXPECT_NEAR(r.t, -3.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.df, 2.0, 1e-12);
  EXPECT_NEAR(r.p, 1.0 - std::sqrt(4.5) / std::sqrt(6.5), 1e-10);
  // Unequal variances lower the degrees of freedom below n_a + n_b - 2.
  const std::vector<double> c = {1, 2, 2, 3};
  const std::vector<double> d = {3, 5, 5, 7};
  const WelchResult u = WelchTTest(c, d);
  EXPECT_LT(u.df, 6.0);
  EXPECT_GT(u.df, 3.0);
  EXPECT_LT(u.p, 0.05);
  EXPECT_NEAR(WelchTTest(a, a).p, 1.0, 1e-12);
  EXPECT_EQ(WelchTTest(std::vector<double>{1, 1}, std::vector<double>{2, 2}).p, 0.0);
}

}  // namespace
}  // namespace ero

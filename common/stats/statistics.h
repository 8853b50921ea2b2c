// Summary statistics and Welch's t-test, for comparing experiment configurations over seeds.
#pragma once

#include <span>

namespace ero {

double Mean(std::span<const double> values);
// The sample standard deviation (n - 1); 0 for fewer than two values.
double StandardDeviation(std::span<const double> values);

// The regularized incomplete beta function I_x(a, b), x in [0, 1], a, b > 0.
double RegularizedIncompleteBeta(double x, double a, double b);

// Two-sided p-value of Student's t distribution with `df` degrees of freedom at `t`.
double StudentTwoSidedP(double t, double df);

struct WelchResult {
  double t = 0.0;
  double df = 0.0;
  double p = 1.0;  // two-sided
};

// Welch's unequal-variance t-test of the means of `a` and `b` (each at least two values; with
// fewer, p is 1). Both samples constant: p is 0 when their means differ, else 1.
WelchResult WelchTTest(std::span<const double> a, std::span<const double> b);

}  // namespace ero

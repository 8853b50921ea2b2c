#include "common/phenotype/anchor.h"

#include <cmath>
#include <random>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "tests/test_genomes.h"

namespace ero {
namespace {

using ero::testing::kPi;

void ExpectVec(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, 1e-12) << actual.transpose() << " vs "
                                                      << expected.transpose();
}

TEST(AnchorTest, FaceCentresAndFrames) {
  const Eigen::Vector3d h(0.5, 0.25, 0.1);
  // +x face: n = +x, u = +y, v = n x u = +z.
  AnchorFrame f = ComputeAnchor({0.0, 0.0}, h);
  ExpectVec(f.point, {0.5, 0, 0});
  ExpectVec(f.axes.col(0), {1, 0, 0});
  ExpectVec(f.axes.col(1), {0, 1, 0});
  ExpectVec(f.axes.col(2), {0, 0, 1});
  // -x face: n = -x, u = +y, v = -z.
  f = ComputeAnchor({kPi, 0.0}, h);
  ExpectVec(f.point, {-0.5, 0, 0});
  ExpectVec(f.axes.col(0), {-1, 0, 0});
  ExpectVec(f.axes.col(2), {0, 0, -1});
  // +y face: n = +y, u = +z, v = +x.
  f = ComputeAnchor({kPi / 2, 0.0}, h);
  ExpectVec(f.point, {0, 0.25, 0});
  ExpectVec(f.axes.col(1), {0, 0, 1});
  ExpectVec(f.axes.col(2), {1, 0, 0});
  // Top: beta = pi/2 hits +z whatever alpha is.
  f = ComputeAnchor({1.234, kPi / 2}, h);
  ExpectVec(f.point, {0, 0, 0.1});
  EXPECT_EQ(f.face_axis, 2);
}

TEST(AnchorTest, GeneralDirectionHitsTheFirstFace) {
  // Direction (cos b cos a, cos b sin a, sin b) with a = 0.3, b = 0.2 on a unit cube leaves
  // through +x at t = 1 / d_x.
  const double a = 0.3, b = 0.2;
  const Eigen::Vector3d d(std::cos(b) * std::cos(a), std::cos(b) * std::sin(a), std::sin(b));
  const AnchorFrame f = ComputeAnchor({a, b}, Eigen::Vector3d(1, 1, 1));
  ExpectVec(f.point, d / d.x());
  EXPECT_EQ(f.face_axis, 0);
  // On a box long in y the same direction leaves through +y... only if it gets there first:
  // half extents (5, 0.1, 5) make the y face nearest.
  const AnchorFrame g = ComputeAnchor({a, b}, Eigen::Vector3d(5, 0.1, 5));
  EXPECT_EQ(g.face_axis, 1);
  ExpectVec(g.point, d * (0.1 / d.y()));
}

TEST(AnchorTest, EdgesPickTheLowerAxis) {
  const AnchorFrame f = ComputeAnchor({kPi / 4, 0.0}, Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(f.face_axis, 0);
  ExpectVec(f.point, {1, 1, 0});
}

TEST(AnchorTest, EveryAnchorLiesOnTheSurfaceWithARightHandedFrame) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> alpha(0, 2 * kPi), beta(-kPi / 2, kPi / 2),
      side(0.01, 1.0);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d h(side(rng), side(rng), side(rng));
    const AnchorFrame f = ComputeAnchor({alpha(rng), beta(rng)}, h);
    const Eigen::Vector3d scaled = f.point.cwiseQuotient(h).cwiseAbs();
    EXPECT_NEAR(scaled.maxCoeff(), 1.0, 1e-9);
    EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-12);
    EXPECT_NEAR((f.axes.transpose() * f.axes - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
    // n is the outward normal of the face the point is on.
    EXPECT_NEAR(f.axes.col(0).dot(f.point), h[f.face_axis], 1e-9);
  }
}

}  // namespace
}  // namespace ero

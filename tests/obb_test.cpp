#include "common/math/obb.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace ero {
namespace {

OrientedBox Cube(const Eigen::Vector3d& centre, double half,
                 const Eigen::Matrix3d& axes = Eigen::Matrix3d::Identity()) {
  return OrientedBox{centre, axes, Eigen::Vector3d::Constant(half)};
}

TEST(ObbTest, AxisAlignedDepths) {
  EXPECT_NEAR(PenetrationDepth(Cube({0, 0, 0}, 0.5), Cube({0.8, 0, 0}, 0.5)), 0.2, 1e-12);
  EXPECT_NEAR(PenetrationDepth(Cube({0, 0, 0}, 0.5), Cube({1.0, 0, 0}, 0.5)), 0.0, 1e-12);
  EXPECT_LT(PenetrationDepth(Cube({0, 0, 0}, 0.5), Cube({1.5, 0, 0}, 0.5)), 0.0);
  EXPECT_TRUE(Overlap(Cube({0, 0, 0}, 0.5), Cube({0.9, 0.9, 0.9}, 0.5), 1e-4));
}

TEST(ObbTest, RotatedBoxesUseTheirOwnAxes) {
  // A cube turned 45 degrees about z reaches sqrt(2)/2 along x.
  const Eigen::Matrix3d r = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const OrientedBox a = Cube({0, 0, 0}, 0.5);
  EXPECT_TRUE(Overlap(a, Cube({1.1, 0, 0}, 0.5, r), 1e-4));
  EXPECT_FALSE(Overlap(a, Cube({1.3, 0, 0}, 0.5, r), 1e-4));
  // Corner-to-corner: apart along the diagonal although the axis-aligned extents overlap.
  EXPECT_FALSE(Overlap(a, Cube({1.2, 1.2, 0}, 0.5, r), 1e-4));
}

// Overlap of the projections of two boxes on the unit axis l (positive: they overlap along l).
double Projection(const OrientedBox& a, const OrientedBox& b, const Eigen::Vector3d& l) {
  double r = 0.0;
  for (int i = 0; i < 3; ++i) {
    r += a.half_extents[i] * std::abs(a.axes.col(i).dot(l)) +
         b.half_extents[i] * std::abs(b.axes.col(i).dot(l));
  }
  return r - std::abs((b.centre - a.centre).dot(l));
}

TEST(ObbTest, EdgeAxesSeparateBoxesThatEveryFaceAxisOverlaps) {
  // Two unit-half cubes: a axis-aligned at the origin, b turned 45 degrees about x then z. At
  // (0.5, 2.5, 2.25) they overlap along all six face axes, yet an edge-edge axis separates
  // them by more than half a metre.
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const OrientedBox a = Cube({0, 0, 0}, 1.0);
  OrientedBox b = Cube({0.5, 2.5, 2.25}, 1.0, r);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(Projection(a, b, a.axes.col(i)), 0.1);
    EXPECT_GT(Projection(a, b, b.axes.col(i)), 0.1);
  }
  EXPECT_LT(PenetrationDepth(a, b), -0.5);
  EXPECT_FALSE(Overlap(a, b, 1e-4));
  // Closer, they do overlap.
  b.centre = {0.5, 1.5, 1.25};
  EXPECT_TRUE(Overlap(a, b, 1e-4));
}

}  // namespace
}  // namespace ero

#include "math/obb.h"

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

TEST(ObbTest, EdgeAxesSeparateCrossedBoxes) {
  // Bar a along x; bar b along (0, cos 45, sin 45) centred at height c. Their extents overlap
  // along every face axis; only the edge axis x cross b = (0, -sin 45, cos 45) can separate
  // them, where the gap 0.707 c must exceed 0.1 (sin + cos) + 0.1 = 0.2414.
  const OrientedBox a{{0, 0, 0}, Eigen::Matrix3d::Identity(), {2, 0.1, 0.1}};
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  OrientedBox b{{0, 0, 0.36}, r, {2, 0.1, 0.1}};
  EXPECT_FALSE(Overlap(a, b, 1e-4));
  EXPECT_NEAR(PenetrationDepth(a, b), 0.2414 - 0.36 * std::sqrt(0.5), 1e-3);
  b.centre.z() = 0.3;
  EXPECT_TRUE(Overlap(a, b, 1e-4));
}

}  // namespace
}  // namespace ero

#include "worker/sim/drag.h"

#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace ero {
namespace {

// The drag of 2.2.4 summed over a fine grid on each face: force -c (v(r) . n) n dA per cell.
Wrench NumericDrag(const Eigen::Vector3d& h, double c, const Eigen::Matrix3d& rotation,
                   const Eigen::Vector3d& v, const Eigen::Vector3d& w) {
  const int cells = 200;
  Wrench out;
  for (int axis = 0; axis < 3; ++axis) {
    const int j = (axis + 1) % 3, l = (axis + 2) % 3;
    const double area = (2 * h[j] / cells) * (2 * h[l] / cells);
    for (double sign : {-1.0, 1.0}) {
      for (int a = 0; a < cells; ++a) {
        for (int b = 0; b < cells; ++b) {
          Eigen::Vector3d local = Eigen::Vector3d::Zero();
          local[axis] = sign * h[axis];
          local[j] = -h[j] + (a + 0.5) * 2 * h[j] / cells;
          local[l] = -h[l] + (b + 0.5) * 2 * h[l] / cells;
          const Eigen::Vector3d r = rotation * local;
          const Eigen::Vector3d n = rotation.col(axis) * sign;
          const Eigen::Vector3d velocity = v + w.cross(r);
          const Eigen::Vector3d f = -c * velocity.dot(n) * area * n;
          out.force += f;
          out.torque += r.cross(f);
        }
      }
    }
  }
  return out;
}

TEST(DragTest, CoefficientsOfAFaceIntegral) {
  const Eigen::Vector3d h(0.5, 0.25, 0.1);
  const DragCoefficients k = BoxDragCoefficients(h, 2.0);
  // Two faces of area (0.5 * 0.2) each see v_x: 2 * 2 * 0.1.
  EXPECT_DOUBLE_EQ(k.linear.x(), 0.4);
  EXPECT_DOUBLE_EQ(k.linear.y(), 2 * 2.0 * (1.0 * 0.2));
  EXPECT_DOUBLE_EQ(k.linear.z(), 2 * 2.0 * (1.0 * 0.5));
}

TEST(DragTest, MatchesTheFaceIntegralForAnyMotion) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), side(0.05, 0.6);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Vector3d h(side(rng), side(rng), side(rng));
    const Eigen::Matrix3d rotation =
        Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
    const Eigen::Vector3d v(u(rng), u(rng), u(rng));
    const Eigen::Vector3d w(3 * u(rng), 3 * u(rng), 3 * u(rng));
    const Wrench exact = DragWrench(BoxDragCoefficients(h, 1.3), rotation, v, w);
    const Wrench numeric = NumericDrag(h, 1.3, rotation, v, w);
    EXPECT_NEAR((exact.force - numeric.force).norm(), 0.0, 1e-9 + 1e-6 * numeric.force.norm());
    EXPECT_NEAR((exact.torque - numeric.torque).norm(), 0.0, 1e-4 * numeric.torque.norm() + 1e-9);
  }
}

TEST(DragTest, OpposesMotion) {
  const DragCoefficients k = BoxDragCoefficients({0.3, 0.2, 0.1}, 1.0);
  const Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  const Wrench w = DragWrench(k, r, {1.0, -2.0, 0.5}, {0.3, 0.1, -0.7});
  EXPECT_LT(w.force.dot(Eigen::Vector3d(1.0, -2.0, 0.5)), 0.0);
  EXPECT_LT(w.torque.dot(Eigen::Vector3d(0.3, 0.1, -0.7)), 0.0);
}

TEST(DragTest, StableCoefficientsNeverOvershoot) {
  DragCoefficients exact;
  exact.linear = {1e-3, 1.0, 1e4};
  exact.angular = {1e-6, 1.0, 1e6};
  const double mass = 0.5, dt = 1.0 / 60.0;
  const Eigen::Vector3d inertia(0.01, 0.01, 0.01);
  const DragCoefficients s = StableDragCoefficients(exact, mass, inertia, dt);
  // Small damping is unchanged; large damping stops the body in one step, never reverses it.
  EXPECT_NEAR(s.linear.x(), 1e-3, 1e-7);
  EXPECT_NEAR(s.angular.x(), 1e-6, 1e-10);
  EXPECT_LT(s.linear.y(), 1.0);
  EXPECT_GT(s.linear.y(), 0.98);
  EXPECT_LE(s.linear.z(), mass / dt);
  EXPECT_NEAR(s.linear.z(), mass / dt, 1e-9);
  EXPECT_NEAR(s.angular.z(), 0.01 / dt, 1e-9);
}

}  // namespace
}  // namespace ero

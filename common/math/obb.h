// Oriented boxes and their overlap test (separating axis theorem), for the validity test
// (thesis 2.2.5). Pure functions.
#pragma once

#include <Eigen/Core>

namespace ero {

struct OrientedBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns: the box's local axes (unit)
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
};

// Penetration depth of `a` and `b`: the smallest overlap along the 15 separating axes; zero or
// negative when the boxes merely touch or are apart (then -depth is a lower bound on the gap
// along the best axis).
double PenetrationDepth(const OrientedBox& a, const OrientedBox& b);

// True when the boxes overlap by more than `tolerance` metres.
inline bool Overlap(const OrientedBox& a, const OrientedBox& b, double tolerance) {
  return PenetrationDepth(a, b) > tolerance;
}

}  // namespace ero

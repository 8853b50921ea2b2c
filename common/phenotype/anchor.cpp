#include "common/phenotype/anchor.h"

#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace ero {

Eigen::Vector3d AnchorDirection(const AnchorAngles& angles) {
  const double cb = std::cos(angles.beta);
  return {cb * std::cos(angles.alpha), cb * std::sin(angles.alpha), std::sin(angles.beta)};
}

AnchorFrame ComputeAnchor(const AnchorAngles& angles, const Eigen::Vector3d& half_extents) {
  const Eigen::Vector3d d = AnchorDirection(angles);
  // The ray from the centre leaves the box through the face it reaches first.
  int face = 0;
  double t = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double component = std::abs(d[i]);
    if (component < 1e-12) continue;
    const double ti = half_extents[i] / component;
    // Relative tolerance so that edges pick the lower axis regardless of rounding.
    if (ti < t * (1.0 - 1e-12)) {
      t = ti;
      face = i;
    }
  }

  AnchorFrame frame;
  frame.face_axis = face;
  frame.point = t * d;
  // Snap the point exactly onto its face.
  frame.point[face] = std::copysign(half_extents[face], d[face]);
  const Eigen::Vector3d n = std::copysign(1.0, d[face]) * Eigen::Vector3d::Unit(face);
  const Eigen::Vector3d u = Eigen::Vector3d::Unit((face + 1) % 3);
  frame.axes.col(0) = n;
  frame.axes.col(1) = u;
  frame.axes.col(2) = n.cross(u);
  return frame;
}

}  // namespace ero

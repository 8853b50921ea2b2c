// Anchor points on a box surface and their local frames (thesis 2.2.1, Fig. 2.12).
#pragma once

#include <Eigen/Core>

#include "common/genome/genome.h"

namespace ero {

// An anchor in box-local coordinates: the point where the (alpha, beta) direction from the
// centre leaves the box, and the right-handed frame there.
struct AnchorFrame {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  // Columns n, u, v: n the outward normal of the face the point lies on, u and v tangent to it.
  // For a face with normal +-e_i: u = e_{(i+1) mod 3}, v = n x u.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  int face_axis = 0;  // i of the face normal +-e_i
};

// Direction (cos b cos a, cos b sin a, sin b) of the anchor angles (Fig. 2.12a).
Eigen::Vector3d AnchorDirection(const AnchorAngles& angles);

// The anchor of `angles` on a box with the given half extents. On an edge or corner, the face
// with the lowest axis index wins, so the result is deterministic.
AnchorFrame ComputeAnchor(const AnchorAngles& angles, const Eigen::Vector3d& half_extents);

}  // namespace ero

#include "common/math/obb.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace ero {
namespace {

// Overlap of the projections of `a` and `b` on the unit axis `l`.
double ProjectedOverlap(const OrientedBox& a, const OrientedBox& b, const Eigen::Vector3d& l) {
  const double ra = a.half_extents.x() * std::abs(a.axes.col(0).dot(l)) +
                    a.half_extents.y() * std::abs(a.axes.col(1).dot(l)) +
                    a.half_extents.z() * std::abs(a.axes.col(2).dot(l));
  const double rb = b.half_extents.x() * std::abs(b.axes.col(0).dot(l)) +
                    b.half_extents.y() * std::abs(b.axes.col(1).dot(l)) +
                    b.half_extents.z() * std::abs(b.axes.col(2).dot(l));
  return ra + rb - std::abs((b.centre - a.centre).dot(l));
}

}  // namespace

double PenetrationDepth(const OrientedBox& a, const OrientedBox& b) {
  double depth = std::numeric_limits<double>::infinity();
  // Face axes of both boxes.
  for (int i = 0; i < 3; ++i) {
    depth = std::min(depth, ProjectedOverlap(a, b, a.axes.col(i)));
    depth = std::min(depth, ProjectedOverlap(a, b, b.axes.col(i)));
  }
  // Edge-edge axes; parallel edges give no new axis.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d l = a.axes.col(i).cross(b.axes.col(j));
      const double norm = l.norm();
      if (norm < 1e-9) continue;
      depth = std::min(depth, ProjectedOverlap(a, b, l / norm));
    }
  }
  return depth;
}

}  // namespace ero

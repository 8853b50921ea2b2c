// Conversions between ODE's arrays and Eigen for the simulation's files (simulation.cpp,
// simulation_joints.cpp). Not for other users.
#pragma once

#include <Eigen/Core>
#include <ode/ode.h>

namespace ero {

inline void SetRotation(dBodyID body, const Eigen::Matrix3d& r) {
  dMatrix3 m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[4 * i + j] = r(i, j);
    m[4 * i + 3] = 0.0;
  }
  dBodySetRotation(body, m);
}

inline Eigen::Matrix3d GetRotation(dBodyID body) {
  const dReal* m = dBodyGetRotation(body);
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = m[4 * i + j];
  }
  return r;
}

inline Eigen::Vector3d ToEigen(const dReal* v) { return {v[0], v[1], v[2]}; }

}  // namespace ero

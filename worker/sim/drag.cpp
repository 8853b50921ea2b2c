#include "worker/sim/drag.h"

#include <cmath>

namespace ero {

DragCoefficients BoxDragCoefficients(const Eigen::Vector3d& h, double c) {
  DragCoefficients k;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const int l = (i + 2) % 3;
    // Two faces with normal +-e_i, each of area 4 h_j h_l, see the whole normal velocity v_i.
    k.linear[i] = 2.0 * c * 4.0 * h[j] * h[l];
    // On a face with normal e_i, rotation about e_j moves the face along e_i at speed w_j * x_l,
    // x_l across [-h_l, h_l]: the face integral of x_l^2 is (2 h_j)(2 h_l^3 / 3). Both faces of
    // the pair add the same torque, about e_j from the pair (i) with l the remaining axis.
    k.angular[j] += 2.0 * c * (4.0 / 3.0) * h[j] * h[l] * h[l] * h[l];
    k.angular[l] += 2.0 * c * (4.0 / 3.0) * h[l] * h[j] * h[j] * h[j];
  }
  return k;
}

namespace {

double Stable(double k, double m, double dt) {
  if (k <= 0.0 || m <= 0.0) return 0.0;
  return m / dt * -std::expm1(-k * dt / m);
}

}  // namespace

DragCoefficients StableDragCoefficients(const DragCoefficients& exact, double mass,
                                        const Eigen::Vector3d& inertia, double dt) {
  DragCoefficients k;
  for (int i = 0; i < 3; ++i) {
    k.linear[i] = Stable(exact.linear[i], mass, dt);
    k.angular[i] = Stable(exact.angular[i], inertia[i], dt);
  }
  return k;
}

Wrench DragWrench(const DragCoefficients& k, const Eigen::Matrix3d& rotation,
                  const Eigen::Vector3d& v, const Eigen::Vector3d& w) {
  const Eigen::Vector3d v_local = rotation.transpose() * v;
  const Eigen::Vector3d w_local = rotation.transpose() * w;
  Wrench out;
  out.force = rotation * (-k.linear.cwiseProduct(v_local)).eval();
  out.torque = rotation * (-k.angular.cwiseProduct(w_local)).eval();
  return out;
}

}  // namespace ero

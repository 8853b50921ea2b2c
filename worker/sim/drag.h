// The viscous drag of water on a box (thesis 2.2.4): on each face, a force against the face
// normal, proportional to the face area and to the normal velocity of the face. Integrated over
// each face, this is a linear damping of the box's velocity and angular velocity along the
// box's own axes (docs/physics.md derives the coefficients). Pure functions.
#pragma once

#include <Eigen/Core>

namespace ero {

// Damping coefficients of a box in its own axes: force_i = -linear_i * v_i and
// torque_i = -angular_i * w_i for velocities in box coordinates.
struct DragCoefficients {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // N s/m
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // N m s
};

// The exact face integrals for a box of the given half extents and drag coefficient `c`
// (force per m^2 of face and m/s of normal speed).
DragCoefficients BoxDragCoefficients(const Eigen::Vector3d& half_extents, double c);

// Coefficients that a step of `dt` seconds can apply without overshooting: each becomes
// (m/dt)(1 - exp(-k dt/m)) for mass (or principal inertia) m, which equals k when k dt/m is small
// and never reverses a velocity when it is large (thin plates in thick fluid).
DragCoefficients StableDragCoefficients(const DragCoefficients& exact, double mass,
                                        const Eigen::Vector3d& inertia, double dt);

struct Wrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

// The drag on a box with world orientation `rotation` (columns: box axes), linear velocity `v`
// and angular velocity `w` (world), both relative to still fluid.
Wrench DragWrench(const DragCoefficients& k, const Eigen::Matrix3d& rotation,
                  const Eigen::Vector3d& v, const Eigen::Vector3d& w);

}  // namespace ero

// The joints of a Simulation (Table 2.1, docs/physics.md): ODE's joint for each genotype joint
// type, its axes in the child's anchor frame, and the stops when the physics asks for them.
#include <cmath>

#include "worker/sim/ode_convert.h"
#include "worker/sim/simulation.h"

namespace ero {
namespace {

// Sets a universal joint's axes. ODE recomputes its reference rotation after each setter and
// complains when the two axes are momentarily parallel, so the order avoids that.
void SetUniversalAxes(dJointID j, const Eigen::Vector3d& first, const Eigen::Vector3d& second) {
  dVector3 current;
  dJointGetUniversalAxis2(j, current);
  auto set1 = [&](const Eigen::Vector3d& v) { dJointSetUniversalAxis1(j, v.x(), v.y(), v.z()); };
  auto set2 = [&](const Eigen::Vector3d& v) { dJointSetUniversalAxis2(j, v.x(), v.y(), v.z()); };
  if (std::abs(first.dot(ToEigen(current))) < 0.9) {
    set1(first);
    set2(second);
    return;
  }
  dJointGetUniversalAxis1(j, current);
  if (std::abs(second.dot(ToEigen(current))) < 0.9) {
    set2(second);
    set1(first);
    return;
  }
  // The axes swap: go through a third axis perpendicular to both.
  set1(first.cross(second).normalized());
  set2(second);
  set1(first);
}

}  // namespace

void Simulation::CreateJoint(const PhenotypePart& spec, Part& part) {
  dWorldID world = world_.get();
  dBodyID parent = parts_[part.parent].body;
  const Eigen::Vector3d a = spec.joint_anchor + offset_;
  const Eigen::Vector3d n = spec.joint_axes.col(0);
  const Eigen::Vector3d u = spec.joint_axes.col(1);
  const Eigen::Vector3d v = spec.joint_axes.col(2);
  // A soft limit (limit_spring > 0) is a torque of ComputeTorques, not an ODE stop.
  const double limit = options_.physics.limit_spring > 0.0 ? 0.0 : options_.physics.joint_limit;

  auto hinge = [&](const Eigen::Vector3d& axis) {
    dJointID j = dJointCreateHinge(world, nullptr);
    dJointAttach(j, parent, part.body);
    dJointSetHingeAnchor(j, a.x(), a.y(), a.z());
    dJointSetHingeAxis(j, axis.x(), axis.y(), axis.z());
    if (limit > 0.0) {
      dJointSetHingeParam(j, dParamLoStop, -limit);
      dJointSetHingeParam(j, dParamHiStop, limit);
    }
    return j;
  };
  // Universal joint: `first` fixed in the parent, `second` turning with the child (Table 2.1's
  // order of rotations).
  auto universal = [&](const Eigen::Vector3d& first, const Eigen::Vector3d& second) {
    dJointID j = dJointCreateUniversal(world, nullptr);
    dJointAttach(j, parent, part.body);
    dJointSetUniversalAnchor(j, a.x(), a.y(), a.z());
    SetUniversalAxes(j, first, second);
    if (limit > 0.0) {
      dJointSetUniversalParam(j, dParamLoStop, -limit);
      dJointSetUniversalParam(j, dParamHiStop, limit);
      dJointSetUniversalParam(j, dParamLoStop2, -limit);
      dJointSetUniversalParam(j, dParamHiStop2, limit);
    }
    return j;
  };

  switch (spec.joint) {
    case JointType::kFixed:
      part.main_joint = dJointCreateFixed(world, nullptr);
      dJointAttach(part.main_joint, parent, part.body);
      dJointSetFixed(part.main_joint);
      break;
    case JointType::kHinge:
      part.main_joint = hinge(u);
      break;
    case JointType::kTwist:
      part.main_joint = hinge(n);
      break;
    case JointType::kHingeTwist:
      part.main_joint = universal(u, n);
      break;
    case JointType::kTwistHinge:
      part.main_joint = universal(n, u);
      break;
    case JointType::kUniversal:
      part.main_joint = universal(u, v);
      break;
    case JointType::kSpherical: {
      // Ball joint plus an Euler angular motor: n fixed in the parent, v in the child, the
      // middle axis u = v x n; ODE needs the middle angle inside (-pi/2, pi/2).
      part.main_joint = dJointCreateBall(world, nullptr);
      dJointAttach(part.main_joint, parent, part.body);
      dJointSetBallAnchor(part.main_joint, a.x(), a.y(), a.z());
      part.motor = dJointCreateAMotor(world, nullptr);
      dJointAttach(part.motor, parent, part.body);
      dJointSetAMotorMode(part.motor, dAMotorEuler);
      dJointSetAMotorAxis(part.motor, 0, 1, n.x(), n.y(), n.z());
      dJointSetAMotorAxis(part.motor, 2, 2, v.x(), v.y(), v.z());
      const double middle = limit > 0.0 ? std::min(limit, 1.5) : 1.5;
      if (limit > 0.0) {
        dJointSetAMotorParam(part.motor, dParamLoStop, -limit);
        dJointSetAMotorParam(part.motor, dParamHiStop, limit);
        dJointSetAMotorParam(part.motor, dParamLoStop3, -limit);
        dJointSetAMotorParam(part.motor, dParamHiStop3, limit);
      }
      dJointSetAMotorParam(part.motor, dParamLoStop2, -middle);
      dJointSetAMotorParam(part.motor, dParamHiStop2, middle);
      const Eigen::Matrix3d parent_rotation = GetRotation(parent);
      part.euler_axes = parent_rotation.transpose() * spec.joint_axes;
      part.initial_relative = parent_rotation.transpose() * GetRotation(part.body);
      break;
    }
  }
}

double Simulation::DofRate(const Part& part, int dof) const {
  // A positive torque turns the child positively about the joint's axis as ODE gives it
  // (AddTorques): the child's angular velocity relative to its parent about that axis.
  dVector3 axis = {0.0, 0.0, 0.0, 0.0};
  switch (part.joint) {
    case JointType::kFixed:
      return 0.0;
    case JointType::kHinge:
    case JointType::kTwist:
      dJointGetHingeAxis(part.main_joint, axis);
      break;
    case JointType::kHingeTwist:
    case JointType::kTwistHinge:
    case JointType::kUniversal:
      if (dof == 0) {
        dJointGetUniversalAxis1(part.main_joint, axis);
      } else {
        dJointGetUniversalAxis2(part.main_joint, axis);
      }
      break;
    case JointType::kSpherical:
      dJointGetAMotorAxis(part.motor, dof, axis);
      break;
  }
  const Eigen::Vector3d relative = ToEigen(dBodyGetAngularVel(part.body)) -
                                   ToEigen(dBodyGetAngularVel(parts_[part.parent].body));
  return relative.dot(ToEigen(axis));
}

}  // namespace ero

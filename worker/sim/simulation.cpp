#include "worker/sim/simulation.h"

#include <algorithm>
#include <cstdint>
#include <limits>

#include <ode/ode.h>

#include "worker/sim/ode_convert.h"
#include "worker/sim/ode_runtime.h"

namespace ero {
namespace {

constexpr int kMaxContactsPerPair = 4;
constexpr std::intptr_t kStaticGeom = -1;

// Lowest z of any corner of any box.
double LowestPoint(const Phenotype& phenotype) {
  double lowest = std::numeric_limits<double>::infinity();
  for (const PhenotypePart& p : phenotype.parts) {
    const Eigen::Matrix3d r = p.rotation();
    const double extent = std::abs(r(2, 0)) * p.half_extents.x() +
                          std::abs(r(2, 1)) * p.half_extents.y() +
                          std::abs(r(2, 2)) * p.half_extents.z();
    lowest = std::min(lowest, p.position.z() - extent);
  }
  return lowest;
}

// The watchdog's speed limits are so much turn or travel in one ODE step (docs/physics.md): with
// K ODE steps per step they are K times as many radians and metres a second.
WatchdogOptions PerOdeStep(const EvaluationOptions& options) {
  WatchdogOptions w = options.watchdog;
  w.max_angular_speed *= options.physics.substeps;
  w.max_linear_speed *= options.physics.substeps;
  return w;
}

std::vector<int> Parents(const Phenotype& phenotype) {
  std::vector<int> out;
  for (const PhenotypePart& p : phenotype.parts) out.push_back(p.parent);
  return out;
}

std::vector<int> JointDofs(const Phenotype& phenotype) {
  std::vector<int> out;
  for (const PhenotypePart& p : phenotype.parts) {
    out.push_back(p.parent < 0 ? 0 : DegreesOfFreedom(p.joint));
  }
  return out;
}

}  // namespace

void Simulation::ThreadingDeleter::operator()(dxThreadingImplementation* t) const {
  dThreadingFreeImplementation(t);
}
Eigen::Vector3d StartOffset(const Phenotype& phenotype, const Environment& environment) {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (environment.floor) offset.z() = -LowestPoint(phenotype);
  if (environment.barrier) offset = -phenotype.CentreOfVolume();
  return offset;
}

void Simulation::WorldDeleter::operator()(dxWorld* w) const { dWorldDestroy(w); }
void Simulation::SpaceDeleter::operator()(dxSpace* s) const { dSpaceDestroy(s); }
void Simulation::GroupDeleter::operator()(dxJointGroup* g) const { dJointGroupDestroy(g); }

Simulation::Simulation(const Genome& genome, const Phenotype& phenotype,
                       const EvaluationOptions& options, std::uint32_t ode_seed)
    : options_(options),
      phenotype_(phenotype),
      dt_(1.0 / options.physics.steps_per_second),
      h_(dt_ / options.physics.substeps),
      soft_limit_(options.physics.limit_spring > 0.0 && options.physics.joint_limit > 0.0),
      max_joint_speed_(options.physics.max_joint_speed),
      ode_seed_(ode_seed),
      controller_(genome, phenotype),
      watchdog_(PerOdeStep(options), static_cast<int>(phenotype.parts.size())),
      gait_(Parents(phenotype), JointDofs(phenotype)) {
  EnsureOdeThreadData();
  threading_.reset(dThreadingAllocateSelfThreadedImplementation());
  world_.reset(dWorldCreate());
  dWorldSetStepThreadingImplementation(
      world_.get(), dThreadingImplementationGetFunctions(threading_.get()), threading_.get());
  space_.reset(dSimpleSpaceCreate(nullptr));
  contacts_.reset(dJointGroupCreate(0));

  dWorldSetGravity(world_.get(), 0.0, 0.0, -options.environment.gravity);
  dWorldSetCFM(world_.get(), options.physics.cfm);
  dWorldSetERP(world_.get(), options.physics.erp);
  dWorldSetQuickStepNumIterations(world_.get(), options.physics.solver_iterations);
  dWorldSetAutoDisableFlag(world_.get(), 0);

  // Sea floor: a plane at z = 0 (3.4); the barrier container's walls (4.2.2).
  if (options.environment.floor) {
    dGeomID plane = dCreatePlane(space_.get(), 0.0, 0.0, 1.0, 0.0);
    dGeomSetData(plane, reinterpret_cast<void*>(kStaticGeom));
  }
  for (const OrientedBox& wall : EnvironmentBoxes(options.environment)) {
    const Eigen::Vector3d sides = 2.0 * wall.half_extents;
    dGeomID box = dCreateBox(space_.get(), sides.x(), sides.y(), sides.z());
    dGeomSetPosition(box, wall.centre.x(), wall.centre.y(), wall.centre.z());
    dGeomSetData(box, reinterpret_cast<void*>(kStaticGeom));
  }
  offset_ = StartOffset(phenotype, options.environment);

  CreateBodies(phenotype);
  kinematics_.resize(parts_.size());
  for (std::size_t i = 0; i < parts_.size(); ++i) {
    if (parts_[i].parent >= 0) gaps_.push_back(JointGap{static_cast<int>(i), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  }
}

Simulation::~Simulation() {
  // Geoms go with the space, bodies and joints with the world, then the world's threading.
  // After an ODE error the space may still be marked busy and ODE may object to its
  // destruction; a destructor must not throw, so an objection is dropped (at worst leaking
  // that piece, whose owner is already empty).
  auto destroy = [](auto& owner) {
    try {
      owner.reset();
    } catch (const OdeError&) {
    }
  };
  destroy(contacts_);
  destroy(space_);
  destroy(world_);
  destroy(threading_);
}

void Simulation::CreateBodies(const Phenotype& phenotype) {
  const std::size_t n = phenotype.parts.size();
  parts_.resize(n);
  joined_.assign(n * n, 0);
  const double drag = options_.physics.drag * options_.environment.drag_factor;

  for (std::size_t i = 0; i < n; ++i) {
    const PhenotypePart& spec = phenotype.parts[i];
    Part& part = parts_[i];
    const Eigen::Vector3d sides = 2.0 * spec.half_extents;

    part.body = dBodyCreate(world_.get());
    dMass m;
    dMassSetBox(&m, options_.physics.density, sides.x(), sides.y(), sides.z());
    dBodySetMass(part.body, &m);
    if (options_.physics.finite_rotation) dBodySetFiniteRotationMode(part.body, 1);
    part.mass = m.mass;
    const Eigen::Vector3d position = spec.position + offset_;
    dBodySetPosition(part.body, position.x(), position.y(), position.z());
    SetRotation(part.body, spec.rotation());

    part.geom = dCreateBox(space_.get(), sides.x(), sides.y(), sides.z());
    dGeomSetBody(part.geom, part.body);
    dGeomSetData(part.geom, reinterpret_cast<void*>(static_cast<std::intptr_t>(i)));

    const Eigen::Vector3d inertia(m.I[0], m.I[5], m.I[10]);
    DragCoefficients exact = BoxDragCoefficients(spec.half_extents, drag);
    exact.angular *= options_.physics.spin_drag;
    part.drag = StableDragCoefficients(exact, part.mass, inertia, h_);
    for (auto& filter : part.filters) filter = EffectorFilter(options_.physics.effector_window);
  }

  for (std::size_t i = 0; i < n; ++i) {
    const PhenotypePart& spec = phenotype.parts[i];
    if (spec.parent < 0) continue;
    Part& part = parts_[i];
    part.parent = spec.parent;
    part.joint = spec.joint;
    part.dof = DegreesOfFreedom(spec.joint);
    part.torque_scale =
        options_.physics.torque_per_mass * std::min(part.mass, parts_[spec.parent].mass);
    joined_[i * n + spec.parent] = joined_[spec.parent * n + i] = 1;
    // The anchor as each body carries it, for the watchdog's separation test.
    const PhenotypePart& parent = phenotype.parts[spec.parent];
    part.anchor_on_parent = parent.rotation().transpose() * (spec.joint_anchor - parent.position);
    part.anchor_on_child = spec.rotation().transpose() * (spec.joint_anchor - spec.position);
    CreateJoint(spec, part);
  }
}

void Simulation::ReadSensors() {
  for (int i = 0; i < part_count(); ++i) {
    const Part& part = parts_[i];
    std::span<double> angles = controller_.joint_angles(i);
    if (part.parent < 0) continue;
    switch (part.joint) {
      case JointType::kFixed:
        break;
      // ODE measures the parent's rotation relative to the child; ERO reports the child's
      // relative to the parent, right-handed about the axis (docs/physics.md).
      case JointType::kHinge:
      case JointType::kTwist:
        angles[0] = -dJointGetHingeAngle(part.main_joint);
        break;
      case JointType::kHingeTwist:
      case JointType::kTwistHinge:
      case JointType::kUniversal:
        angles[0] = -dJointGetUniversalAngle1(part.main_joint);
        angles[1] = -dJointGetUniversalAngle2(part.main_joint);
        break;
      case JointType::kSpherical: {
        // ODE's Euler angles are those of the previous step (it computes them while solving),
        // so decompose the current rotation since the start, D = Rn(a) Ru(b) Rv(c), directly.
        const Eigen::Matrix3d relative =
            GetRotation(parts_[part.parent].body).transpose() * GetRotation(part.body);
        const Eigen::Matrix3d d = part.euler_axes.transpose() * relative *
                                  part.initial_relative.transpose() * part.euler_axes;
        angles[0] = std::atan2(-d(1, 2), d(2, 2));
        angles[1] = std::asin(std::clamp(d(0, 2), -1.0, 1.0));
        angles[2] = std::atan2(-d(0, 1), d(0, 0));
        break;
      }
    }
    for (int d = 0; d < part.dof; ++d) gait_.OnAngle(i, d, angles[d]);
  }
  gait_.NextStep();
}

void Simulation::ComputeTorques() {
  for (int i = 0; i < part_count(); ++i) {
    Part& part = parts_[i];
    if (part.parent < 0 || part.dof == 0) continue;
    // 2.2.2: clip, average the last ten values, scale by the lighter part's mass.
    for (int d = 0; d < part.dof; ++d) {
      const double share = part.filters[d].Push(controller_.effector(i, d));
      part.torque[d] = part.torque_scale * share;
      gait_.OnTorque(i, share);
    }
    // A motor's torque-speed line: driving torque falls with the speed it drives at.
    if (max_joint_speed_ > 0.0) {
      for (int d = 0; d < part.dof; ++d) {
        if (part.torque[d] == 0.0) continue;  // (nothing to cut)
        const double rate = DofRate(part, d);
        if (part.torque[d] * rate > 0.0) {
          part.torque[d] *= std::max(0.0, 1.0 - std::abs(rate) / max_joint_speed_);
        }
      }
    }
    // Sims's soft limit: a spring pulls an angle beyond the limit back (the spherical joint's
    // middle axis keeps its ODE stop, inside which its Euler angles are defined).
    if (soft_limit_) {
      for (int d = 0; d < part.dof; ++d) {
        if (part.joint == JointType::kSpherical && d == 1) continue;
        const double angle = controller_.joint_angle(i, d);
        const double beyond = std::max(0.0, std::abs(angle) - options_.physics.joint_limit);
        if (beyond > 0.0) {
          part.torque[d] -= std::copysign(options_.physics.limit_spring * part.torque_scale *
                                              beyond, angle);
        }
      }
    }
  }
}

void Simulation::AddTorques() {
  for (Part& part : parts_) {
    if (part.parent < 0 || part.dof == 0) continue;
    const std::array<double, kMaxDegreesOfFreedom>& torque = part.torque;
    // ODE's joint torques turn the parent positively and the child negatively: negated, a
    // positive effector turns the child towards positive angles.
    switch (part.joint) {
      case JointType::kFixed:
        break;
      case JointType::kHinge:
      case JointType::kTwist:
        dJointAddHingeTorque(part.main_joint, -torque[0]);
        break;
      case JointType::kHingeTwist:
      case JointType::kTwistHinge:
      case JointType::kUniversal:
        dJointAddUniversalTorques(part.main_joint, -torque[0], -torque[1]);
        break;
      case JointType::kSpherical:
        dJointAddAMotorTorques(part.motor, -torque[0], -torque[1], -torque[2]);
        break;
    }
  }
}

void Simulation::ApplyDrag() {
  for (Part& part : parts_) {
    const Wrench w = DragWrench(part.drag, GetRotation(part.body),
                                ToEigen(dBodyGetLinearVel(part.body)),
                                ToEigen(dBodyGetAngularVel(part.body)));
    dBodyAddForce(part.body, w.force.x(), w.force.y(), w.force.z());
    dBodyAddTorque(part.body, w.torque.x(), w.torque.y(), w.torque.z());
  }
}

void Simulation::NearCallback(void* data, dGeomID a, dGeomID b) {
  static_cast<Simulation*>(data)->Collide(a, b);
}

void Simulation::Collide(dGeomID a, dGeomID b) {
  const auto ia = reinterpret_cast<std::intptr_t>(dGeomGetData(a));
  const auto ib = reinterpret_cast<std::intptr_t>(dGeomGetData(b));
  if (ia == kStaticGeom && ib == kStaticGeom) return;
  // Parts joined by a joint do not collide with each other, nor any two without self-collision.
  if (ia >= 0 && ib >= 0 &&
      (!options_.physics.self_collision ||
       joined_[static_cast<std::size_t>(ia) * parts_.size() + ib])) {
    return;
  }

  dContact contact[kMaxContactsPerPair];
  const int count = dCollide(a, b, kMaxContactsPerPair, &contact[0].geom, sizeof(dContact));
  for (int k = 0; k < count; ++k) {
    contact[k].surface.mode = dContactApprox1 | dContactSoftCFM;
    contact[k].surface.mu = options_.physics.friction;
    contact[k].surface.soft_cfm = options_.physics.cfm;
    dJointID j = dJointCreateContact(world_.get(), contacts_.get(), &contact[k]);
    dJointAttach(j, dGeomGetBody(a), dGeomGetBody(b));
  }
}

void Simulation::PhysicsStep() {
  dSpaceCollide(space_.get(), this, &Simulation::NearCallback);
  {
    // The solver's random stream belongs to this run, not to the thread (ode_runtime.h).
    struct SeedSwap {
      std::uint32_t& run;
      std::uint32_t thread = OdeThreadSeed();
      explicit SeedSwap(std::uint32_t& r) : run(r) { SetOdeThreadSeed(run); }
      ~SeedSwap() {
        run = OdeThreadSeed();
        SetOdeThreadSeed(thread);
      }
    } swap(ode_seed_);
    if (options_.physics.exact_step) {
      dWorldStep(world_.get(), h_);
    } else {
      dWorldQuickStep(world_.get(), h_);
    }
  }
  dJointGroupEmpty(contacts_.get());
}

void Simulation::CheckWatchdog() {
  for (int i = 0; i < part_count(); ++i) {
    dBodyID body = parts_[i].body;
    kinematics_[i].position = ToEigen(dBodyGetPosition(body));
    kinematics_[i].velocity = ToEigen(dBodyGetLinearVel(body));
    kinematics_[i].angular_velocity = ToEigen(dBodyGetAngularVel(body));
  }
  for (JointGap& gap : gaps_) {
    const Part& child = parts_[gap.child];
    dVector3 p;
    dBodyGetRelPointPos(parts_[child.parent].body, child.anchor_on_parent.x(),
                        child.anchor_on_parent.y(), child.anchor_on_parent.z(), p);
    gap.on_parent = ToEigen(p);
    dBodyGetRelPointPos(child.body, child.anchor_on_child.x(), child.anchor_on_child.y(),
                        child.anchor_on_child.z(), p);
    gap.on_child = ToEigen(p);
  }
  stop_ = watchdog_.Check(kinematics_, gaps_);
  gait_.OnGap(watchdog_.widest_gap());
}

bool Simulation::Step() {
  if (stop_) return false;
  try {
    ReadSensors();
    controller_.Step(dt_);
    ComputeTorques();
    // ODE clears its force accumulators after each of its steps: torques and drag every one.
    for (int k = 0; k < options_.physics.substeps; ++k) {
      AddTorques();
      ApplyDrag();
      PhysicsStep();
    }
  } catch (const OdeError& e) {
    // ODE gave up on this world (ode_runtime.h): the run ends like any other blow-up.
    ++steps_;
    stop_ = Stop{StopReason::kNotFinite, e.what()};
    return false;
  }
  ++steps_;
  CheckWatchdog();
  return !stop_.has_value();
}

void Simulation::StepBare() {
  for (int k = 0; k < options_.physics.substeps; ++k) PhysicsStep();
  ++steps_;
}

PartPose Simulation::pose(int part) const {
  PartPose pose;
  pose.position = ToEigen(dBodyGetPosition(parts_[part].body));
  const dReal* q = dBodyGetQuaternion(parts_[part].body);
  pose.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  return pose;
}

Eigen::Vector3d Simulation::linear_velocity(int part) const {
  return ToEigen(dBodyGetLinearVel(parts_[part].body));
}

Eigen::Vector3d Simulation::angular_velocity(int part) const {
  return ToEigen(dBodyGetAngularVel(parts_[part].body));
}

Eigen::Vector3d Simulation::CentreOfMass() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0.0;
  for (const Part& part : parts_) {
    sum += part.mass * ToEigen(dBodyGetPosition(part.body));
    mass += part.mass;
  }
  return sum / mass;
}

}  // namespace ero

// One creature in its own ODE world (thesis 2.2.4): the phenotype's boxes as bodies, its
// joints (Table 2.1, docs/physics.md), its controller, water drag, and the watchdog.
//
// Each step: sensors -> neural network -> smoothed torques (and drag) -> collisions and one ODE
// QuickStep (or several shorter ones, PhysicsOptions::substeps, for reference runs) -> watchdog.
// Everything the step needs is allocated at construction.
//
// A Simulation owns its ODE world and is used from one thread at a time; any number of
// simulations may run on different threads at once (ode_runtime.h keeps them independent).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/evaluation/evaluation_options.h"
#include "common/genome/genome.h"
#include "common/phenotype/phenotype.h"
#include "worker/control/controller.h"
#include "worker/control/effector_filter.h"
#include "worker/sim/drag.h"
#include "worker/sim/gait.h"
#include "worker/sim/watchdog.h"

// ODE's opaque handles.
struct dxWorld;
struct dxSpace;
struct dxJointGroup;
struct dxBody;
struct dxGeom;
struct dxJoint;
struct dxThreadingImplementation;

namespace ero {

struct PartPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

// Where a phenotype is placed in its environment: with a sea floor, lifted so its lowest point
// touches it (3.4); in the barrier container, moved so its centre of mass is at the start (the
// origin, 4.2.2); otherwise as built, the root at the origin.
Eigen::Vector3d StartOffset(const Phenotype& phenotype, const Environment& environment);

class Simulation {
 public:
  // Builds the world for `phenotype` (built from the valid `genome`). `ode_seed` seeds the
  // solver's constraint reordering for this run.
  Simulation(const Genome& genome, const Phenotype& phenotype, const EvaluationOptions& options,
             std::uint32_t ode_seed);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // One full step; false once the watchdog has stopped the run (then it stays stopped).
  bool Step();

  // Physics only, the baseline of bench/sim_bench: collisions and the ODE step, without
  // sensors, controller, torques, drag or watchdog.
  void StepBare();

  int steps() const { return steps_; }
  double time() const { return steps_ * dt_; }
  const std::optional<Stop>& stop() const { return stop_; }

  int part_count() const { return static_cast<int>(parts_.size()); }
  PartPose pose(int part) const;
  Eigen::Vector3d CentreOfMass() const;
  Eigen::Vector3d linear_velocity(int part) const;
  Eigen::Vector3d angular_velocity(int part) const;
  // Largest distance between the two anchor points of any joint after the last step (the
  // watchdog's reading, up to the joint it stopped at).
  double max_joint_gap() const { return watchdog_.widest_gap(); }
  // How the joints moved so far (gait.h); ReserveGait(steps) first, for a test of that many
  // steps, so that its steps allocate nothing.
  void ReserveGait(int steps) { gait_.Reserve(steps); }
  Gait gait() const { return gait_.Summary(options_.physics.steps_per_second); }
  double mass(int part) const { return parts_[part].mass; }
  // Torque applied on DOF `dof` of the joint to `part`'s parent in the last step, N m.
  double joint_torque(int part, int dof) const { return parts_[part].torque[dof]; }
  // Torque at effector value 1 on the joint to `part`'s parent (0 for the root), N m.
  double torque_scale(int part) const { return parts_[part].torque_scale; }
  const Controller& controller() const { return controller_; }
  // What this simulation was built from: the phenotype (placed as built; poses() are in the
  // world, StartOffset() away) and the options.
  const Phenotype& phenotype() const { return phenotype_; }
  const EvaluationOptions& options() const { return options_; }

 private:
  struct Part {
    dxBody* body = nullptr;
    dxGeom* geom = nullptr;
    double mass = 0.0;
    DragCoefficients drag;
    // Joint to the parent (parent >= 0).
    int parent = -1;
    JointType joint = JointType::kFixed;
    dxJoint* main_joint = nullptr;
    dxJoint* motor = nullptr;  // spherical joints: the Euler angular motor
    int dof = 0;
    double torque_scale = 0.0;  // torque_per_mass * mass of the lighter part
    std::array<EffectorFilter, kMaxDegreesOfFreedom> filters;
    std::array<double, kMaxDegreesOfFreedom> torque{};  // applied in the last step
    Eigen::Vector3d anchor_on_parent = Eigen::Vector3d::Zero();  // parent-body coordinates
    Eigen::Vector3d anchor_on_child = Eigen::Vector3d::Zero();   // child-body coordinates
    // Spherical joints: the anchor axes (n, u, v) in parent-body coordinates and the initial
    // child-to-parent rotation, from which the sensors compute the current Euler angles.
    Eigen::Matrix3d euler_axes = Eigen::Matrix3d::Identity();
    Eigen::Matrix3d initial_relative = Eigen::Matrix3d::Identity();
  };

  void CreateBodies(const Phenotype& phenotype);
  void CreateJoint(const PhenotypePart& spec, Part& part);
  void ReadSensors();
  void ComputeTorques();  // the effectors' torques of this step (2.2.2)
  // How fast `part`'s DOF `dof` turns the child the way a positive torque turns it, rad/s.
  double DofRate(const Part& part, int dof) const;
  void AddTorques();      // ... handed to ODE, once per ODE step
  void ApplyDrag();
  void PhysicsStep();
  void CheckWatchdog();
  static void NearCallback(void* data, dxGeom* a, dxGeom* b);
  void Collide(dxGeom* a, dxGeom* b);

  struct ThreadingDeleter {
    void operator()(dxThreadingImplementation* t) const;
  };
  struct WorldDeleter {
    void operator()(dxWorld* w) const;
  };
  struct SpaceDeleter {
    void operator()(dxSpace* s) const;
  };
  struct GroupDeleter {
    void operator()(dxJointGroup* g) const;
  };

  EvaluationOptions options_;
  Phenotype phenotype_;
  double dt_;  // a step: sensors, network and effectors run once per step
  double h_;   // an ODE step: dt_ / substeps
  bool soft_limit_;  // joint limits are springs (PhysicsOptions::limit_spring)
  double max_joint_speed_;  // PhysicsOptions::max_joint_speed
  std::uint32_t ode_seed_;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();  // phenotype to world (sea floor lift)
  // ODE's default threading object is one global shared by every world, with unsynchronised
  // job lists: each world gets its own, destroyed after the world (declared before it).
  std::unique_ptr<dxThreadingImplementation, ThreadingDeleter> threading_;
  std::unique_ptr<dxWorld, WorldDeleter> world_;
  std::unique_ptr<dxSpace, SpaceDeleter> space_;
  std::unique_ptr<dxJointGroup, GroupDeleter> contacts_;
  std::vector<Part> parts_;
  std::vector<std::uint8_t> joined_;  // parts_ x parts_: 1 where a joint links the pair
  Controller controller_;
  Watchdog watchdog_;
  GaitTracker gait_;
  std::vector<PartKinematics> kinematics_;
  std::vector<JointGap> gaps_;
  int steps_ = 0;
  std::optional<Stop> stop_;
};

}  // namespace ero

#include "worker/sim/simulation.h"

#include <cmath>
#include <thread>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/phenotype/phenotype.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

using namespace ero::testing;

// Runs `steps` steps and returns every pose after every step, flattened.
std::vector<double> Trajectory(const Genome& g, int steps, std::uint32_t seed = 1,
                               const EvaluationOptions& options = {}) {
  const Phenotype p = BuildPhenotype(g, 40);
  Simulation sim(g, p, options, seed);
  std::vector<double> out;
  for (int i = 0; i < steps && sim.Step(); ++i) {
    for (int part = 0; part < sim.part_count(); ++part) {
      const PartPose pose = sim.pose(part);
      out.insert(out.end(), {pose.position.x(), pose.position.y(), pose.position.z(),
                             pose.orientation.w(), pose.orientation.x(), pose.orientation.y(),
                             pose.orientation.z()});
    }
  }
  return out;
}

TEST(SimulationTest, APassiveCreatureInStillWaterStaysPut) {
  for (const Genome& g : {Figure211(4), Figure211(1)}) {
    const Phenotype p = BuildPhenotype(g, 40);
    Simulation sim(g, p, EvaluationOptions{}, 1);
    const Eigen::Vector3d start = sim.CentreOfMass();
    for (int i = 0; i < 600; ++i) ASSERT_TRUE(sim.Step());
    EXPECT_LT((sim.CentreOfMass() - start).norm(), 1e-9);
    for (int part = 0; part < sim.part_count(); ++part) {
      EXPECT_LT((sim.pose(part).position - p.parts[part].position).norm(), 1e-9);
    }
  }
}

TEST(SimulationTest, AFlappingTailMovesTheCreature) {
  const Genome g = Flapper();
  const Phenotype p = BuildPhenotype(g, 40);
  Simulation sim(g, p, EvaluationOptions{}, 1);
  const Eigen::Vector3d start = sim.CentreOfMass();
  for (int i = 0; i < 1200; ++i) ASSERT_TRUE(sim.Step()) << sim.stop()->detail;
  // A one-DOF reciprocal flap in linear drag gains only from inertia: decimetres, not metres.
  EXPECT_GT((sim.CentreOfMass() - start).norm(), 0.1);
}

TEST(SimulationTest, EffectorTorqueIsClippedAveragedAndScaledByTheLighterMass) {
  // Two DOFs: DOF 0 held at 0.5, DOF 1 driven with 2 (clipped to 1).
  for (const double child_side : {0.3, 0.9}) {
    Genome g = Figure211(1);
    g.nodes[0].size = {0.6, 0.6, 0.6};
    g.nodes[1].size = {child_side, child_side, child_side};
    g.nodes[1].joint = JointType::kUniversal;
    g.nodes[1].network.connections = {
        Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector, 0), 0.5),
        Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector, 1), 2.0)};
    const Phenotype p = BuildPhenotype(g, 10);
    EvaluationOptions options;
    options.physics.torque_per_mass = 4.0;  // full torque on the small cube stays under the spin limit
    options.physics.max_joint_speed = 0.0;  // the effector's torque alone (no motor line)
    Simulation sim(g, p, options, 1);
    const double lighter = std::min(sim.mass(0), sim.mass(1));
    EXPECT_DOUBLE_EQ(lighter, std::pow(std::min(0.6, child_side), 3) * options.physics.density);
    const double scale = options.physics.torque_per_mass * lighter;
    // The average of ten values starting from zero ramps up: k/10 after step k.
    for (int step = 1; step <= 12; ++step) {
      ASSERT_TRUE(sim.Step());
      const double ramp = std::min(step, 10) / 10.0;
      EXPECT_NEAR(sim.joint_torque(1, 0), scale * 0.5 * ramp, 1e-12) << step;
      EXPECT_NEAR(sim.joint_torque(1, 1), scale * 1.0 * ramp, 1e-12) << step;
      EXPECT_EQ(sim.joint_torque(1, 2), 0.0);
    }
  }
}

TEST(SimulationTest, SameGenomeSameTrajectoryBitForBit) {
  const Genome g = Flapper();
  const std::vector<double> first = Trajectory(g, 600);
  EXPECT_EQ(Trajectory(g, 600), first);
  // Two threads at once, each with its own world.
  std::vector<double> a, b;
  std::thread ta([&] { a = Trajectory(g, 600); });
  std::thread tb([&] { b = Trajectory(g, 600); });
  ta.join();
  tb.join();
  EXPECT_EQ(a, first);
  EXPECT_EQ(b, first);
}

TEST(SimulationTest, TheWatchdogStopsAnExplodingCreature) {
  // Absurd torques tear the flapper apart within a second.
  EvaluationOptions options;
  options.physics.torque_per_mass = 1e6;
  const Genome g = Flapper();
  const Phenotype p = BuildPhenotype(g, 40);
  Simulation sim(g, p, options, 1);
  int steps = 0;
  while (steps < 600 && sim.Step()) ++steps;
  ASSERT_TRUE(sim.stop().has_value());
  EXPECT_LT(steps, 60);
  EXPECT_NE(sim.stop()->reason, StopReason::kFinished);
  EXPECT_FALSE(sim.stop()->detail.empty());
  EXPECT_FALSE(sim.Step());  // stays stopped
}

// The watchdog's speed limits are per ODE step: a limit the flapper passes twice over at 60 Hz
// stops it there and lets it be at 4 ODE steps per step, where it is 4 times as many rad/s.
TEST(SimulationTest, TheWatchdogsSpeedLimitsAreAmountsPerOdeStep) {
  const Genome g = Flapper();
  const Phenotype p = BuildPhenotype(g, 40);
  double peak = 0.0;
  {
    Simulation sim(g, p, EvaluationOptions{}, 1);
    for (int i = 0; i < 600 && sim.Step(); ++i) {
      for (int part = 0; part < sim.part_count(); ++part) {
        peak = std::max(peak, sim.angular_velocity(part).norm());
      }
    }
    ASSERT_FALSE(sim.stop().has_value()) << sim.stop()->detail;
  }
  ASSERT_GT(peak, 0.1);
  for (const int substeps : {1, 4}) {
    EvaluationOptions options;
    options.watchdog.max_angular_speed = peak / 2;
    options.physics.substeps = substeps;
    Simulation sim(g, p, options, 1);
    for (int i = 0; i < 600 && sim.Step(); ++i) {
    }
    if (substeps == 1) {
      ASSERT_TRUE(sim.stop().has_value());
      EXPECT_EQ(sim.stop()->reason, StopReason::kAngularSpeed);
    } else {
      EXPECT_FALSE(sim.stop().has_value()) << sim.stop()->detail;
    }
  }
}

// Table 2.1 names the rotations a joint leaves free and no stops: a hinge held at a constant
// torque keeps turning (the angle ODE reports wraps at pi), unless a limit is asked for.
TEST(SimulationTest, JointsTurnFreelyUnlessAStopIsSet) {
  Genome g = Flapper();
  g.nodes[1].network.neurons.clear();
  g.nodes[1].network.connections = {
      Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector), 1.0)};
  const Phenotype p = BuildPhenotype(g, 40);
  for (const double limit : {0.0, 1.0}) {
    EvaluationOptions options;
    options.physics.joint_limit = limit;
    options.physics.torque_per_mass = 4.0;  // a constant full torque that keeps the joint closed
    Simulation sim(g, p, options, 1);
    double turned = 0.0;  // accumulated rotation of the hinge
    double last = 0.0;
    for (int i = 0; i < 600 && sim.Step(); ++i) {
      double angle = sim.controller().joint_angle(1, 0);
      double step = angle - last;
      if (step > kPi) step -= 2 * kPi;
      if (step < -kPi) step += 2 * kPi;
      turned += step;
      last = angle;
    }
    ASSERT_FALSE(sim.stop().has_value()) << sim.stop()->detail;
    if (limit == 0.0) {
      EXPECT_GT(std::abs(turned), 2 * kPi) << "a free hinge turns full circles";
    } else {
      EXPECT_LT(std::abs(turned), limit + 0.1) << "a stop holds it";
    }
  }
}

struct JointCase {
  JointType type;
  // Axis (0 = n, 1 = u, 2 = v of the child's anchor frame) of each DOF, in Table 2.1's order.
  std::vector<int> axes;
};

// Drives every DOF of every joint type at once with its own effector value, then checks that
//  - the child's rotation relative to its parent is the product, in Table 2.1's order, of
//    rotations about the child's initial anchor axes by the angles the sensors report: the
//    first axis fixed in the parent, the last turning with the child;
//  - a positive effector value turns its DOF towards positive angles;
//  - a fixed joint and the DOFs a joint lacks do not turn.
TEST(SimulationTest, JointTypesTurnAboutTheAxesOfTable21InOrder) {
  const JointCase cases[] = {
      {JointType::kFixed, {}},
      {JointType::kHinge, {1}},
      {JointType::kTwist, {0}},
      {JointType::kHingeTwist, {1, 0}},
      {JointType::kTwistHinge, {0, 1}},
      {JointType::kUniversal, {1, 2}},
      {JointType::kSpherical, {0, 1, 2}},
  };
  const double drive[kMaxDegreesOfFreedom] = {0.012, -0.008, 0.01};
  // Sensor d is reported, halved so it stays inside [-1, 1], on these output ports.
  const Endpoint reports[kMaxDegreesOfFreedom] = {
      Out(EndpointKind::kToParent, 0), Out(EndpointKind::kToParent, 1), Out(EndpointKind::kToBrain, 0)};
  for (const JointCase& c : cases) {
    const std::string label(JointTypeName(c.type));
    Genome g = Figure211(1);
    g.nodes[0].size = {1.0, 1.0, 1.0};
    g.nodes[1].size = {0.3, 0.3, 0.3};
    g.nodes[1].joint = c.type;
    for (std::uint32_t d = 0; d < kMaxDegreesOfFreedom; ++d) {
      g.nodes[1].network.connections.push_back(
          Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector, d), drive[d]));
      g.nodes[1].network.connections.push_back(
          Wire(In(EndpointKind::kJointAngle, d), reports[d], 0.5));
    }
    const Phenotype p = BuildPhenotype(g, 10);
    // Thick water and strong torques turn the child visibly but slowly.
    EvaluationOptions options;
    options.physics.drag = 1.0;
    options.physics.torque_per_mass = 32.0;
    Simulation sim(g, p, options, 1);
    const Eigen::Matrix3d parent0 = sim.pose(0).orientation.toRotationMatrix();
    const Eigen::Matrix3d child0 = sim.pose(1).orientation.toRotationMatrix();
    for (int i = 0; i < 25; ++i) ASSERT_TRUE(sim.Step()) << label;
    // One more step so the outputs report the sensors of the final state.
    const Eigen::Matrix3d parent = sim.pose(0).orientation.toRotationMatrix();
    const Eigen::Matrix3d child = sim.pose(1).orientation.toRotationMatrix();
    const Eigen::Matrix3d moved =
        (parent.transpose() * child) * (parent0.transpose() * child0).transpose();
    ASSERT_TRUE(sim.Step());
    auto sensed = [&](int d) {
      const Endpoint& r = reports[d];
      return 2.0 * sim.controller().part_output(1, r.kind, static_cast<int>(r.index));
    };

    // The expected rotation in the parent's initial frame.
    Eigen::Matrix3d expected = Eigen::Matrix3d::Identity();
    for (std::size_t d = 0; d < c.axes.size(); ++d) {
      const Eigen::Vector3d axis = parent0.transpose() * p.parts[1].joint_axes.col(c.axes[d]);
      const double angle = sensed(static_cast<int>(d));
      EXPECT_GT(angle * drive[d], 0.0) << label << " dof " << d << " angle " << angle;
      EXPECT_GT(std::abs(angle), 0.08) << label << " dof " << d;
      expected = expected * Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    }
    for (std::size_t d = c.axes.size(); d < kMaxDegreesOfFreedom; ++d) {
      EXPECT_EQ(sensed(static_cast<int>(d)), 0.0) << label << " dof " << d;
    }
    EXPECT_LT((moved - expected).norm(), 0.02) << label << "\n" << moved << "\n" << expected;
    if (c.axes.empty()) {
      EXPECT_LT((moved - Eigen::Matrix3d::Identity()).norm(), 2e-3) << label;
    }
  }
}

TEST(SimulationTest, MirroredCopiesMoveAsMirrorImages) {
  // Two flapping chains mirrored across x = 0: the motion stays mirror symmetric.
  Genome g = Figure211(2);
  g.connections[0].reflect = {true, false, false};
  g.nodes[1].network.neurons = {Neuron{1, TransferFunction::kOscWave, 0.0}};
  g.nodes[1].network.connections = {Wire(In(EndpointKind::kConstant), NeuronRef(1), 1.5),
                                     Wire(NeuronRef(1), Out(EndpointKind::kEffector), 1.0)};
  const Phenotype p = BuildPhenotype(g, 40);
  ASSERT_EQ(p.parts.size(), 5u);
  // Gentle torques keep the joints off their stops: the iterative solver resolves a pair of
  // stops hit at once in a random order, which breaks the symmetry by millimetres.
  EvaluationOptions options;
  options.physics.torque_per_mass = 2.0;
  Simulation sim(g, p, options, 1);
  double moved = 0.0;
  double asymmetry = 0.0;
  for (int i = 0; i < 120; ++i) {
    ASSERT_TRUE(sim.Step());
    for (int k = 1; k <= 2; ++k) {
      const Eigen::Vector3d a = sim.pose(k).position;
      const Eigen::Vector3d b = sim.pose(k + 2).position;
      asymmetry = std::max(asymmetry, (b - Eigen::Vector3d(-a.x(), a.y(), a.z())).norm());
      moved = std::max(moved, (a - p.parts[k].position).norm());
    }
  }
  EXPECT_GT(moved, 0.02);
  EXPECT_LT(asymmetry, 1e-9) << "moved " << moved;
}

TEST(SimulationTest, SeaFloorCreatureStartsOnTheFloorAndStaysAbove) {
  EvaluationOptions options;
  options.environment = *Environment::Named("sea-floor");
  Genome g = Figure211(3);
  g.connections[0].rotation = {0.0, 0.5, 0.0};
  const Phenotype p = BuildPhenotype(g, 40);
  Simulation sim(g, p, options, 1);
  // The lowest corner of any box touches z = 0.
  auto lowest = [&] {
    double z = 1e9;
    for (int part = 0; part < sim.part_count(); ++part) {
      const PartPose pose = sim.pose(part);
      const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
      const Eigen::Vector3d h = p.parts[part].half_extents;
      z = std::min(z, pose.position.z() - (r.row(2).cwiseAbs() * h)(0));
    }
    return z;
  };
  EXPECT_NEAR(lowest(), 0.0, 1e-9);
  for (int i = 0; i < 300; ++i) ASSERT_TRUE(sim.Step());
  EXPECT_GT(lowest(), -0.05);
  EXPECT_LT(lowest(), 0.05);
}

}  // namespace
}  // namespace ero

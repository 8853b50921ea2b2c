#include "sim/simulation.h"

#include <cmath>
#include <thread>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "phenotype/phenotype.h"
#include "test_genomes.h"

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
  EXPECT_GT((sim.CentreOfMass() - start).norm(), 0.3);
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

// The relative rotation of part 1 to part 0, as a rotation vector in world coordinates.
Eigen::Vector3d RelativeRotation(const Simulation& sim) {
  const Eigen::Quaterniond q0 = sim.pose(0).orientation;
  const Eigen::Quaterniond q1 = sim.pose(1).orientation;
  const Eigen::AngleAxisd aa(q1 * q0.conjugate());
  return aa.axis() * aa.angle();
}

struct JointCase {
  JointType type;
  // Expected axis (0 = n, 1 = u, 2 = v of the child's anchor frame) of each DOF.
  std::vector<int> axes;
};

TEST(SimulationTest, JointTypesTurnAboutTheAxesOfTable21) {
  const JointCase cases[] = {
      {JointType::kFixed, {}},
      {JointType::kHinge, {1}},
      {JointType::kTwist, {0}},
      {JointType::kHingeTwist, {1, 0}},
      {JointType::kTwistHinge, {0, 1}},
      {JointType::kUniversal, {1, 2}},
      {JointType::kSpherical, {0, 1, 2}},
  };
  for (const JointCase& c : cases) {
    for (int dof = 0; dof < kMaxDegreesOfFreedom; ++dof) {
      // A heavy body and a light cube child whose effector `dof` is held at 0.02; its joint angle
      // sensor for the same DOF is reported on TO_BRAIN[0].
      Genome g = Figure211(1);
      g.nodes[0].size = {1.0, 1.0, 1.0};
      g.nodes[1].size = {0.3, 0.3, 0.3};
      g.nodes[1].joint = c.type;
      const auto d = static_cast<std::uint32_t>(dof);
      g.nodes[1].network.connections = {
          Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector, d), 0.02),
          Wire(In(EndpointKind::kJointAngle, d), Out(EndpointKind::kToBrain), 1.0)};
      const Phenotype p = BuildPhenotype(g, 10);
      Simulation sim(g, p, EvaluationOptions{}, 1);
      for (int i = 0; i < 20; ++i) ASSERT_TRUE(sim.Step());
      const Eigen::Vector3d rotation = RelativeRotation(sim);
      const bool free = dof < static_cast<int>(c.axes.size());
      const std::string label = std::string(JointTypeName(c.type)) + " dof " + std::to_string(dof);
      if (!free) {
        EXPECT_LT(rotation.norm(), 2e-3) << label;
        continue;
      }
      // It turned about the expected axis of the child's anchor frame, and the sensor saw it.
      const Eigen::Vector3d axis = p.parts[1].joint_axes.col(c.axes[dof]);
      EXPECT_GT(rotation.norm(), 0.02) << label;
      EXPECT_GT(std::abs(rotation.normalized().dot(axis)), 0.99) << label;
      const double sensed = sim.controller().part_output(1, EndpointKind::kToBrain, 0);
      EXPECT_NEAR(std::abs(sensed), rotation.norm(), 0.2 * rotation.norm()) << label;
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

#include "worker/control/controller.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/test_genomes.h"
#include "worker/control/transfer_function.h"

namespace ero {
namespace {

using namespace ero::testing;
constexpr double kDt = 1.0 / 60.0;

TEST(ControllerTest, FeedForwardInTopologicalOrder) {
  // angle -> sigmoid(3) -> osc_wave(2) -> effector, listed in reverse so order matters.
  Genome g = Figure211(1);
  auto& net = g.nodes[1].network;
  net.neurons = {Neuron{2, TransferFunction::kOscWave, 0}, Neuron{3, TransferFunction::kSigmoid, 0.1}};
  net.connections = {Wire(NeuronRef(2), Out(EndpointKind::kEffector), 0.5),
                     Wire(NeuronRef(3), NeuronRef(2), 2.0),
                     Wire(In(EndpointKind::kJointAngle), NeuronRef(3), 1.5)};
  const Phenotype p = BuildPhenotype(g, 10);
  Controller c(g, p);
  c.joint_angles(1)[0] = 0.4;
  c.Step(kDt);
  const double s = Sigmoid(1.5 * 0.4, 0.1);
  double phase = 0.0;
  const double w = OscWave(2.0 * s, kDt, phase);
  EXPECT_NEAR(c.effector(1, 0), 0.5 * w, 1e-12);
  // The oscillator keeps its phase between steps.
  c.Step(kDt);
  const double w2 = OscWave(2.0 * s, kDt, phase);
  EXPECT_NEAR(c.effector(1, 0), 0.5 * w2, 1e-12);
}

TEST(ControllerTest, OutputsAreClippedAndDisabledConnectionsCarryNothing) {
  Genome g = Figure211(1);
  auto& net = g.nodes[1].network;
  net.connections = {Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector), 2.0),
                     Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector, 1), -2.0),
                     Wire(In(EndpointKind::kJointAngle), Out(EndpointKind::kEffector, 1), 1.0,
                          false)};
  Controller c(g, BuildPhenotype(g, 10));
  c.joint_angles(1)[0] = 5.0;
  c.Step(kDt);
  EXPECT_DOUBLE_EQ(c.effector(1, 0), 1.0);
  EXPECT_DOUBLE_EQ(c.effector(1, 1), -1.0);
  EXPECT_DOUBLE_EQ(c.effector(1, 2), 0.0);
}

TEST(ControllerTest, SignalsBetweenNetworksArriveOneStepLater) {
  // Every copy of B sends its FROM_PARENT input on to its children and effector.
  Genome g = Figure211(3);
  g.nodes[0].network.connections = {
      Wire(In(EndpointKind::kConstant), Out(EndpointKind::kToChildren), 0.8)};
  g.nodes[1].network.connections = {
      Wire(In(EndpointKind::kFromParent), Out(EndpointKind::kToChildren), 1.0),
      Wire(In(EndpointKind::kFromParent), Out(EndpointKind::kEffector), 1.0)};
  Controller c(g, BuildPhenotype(g, 10));
  ASSERT_EQ(c.part_count(), 4);
  // Part k (depth k) sees the root's 0.8 at step k + 1: one step for the root to compute it and
  // one more for each link.
  for (int step = 1; step <= 4; ++step) {
    c.Step(kDt);
    for (int part = 1; part <= 3; ++part) {
      EXPECT_DOUBLE_EQ(c.effector(part, 0), step > part ? 0.8 : 0.0) << step << " " << part;
    }
  }
}

TEST(ControllerTest, ChildrenAndPartsAreAveraged) {
  // A root with two mirrored children; each child sends 0.6 to its parent and 0.3 to the brain;
  // the brain passes the parts' mean on to every part.
  Genome g = Figure211(1);
  g.connections[0].reflect = {true, false, false};
  g.nodes[0].network.connections = {
      Wire(In(EndpointKind::kFromChildren), Out(EndpointKind::kToParent), 1.0)};
  g.nodes[1].network.connections = {
      Wire(In(EndpointKind::kConstant), Out(EndpointKind::kToParent), 0.6),
      Wire(In(EndpointKind::kConstant), Out(EndpointKind::kToBrain, 1), 0.3),
      Wire(In(EndpointKind::kFromBrain), Out(EndpointKind::kEffector), 1.0)};
  g.brain.connections = {Wire(In(EndpointKind::kFromParts, 1), Out(EndpointKind::kToParts), 1.0)};
  Controller c(g, BuildPhenotype(g, 10));
  ASSERT_EQ(c.part_count(), 3);
  c.Step(kDt);
  c.Step(kDt);
  // Mean of the children: (0.6 + 0.6) / 2; mean over three parts: (0 + 0.3 + 0.3) / 3.
  EXPECT_DOUBLE_EQ(c.part_output(0, EndpointKind::kToParent, 0), 0.6);
  EXPECT_DOUBLE_EQ(c.brain_output(0), 0.2);
  c.Step(kDt);
  EXPECT_DOUBLE_EQ(c.effector(1, 0), 0.2);
  EXPECT_DOUBLE_EQ(c.effector(2, 0), 0.2);
}

TEST(ControllerTest, MarkingsAreNamesNotIndices) {
  // The largest possible marking works like any other (a file may carry any uint32).
  Genome g = Flapper();
  auto& net = g.nodes[1].network;
  net.neurons[0].marking = 4294967295u;
  net.connections[0].target = NeuronRef(4294967295u);
  net.connections[1].source = NeuronRef(4294967295u);
  g.brain.neurons = {Neuron{4000000000u, TransferFunction::kSigmoid, 0.0}};
  g.brain.connections = {Wire(In(EndpointKind::kConstant), NeuronRef(4000000000u), 1.0),
                         Wire(NeuronRef(4000000000u), Out(EndpointKind::kToParts), 1.0)};
  Controller c(g, BuildPhenotype(g, 10));
  Controller reference(Flapper(), BuildPhenotype(Flapper(), 10));
  for (int i = 0; i < 10; ++i) {
    c.Step(kDt);
    reference.Step(kDt);
    EXPECT_DOUBLE_EQ(c.effector(1, 0), reference.effector(1, 0));
  }
  EXPECT_DOUBLE_EQ(c.brain_output(0), Sigmoid(1.0, 0.0));
}

TEST(ControllerTest, ResetRestoresTheInitialState) {
  const Genome g = Flapper();
  Controller c(g, BuildPhenotype(g, 10));
  std::vector<double> first;
  for (int i = 0; i < 30; ++i) {
    c.Step(kDt);
    first.push_back(c.effector(1, 0));
  }
  c.Reset();
  for (int i = 0; i < 30; ++i) {
    c.Step(kDt);
    EXPECT_DOUBLE_EQ(c.effector(1, 0), first[i]);
  }
}

}  // namespace
}  // namespace ero

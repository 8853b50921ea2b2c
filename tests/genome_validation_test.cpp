#include "common/genome/genome_validation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_genomes.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using namespace ero::testing;

// The message of validating `genome`, which must fail.
std::string Error(const Genome& genome) {
  const Status s = ValidateGenome(genome);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  return s.message();
}

TEST(GenomeValidationTest, AcceptsTheTestGenomes) {
  EXPECT_TRUE(ValidateGenome(Figure211()).ok());
  EXPECT_TRUE(ValidateGenome(Flapper()).ok());
}

TEST(GenomeValidationTest, MorphologyRangesNameTheField) {
  Genome g = Figure211();
  g.nodes[1].size.x() = 1.5;
  EXPECT_THAT(Error(g), HasSubstr("nodes[1].size.x: must be in (0, 1], got 1.5"));

  g = Figure211();
  g.nodes[0].size = {0.1, 0.1, 0.1};
  EXPECT_THAT(Error(g), HasSubstr("nodes[0].size: volume must be at least 0.008"));

  g = Figure211();
  g.nodes[1].recursive_limit = 0;
  EXPECT_THAT(Error(g), HasSubstr("nodes[1].recursive_limit: must be in [1, 5], got 0"));

  g = Figure211();
  g.connections[0].scale = 3.0;
  EXPECT_THAT(Error(g), HasSubstr("connections[0].scale"));

  g = Figure211();
  g.connections[1].parent_anchor.beta = 2.0;
  EXPECT_THAT(Error(g), HasSubstr("connections[1].parent_anchor.beta"));

  g = Figure211();
  g.connections[0].rotation.z() = std::nan("");
  EXPECT_THAT(Error(g), HasSubstr("connections[0].rotation.z"));
}

TEST(GenomeValidationTest, ReferencesMustExist) {
  Genome g = Figure211();
  g.root = 9;
  EXPECT_THAT(Error(g), HasSubstr("root: no node has marking 9"));

  g = Figure211();
  g.connections[1].target = 5;
  EXPECT_THAT(Error(g), HasSubstr("connections[1].target: no node has marking 5"));

  g = Figure211();
  g.nodes[1].marking = 1;
  EXPECT_THAT(Error(g), HasSubstr("nodes[1].marking: node marking 1 is used twice"));

  g = Figure211();
  g.nodes.clear();
  EXPECT_THAT(Error(g), HasSubstr("nodes: a genome needs at least one node"));
}

TEST(GenomeValidationTest, NetworkEndpointsAndWeights) {
  Genome g = Flapper();
  g.nodes[1].network.connections[0].weight = 2.5;
  EXPECT_THAT(Error(g), HasSubstr("nodes[1].network.connections[0].weight: must be in [-2, 2]"));

  g = Flapper();
  g.nodes[1].network.connections[1].target = Out(EndpointKind::kEffector, 3);
  EXPECT_THAT(Error(g), HasSubstr("nodes[1].network.connections[1].target.index"));

  g = Flapper();
  g.nodes[1].network.connections[1].target = Out(EndpointKind::kToParts);
  EXPECT_THAT(Error(g), HasSubstr("TO_PARTS cannot be a connection target in a local network"));

  g = Flapper();
  g.nodes[1].network.connections[0].source = NeuronRef(42);
  EXPECT_THAT(Error(g), HasSubstr("refers to neuron 42"));

  g = Flapper();
  g.nodes[1].network.connections.push_back(g.nodes[1].network.connections[0]);
  EXPECT_THAT(Error(g), HasSubstr("a second connection from CONSTANT[0] to neuron 1"));

  g = Flapper();
  g.brain.connections.push_back(Wire(In(EndpointKind::kJointAngle), Out(EndpointKind::kToParts), 1));
  EXPECT_THAT(Error(g), HasSubstr("brain.connections[0].source: JOINT_ANGLE cannot be"));
}

TEST(GenomeValidationTest, NetworksStayFeedForwardAndConnected) {
  // Two neurons feeding each other form a cycle.
  Genome g = Flapper();
  auto& net = g.nodes[1].network;
  net.neurons.push_back(Neuron{2, TransferFunction::kSigmoid, 0.0});
  net.connections.push_back(Wire(NeuronRef(1), NeuronRef(2), 1.0));
  net.connections.push_back(Wire(NeuronRef(2), NeuronRef(1), 1.0, false));
  net.connections.push_back(Wire(NeuronRef(2), Out(EndpointKind::kToParent), 1.0));
  EXPECT_THAT(Error(g), HasSubstr("is on a cycle"));

  // A neuron whose only input is disabled breaks the signal flow (2.2.2).
  g = Flapper();
  g.nodes[1].network.connections[0].enabled = false;
  EXPECT_THAT(Error(g), HasSubstr("neuron 1 has no enabled incoming connection"));

  g = Flapper();
  g.nodes[1].network.connections.pop_back();
  EXPECT_THAT(Error(g), HasSubstr("neuron 1 has no enabled outgoing connection"));
}

TEST(GenomeValidationTest, SizeLimitsGuardMemory) {
  Genome g = Figure211();
  GenomeLimits limits;
  limits.max_nodes = 1;
  const Status s = ValidateGenome(g, limits);
  EXPECT_THAT(s.message(), HasSubstr("nodes: at most 1 nodes, got 2"));
}

}  // namespace
}  // namespace ero

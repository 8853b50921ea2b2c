#include "server/neat/network_operators.h"

#include <gtest/gtest.h>

#include "common/genome/genome_validation.h"
#include "server/neat/compatibility.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

using namespace ero::testing;

TEST(NetworkOperatorsTest, DistanceMatchesAHandComputedCase) {
  // a: neuron 1 sigmoid; CONSTANT -> 1 (w 1), 1 -> EFFECTOR (w 0.5).
  NeuralNetwork a;
  a.neurons = {Neuron{1, TransferFunction::kSigmoid, 0}};
  a.connections = {Wire(In(EndpointKind::kConstant), NeuronRef(1), 1.0),
                   Wire(NeuronRef(1), Out(EndpointKind::kEffector), 0.5)};
  // b: neuron 1 osc-wave, neuron 2; CONSTANT -> 1 (w -1), 1 -> EFFECTOR disabled, and two
  // connections of its own.
  NeuralNetwork b;
  b.neurons = {Neuron{1, TransferFunction::kOscWave, 0}, Neuron{2, TransferFunction::kSigmoid, 0}};
  b.connections = {Wire(In(EndpointKind::kConstant), NeuronRef(1), -1.0),
                   Wire(NeuronRef(1), Out(EndpointKind::kEffector), 0.5, false),
                   Wire(In(EndpointKind::kConstant), NeuronRef(2), 0.2),
                   Wire(NeuronRef(2), Out(EndpointKind::kEffector, 1), 0.3)};
  DistanceParameters p;  // t = s = 0.5, N_max = 3, C_max = 6
  // D_n = 1 (functions differ) + 1 (neuron 2) = 2 over N = 2 -> N_max 3.
  // D_c = 0.5 * 2/4 + (1 - 0.5) + 2 = 2.75 over C = 4 -> C_max 6.
  const double expected = (0.5 * 2.0 + 0.5 * 2.75) / (0.5 * 3 + 0.5 * 6);
  EXPECT_NEAR(NetworkDistance(a, b, p, 2.0), expected, 1e-12);
  EXPECT_NEAR(NetworkDistance(b, a, p, 2.0), expected, 1e-12);
  EXPECT_EQ(NetworkDistance(a, a, p, 2.0), 0.0);
  // Large networks use their own counts: with N_max = C_max = 0 the denominator is 2 and 4.
  p.network_n_max = 0;
  p.network_c_max = 0;
  EXPECT_NEAR(NetworkDistance(a, b, p, 2.0), (1.0 + 1.375) / (1.0 + 2.0), 1e-12);
  // Entirely different networks are as far apart as can be.
  NeuralNetwork c;
  c.neurons = {Neuron{7, TransferFunction::kSigmoid, 0}};
  c.connections = {Wire(In(EndpointKind::kJointAngle), NeuronRef(7), 1.0),
                   Wire(NeuronRef(7), Out(EndpointKind::kToParent), 1.0)};
  EXPECT_NEAR(NetworkDistance(a, c, p, 2.0), 1.0, 1e-12);
}

TEST(NetworkOperatorsTest, CyclesAreDetectedThroughNeurons) {
  NeuralNetwork n;
  n.neurons = {Neuron{1, TransferFunction::kSigmoid, 0}, Neuron{2, TransferFunction::kSigmoid, 0},
               Neuron{3, TransferFunction::kSigmoid, 0}};
  n.connections = {Wire(NeuronRef(1), NeuronRef(2), 1.0), Wire(NeuronRef(2), NeuronRef(3), 1.0, false)};
  EXPECT_TRUE(WouldCreateCycle(n, NeuronRef(3), NeuronRef(1)));  // through a disabled one too
  EXPECT_TRUE(WouldCreateCycle(n, NeuronRef(2), NeuronRef(2)));
  EXPECT_FALSE(WouldCreateCycle(n, NeuronRef(1), NeuronRef(3)));
  EXPECT_FALSE(WouldCreateCycle(n, In(EndpointKind::kConstant), NeuronRef(1)));
}

TEST(NetworkOperatorsTest, PruningRemovesDeadEndsAndUnreachableNeurons) {
  NeuralNetwork n;
  n.neurons = {Neuron{1, TransferFunction::kSigmoid, 0}, Neuron{2, TransferFunction::kSigmoid, 0},
               Neuron{3, TransferFunction::kSigmoid, 0}};
  // 1 is fine; 2 has no way out; 3 feeds 1 but nothing feeds 3.
  n.connections = {Wire(In(EndpointKind::kConstant), NeuronRef(1), 1.0),
                   Wire(NeuronRef(1), Out(EndpointKind::kEffector), 1.0),
                   Wire(NeuronRef(1), NeuronRef(2), 1.0), Wire(NeuronRef(3), NeuronRef(1), 1.0)};
  PruneNetwork(n, true);
  ASSERT_EQ(n.neurons.size(), 1u);
  EXPECT_EQ(n.neurons[0].marking, 1u);
  EXPECT_EQ(n.connections.size(), 2u);
}

TEST(NetworkOperatorsTest, RandomNetworksFollowTheSaturation) {
  // Saturation 2 gives every one of the local network's outputs two connections.
  NetworkGenerationParameters p;
  p.saturation = 2.0;
  p.connection_trials = 50;  // so a duplicate draw never costs a connection
  MarkingCounters markings;
  Random rng(1);
  const NeuralNetwork n = RandomNetwork(p, GenomeLimits{}, false, markings, rng);
  EXPECT_TRUE(n.neurons.empty());
  EXPECT_EQ(n.connections.size(), 2u * OutputPorts(false).size());
  EXPECT_TRUE(ValidateNetwork(n, false, GenomeLimits{}, "n").ok());
  // With neurons, markings come from the counter.
  p.neuron_count = 4;
  const NeuralNetwork m = RandomNetwork(p, GenomeLimits{}, true, markings, rng);
  EXPECT_EQ(markings.neuron, 4u);
  EXPECT_TRUE(ValidateNetwork(m, true, GenomeLimits{}, "m").ok());
}

TEST(NetworkOperatorsTest, SplittingAConnectionAddsANeuronInItsPlace) {
  NeuralNetwork n;
  n.connections = {Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector), 0.7)};
  NetworkMutationParameters p;
  p = NetworkMutationParameters{};
  p.add_neuron_probability = 1.0;
  p.add_connection_probability = 0.0;
  p.weight_mutation_probability = 0.0;
  p.disable_flip_probability = 0.0;
  MarkingCounters markings;
  markings.neuron = 41;
  Random rng(2);
  MutateNetwork(n, p, GenomeLimits{}, false, markings, rng);
  ASSERT_EQ(n.neurons.size(), 1u);
  EXPECT_EQ(n.neurons[0].marking, 42u);
  ASSERT_EQ(n.connections.size(), 3u);
  EXPECT_FALSE(n.connections[0].enabled);
  EXPECT_EQ(n.connections[1].target, NeuronRef(42));
  EXPECT_EQ(n.connections[1].weight, 1.0);
  EXPECT_EQ(n.connections[2].source, NeuronRef(42));
  EXPECT_EQ(n.connections[2].weight, 0.7);
}

TEST(NetworkOperatorsTest, RecombinationRepairsNeuronsLeftWithoutInput) {
  // The fitter parent feeds neuron 1 through a; the other has a disabled.
  NeuralNetwork fitter;
  fitter.neurons = {Neuron{1, TransferFunction::kSigmoid, 0}};
  fitter.connections = {Wire(In(EndpointKind::kConstant), NeuronRef(1), 1.0),
                        Wire(In(EndpointKind::kJointAngle), NeuronRef(1), 1.0, false),
                        Wire(NeuronRef(1), Out(EndpointKind::kEffector), 1.0)};
  NeuralNetwork other = fitter;
  other.connections[0].enabled = false;
  other.connections[1].enabled = true;
  other.connections[2].weight = -1.0;
  for (std::uint64_t seed = 0; seed < 64; ++seed) {
    Random rng(seed);
    NeuralNetwork child = fitter;
    RecombineNetworkInto(child, fitter, other, rng);
    EXPECT_TRUE(ValidateNetwork(child, false, GenomeLimits{}, "child").ok());
    EXPECT_TRUE(child.connections[2].weight == 1.0 || child.connections[2].weight == -1.0);
  }
  Random rng(0);
  NeuralNetwork same = fitter;
  RecombineNetworkInto(same, fitter, fitter, rng);
  EXPECT_EQ(same, fitter);
}

TEST(NetworkOperatorsTest, AMatchingConnectionTakesTheOtherParentsLastOfItsKey) {
  // A key twice in `other` (never in a valid network) matches its last connection, in a small
  // network (searched from the back) and in a large one (sorted first) alike; the in-place form,
  // which RecombineCreatures uses, on a copy of the fitter.
  for (const int n : {3, 40}) {
    NeuralNetwork fitter;
    NeuralNetwork other;
    for (int k = 1; k <= n; ++k) {
      fitter.connections.push_back(Wire(NeuronRef(k), Out(EndpointKind::kEffector), 0.0));
      other.connections.push_back(Wire(NeuronRef(k), Out(EndpointKind::kEffector), -1.0));
    }
    other.connections.push_back(Wire(NeuronRef(2), Out(EndpointKind::kEffector), 1.0));
    other.connections.push_back(Wire(NeuronRef(99), Out(EndpointKind::kEffector), 0.5));
    int took_last = 0;
    int took_theirs = 0;
    for (std::uint64_t seed = 0; seed < 64; ++seed) {
      Random rng(seed);
      NeuralNetwork child = fitter;
      RecombineNetworkInto(child, fitter, other, rng);
      ASSERT_EQ(child.connections.size(), static_cast<std::size_t>(n));
      EXPECT_TRUE(child.connections[1].weight == 0.0 || child.connections[1].weight == 1.0)
          << "connection 2 matches the last of its key in the other parent";
      took_last += child.connections[1].weight == 1.0;
      for (int k = 0; k < n; ++k) {
        if (k == 1) continue;
        EXPECT_TRUE(child.connections[k].weight == 0.0 || child.connections[k].weight == -1.0);
        took_theirs += child.connections[k].weight == -1.0;
      }
    }
    EXPECT_GT(took_last, 0) << n << " connections";
    EXPECT_GT(took_theirs, 0) << n << " connections";
  }
}

}  // namespace
}  // namespace ero

#include "server/neat/creature_operators.h"

#include <cstdlib>
#include <set>

#include <gtest/gtest.h>

#include "common/genome/genome_validation.h"
#include "server/neat/compatibility.h"
#include "server/neat/network_operators.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

using namespace ero::testing;

TEST(CreatureOperatorsTest, DistanceMatchesAHandComputedCase) {
  // a: n1 (0.5 cube, hinge, limit 1) -c1-> n2 (0.4 x 0.3 x 0.3, limit 2).
  Genome a;
  a.root = 1;
  a.nodes = {Box(1, 0.5, 0.5, 0.5), Box(2, 0.4, 0.3, 0.3, JointType::kHinge, 2)};
  a.connections = {Chain(1, 1, 2)};
  // b: n1 with a twist joint, n2 twice as deep with limit 4, c1 with another parent anchor,
  // scale, terminal flag and x reflection; and n3, c2 of its own.
  Genome b = a;
  b.nodes[0].joint = JointType::kTwist;
  b.nodes[1].size = {0.4, 0.3, 0.6};
  b.nodes[1].recursive_limit = 4;
  b.connections[0].parent_anchor.alpha = kPi / 2;
  b.connections[0].scale = 1.5;
  b.connections[0].terminal = true;
  b.connections[0].reflect = {true, false, false};
  b.nodes.push_back(Box(3, 0.2, 0.2, 0.2));
  b.connections.push_back(Chain(2, 1, 3));
  const DistanceParameters p;  // w_p 1, w_m 1, w_c 2, t 0.5, N_max = C_max = 3
  const GenomeLimits limits;   // recursive limits 1..5: r_max 4; scale 0.5..2
  // Nodes: n1 joint only: 1 / 5; n2: (0.5 + 0.5) / 5; brains: 0; n3: 1.
  const double d_n = 0.2 + 0.2 + 0.0 + 1.0;  // over 4: brain pair, two pairs, n3
  // c1: morphology 0.5 (alpha) + 1/3 (scale); structure 1 (terminal) + 0.5 (child's limit)
  // + 1 (reflection); over 8 + 5. c2: 1.
  const double c1 = (0.5 + 1.0 / 3.0 + 2.5) / 13.0;
  const double d_c = c1 + 1.0;  // over 2 -> C_max 3
  const double expected = (0.5 * d_n + 0.5 * d_c) / (0.5 * 4 + 0.5 * 3);
  EXPECT_NEAR(CreatureDistance(a, b, p, limits), expected, 1e-12);
  EXPECT_NEAR(CreatureDistance(b, a, p, limits), expected, 1e-12);
  EXPECT_EQ(CreatureDistance(a, a, p, limits), 0.0);
}

TEST(CreatureOperatorsTest, RandomCreaturesFollowTableA1) {
  NeatParameters params;
  MarkingCounters markings;
  Random rng(3);
  for (int i = 0; i < 200; ++i) {
    const Genome g = RandomCreature(params, markings, rng);
    ASSERT_TRUE(ValidateGenome(g, params.limits).ok()) << ValidateGenome(g).message();
    EXPECT_EQ(g.nodes.size(), 3u);
    EXPECT_EQ(g.connections.size(), 3u);
    EXPECT_EQ(g.root, g.nodes[0].marking);
  }
  EXPECT_EQ(markings.node, 600u);
  EXPECT_EQ(markings.connection, 600u);
}

TEST(CreatureOperatorsTest, MinimalCreatureIsOneBoxWithoutNeurons) {
  MarkingCounters markings;
  const Genome g = MinimalCreature(markings);
  EXPECT_TRUE(ValidateGenome(g).ok());
  ASSERT_EQ(g.nodes.size(), 1u);
  EXPECT_TRUE(g.connections.empty());
  EXPECT_TRUE(g.nodes[0].network.neurons.empty());
  EXPECT_TRUE(g.brain.neurons.empty());
}

TEST(CreatureOperatorsTest, CrossingAGenomeWithItselfChangesNothing) {
  NeatParameters params;
  MarkingCounters markings;
  Random rng(4);
  for (int i = 0; i < 50; ++i) {
    const Genome g = RandomCreature(params, markings, rng);
    EXPECT_EQ(RecombineCreatures(g, g, rng), g);
  }
}

TEST(CreatureOperatorsTest, RecombinationTakesMatchingPropertiesFromEitherParent) {
  // Two descendants of one creature: the child keeps the fitter parent's structure and
  // markings, and each matching property comes from one parent or the other.
  NeatParameters params;
  MarkingCounters markings;
  Random rng(5);
  const Genome ancestor = RandomCreature(params, markings, rng);
  Genome fitter = ancestor;
  Genome other = ancestor;
  for (int i = 0; i < 5; ++i) {
    MutateCreature(fitter, params, markings, rng);
    MutateCreature(other, params, markings, rng);
  }
  std::set<std::uint32_t> fitter_nodes;
  for (const MorphNode& n : fitter.nodes) fitter_nodes.insert(n.marking);
  bool took_other = false;
  for (int trial = 0; trial < 20; ++trial) {
    const Genome child = RecombineCreatures(fitter, other, rng);
    ASSERT_TRUE(ValidateGenome(child, params.limits).ok());
    std::set<std::uint32_t> child_nodes;
    for (const MorphNode& n : child.nodes) child_nodes.insert(n.marking);
    EXPECT_EQ(child_nodes, fitter_nodes);
    for (const MorphNode& n : child.nodes) {
      const int j = other.FindNode(n.marking);
      const MorphNode& f = fitter.nodes[fitter.FindNode(n.marking)];
      if (j < 0) {
        EXPECT_EQ(n, f);  // not matched: the fitter parent's node as it was
        continue;
      }
      EXPECT_TRUE(n.size == f.size || n.size == other.nodes[j].size);
      EXPECT_TRUE(n.joint == f.joint || n.joint == other.nodes[j].joint);
      took_other |= n.size != f.size || n.joint != f.joint;
    }
  }
  EXPECT_TRUE(took_other);
}

TEST(CreatureOperatorsTest, MutationKeepsMarkingsAndAddsFreshOnes) {
  NeatParameters params;
  params.morphology_mutation.add_node_probability = 1.0;
  MarkingCounters markings;
  Random rng(6);
  const Genome parent = RandomCreature(params, markings, rng);
  const MarkingCounters before = markings;
  Genome child = parent;
  MutateCreature(child, params, markings, rng);
  ASSERT_EQ(child.nodes.size(), parent.nodes.size() + 1);
  for (std::size_t i = 0; i < parent.nodes.size(); ++i) {
    EXPECT_EQ(child.nodes[i].marking, parent.nodes[i].marking);
  }
  EXPECT_EQ(child.nodes.back().marking, before.node + 1);
  EXPECT_GT(child.connections.back().marking, before.connection);
}

TEST(CreatureOperatorsTest, SimsOperatorsGiveValidGenomes) {
  NeatParameters params;
  MarkingCounters markings;
  Random rng(7);
  for (int i = 0; i < 300; ++i) {
    const Genome a = RandomCreature(params, markings, rng);
    const Genome b = RandomCreature(params, markings, rng);
    const Genome crossed = SimsCrossover(a, b, params.limits, markings, rng);
    const Genome grafted = SimsGrafting(a, b, params.limits, markings, rng);
    ASSERT_TRUE(ValidateGenome(crossed, params.limits).ok()) << ValidateGenome(crossed).message();
    ASSERT_TRUE(ValidateGenome(grafted, params.limits).ok()) << ValidateGenome(grafted).message();
    EXPECT_GE(crossed.nodes.size(), 1u);
  }
}

// 10,000 random mutations and recombinations, among the descendants of a few random creatures:
// every genome stays valid (network invariants, ranges, references) and every distance is in
// [0, 1], symmetric, and 0 between identical genomes.
TEST(CreatureOperatorsTest, TenThousandOperationsKeepEveryInvariant) {
  NeatParameters params;
  params.network.neuron_count = 2;
  // Grow a little faster than the thesis does, so the invariants meet larger genomes too.
  params.morphology_mutation.add_node_probability = 0.1;
  params.morphology_mutation.add_connection_probability = 0.05;
  params.network_mutation.add_neuron_probability = 0.1;
  params.network_mutation.add_connection_probability = 0.2;
  MarkingCounters markings;
  Random rng(8);
  std::vector<Genome> pool;
  const MarkingCounters start = markings;
  for (int i = 0; i < 32; ++i) {
    MarkingCounters own = start;
    pool.push_back(RandomCreature(params, own, rng));
    markings.Merge(own);
  }
  const int operations = std::getenv("ERO_OPS") ? std::atoi(std::getenv("ERO_OPS")) : 10000;
  for (int op = 0; op < operations; ++op) {
    const int i = rng.Index(pool.size());
    const int j = rng.Index(pool.size());
    Genome child = rng.Chance(0.5) ? pool[i] : RecombineCreatures(pool[i], pool[j], rng);
    MutateCreature(child, params, markings, rng);
    const Status valid = ValidateGenome(child, params.limits);
    ASSERT_TRUE(valid.ok()) << "operation " << op << ": " << valid.message();
    const double d = CreatureDistance(child, pool[j], params.distance, params.limits);
    ASSERT_GE(d, 0.0);
    ASSERT_LE(d, 1.0);
    ASSERT_NEAR(d, CreatureDistance(pool[j], child, params.distance, params.limits), 1e-12);
    ASSERT_EQ(CreatureDistance(child, child, params.distance, params.limits), 0.0);
    pool[rng.Index(pool.size())] = std::move(child);
  }
  // The genomes did grow: the invariants were tested on more than the starting shapes.
  std::size_t nodes = 0, neurons = 0;
  for (const Genome& g : pool) {
    nodes += g.nodes.size();
    for (const MorphNode& n : g.nodes) neurons += n.network.neurons.size();
  }
  EXPECT_GT(nodes, 32u * 5);
  EXPECT_GT(neurons, 32u * 10);
}

}  // namespace
}  // namespace ero

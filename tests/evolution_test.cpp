#include "server/neat/evolution.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <set>

#include <gtest/gtest.h>

#include "common/genome/genome_validation.h"
#include "common/phenotype/phenotype.h"

namespace ero {
namespace {

EvolutionConfig SmallConfig(Algorithm algorithm, int population = 40) {
  EvolutionConfig config;
  config.algorithm = algorithm;
  config.initial = InitialPopulation::kRandom;
  config.population_size = population;
  config.neat.speciation.desired_species = 4;
  return config;
}

// A score selection can raise and drift cannot: the root box's x side, in (0, 1].
std::vector<double> RootWidth(const Evolution& e) {
  std::vector<double> scores;
  for (const Individual& i : e.population()) {
    scores.push_back(i.genome.nodes[i.genome.FindNode(i.genome.root)].size.x());
  }
  return scores;
}

double MeanOf(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

// A score that rewards something the operators change: the total box volume, capped.
std::vector<double> VolumeScores(const Evolution& e) {
  std::vector<double> scores;
  for (const Individual& i : e.population()) {
    double v = 0.0;
    for (const MorphNode& n : i.genome.nodes) v += n.size.prod();
    scores.push_back(std::min(v, 5.0));
  }
  return scores;
}

TEST(EvolutionTest, GenerationsKeepTheirSizeAndSpeciesSumToThePopulation) {
  for (Algorithm algorithm :
       {Algorithm::kHierarchicalNeat, Algorithm::kStandardGa, Algorithm::kRandomSearch}) {
    Evolution e(SmallConfig(algorithm), 11);
    std::set<std::uint64_t> previous;
    for (int g = 0; g < 6; ++g) {
      ASSERT_EQ(static_cast<int>(e.population().size()), 40);
      int in_species = 0;
      for (const Species& s : e.species()) in_species += static_cast<int>(s.members.size());
      EXPECT_EQ(in_species, 40);
      std::set<std::uint64_t> ids;
      for (const Individual& i : e.population()) {
        EXPECT_TRUE(ValidateGenome(i.genome, e.config().neat.limits).ok());
        // The parts its validity test counted (the server's predicted cost, without a count).
        EXPECT_EQ(i.parts, PartCount(i.genome, e.config().validity.max_parts));
        EXPECT_TRUE(ids.insert(i.id).second);
        // Parents come from the previous generation.
        for (std::uint64_t parent : i.parents) {
          if (parent != 0) {
            EXPECT_TRUE(previous.count(parent)) << g;
          }
        }
      }
      const std::vector<SpeciesReport> reports = e.Advance(VolumeScores(e));
      int offspring = 0;
      for (const SpeciesReport& r : reports) offspring += r.offspring;
      if (algorithm != Algorithm::kStandardGa) {
        EXPECT_EQ(offspring, 39);  // and the superchampion
      }
      previous = ids;
    }
  }
}

TEST(EvolutionTest, TheSameSeedGivesTheSameRun) {
  Evolution a(SmallConfig(Algorithm::kHierarchicalNeat), 5);
  Evolution b(SmallConfig(Algorithm::kHierarchicalNeat), 5);
  Evolution c(SmallConfig(Algorithm::kHierarchicalNeat), 6);
  for (int g = 0; g < 5; ++g) {
    a.Advance(VolumeScores(a));
    b.Advance(VolumeScores(b));
    c.Advance(VolumeScores(c));
  }
  ASSERT_EQ(a.population().size(), b.population().size());
  bool differs_from_c = false;
  for (std::size_t i = 0; i < a.population().size(); ++i) {
    EXPECT_EQ(a.population()[i].genome, b.population()[i].genome);
    EXPECT_EQ(a.population()[i].species, b.population()[i].species);
    differs_from_c |= !(a.population()[i].genome == c.population()[i].genome);
  }
  EXPECT_TRUE(differs_from_c);
  EXPECT_EQ(a.threshold(), b.threshold());
  EXPECT_EQ(a.markings(), b.markings());
}

TEST(EvolutionTest, SelectionRaisesTheScoreAndRandomSearchDoesNot) {
  auto run = [](Algorithm algorithm) {
    EvolutionConfig config = SmallConfig(algorithm, 80);
    config.initial = InitialPopulation::kMinimal;  // every root box 0.5 wide
    Evolution e(config, 3);
    for (int g = 0; g < 20; ++g) e.Advance(RootWidth(e));
    return MeanOf(RootWidth(e));
  };
  const double neat = run(Algorithm::kHierarchicalNeat);
  const double ga = run(Algorithm::kStandardGa);
  const double random = run(Algorithm::kRandomSearch);
  // From 0.5: selection climbs towards 1; random search only drifts (a little upwards: a box
  // shrunk below the smallest volume grows back on every side).
  EXPECT_GT(neat, 0.75);
  EXPECT_GT(ga, 0.75);
  EXPECT_LT(random, 0.7);
  EXPECT_LT(random, neat - 0.1);
}

TEST(EvolutionTest, StagnantSpeciesAreDiscarded) {
  // Nothing ever improves: every species goes after 15 generations, but for the
  // superchampion's.
  EvolutionConfig config = SmallConfig(Algorithm::kHierarchicalNeat, 60);
  config.neat.speciation.initial_threshold = 0.2;
  Evolution e(config, 12);
  std::set<int> first;
  for (const Species& s : e.species()) first.insert(s.id);
  ASSERT_GT(first.size(), 2u);
  int most = 0;
  for (int g = 0; g < 40; ++g) {
    e.Advance(std::vector<double>(e.population().size(), 1.0));
    int old = 0;
    for (const Species& s : e.species()) {
      old += s.stagnation >= 15;
      most = std::max(most, s.stagnation);
    }
    EXPECT_LE(old, 1) << g;
  }
  // Stagnation was counted up to the limit, and the first species went (but the champion's).
  EXPECT_GE(most, 14);
  int left = 0;
  for (const Species& s : e.species()) left += first.contains(s.id);
  EXPECT_LE(left, 1);
}

TEST(EvolutionTest, MutationOnlyAndInterspeciesShares) {
  // 25 % of the new children are mutated copies, the rest recombinations, of which about one in
  // ten has a parent from another species (Table 2.3).
  EvolutionConfig config = SmallConfig(Algorithm::kHierarchicalNeat, 600);
  config.neat.speciation.initial_threshold = 0.15;
  Evolution e(config, 13);
  ASSERT_GT(e.species().size(), 3u);
  std::map<std::uint64_t, int> species_of;
  for (const Individual& i : e.population()) species_of[i.id] = i.species;
  e.Advance(VolumeScores(e));
  int mutation = 0, recombination = 0, across = 0;
  for (const Individual& i : e.population()) {
    if (i.origin == Origin::kMutation) ++mutation;
    if (i.origin == Origin::kRecombination) {
      ++recombination;
      across += species_of[i.parents[0]] != species_of[i.parents[1]];
    }
  }
  const double children = mutation + recombination;
  EXPECT_NEAR(mutation / children, 0.25, 0.05);
  EXPECT_NEAR(across / static_cast<double>(recombination), 0.1, 0.05);
}

TEST(EvolutionTest, TheStandardGaKeepsItsBestFifth) {
  Evolution e(SmallConfig(Algorithm::kStandardGa, 40), 14);
  const std::vector<double> scores = VolumeScores(e);
  std::vector<std::uint64_t> best;
  std::vector<int> order(40);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });
  for (int k = 0; k < 8; ++k) best.push_back(e.population()[order[k]].id);
  e.Advance(scores);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(e.population()[k].origin, Origin::kElite);
    EXPECT_EQ(e.population()[k].parents[0], best[k]);
  }
  EXPECT_NE(e.population()[8].origin, Origin::kElite);
}

TEST(EvolutionTest, StartingFromGivenGenomes) {
  const Evolution donor(SmallConfig(Algorithm::kHierarchicalNeat, 10), 15);
  std::vector<Genome> genomes;
  for (const Individual& i : donor.population()) genomes.push_back(i.genome);
  Evolution e(SmallConfig(Algorithm::kHierarchicalNeat, 30), 16, genomes);
  ASSERT_EQ(e.population().size(), 10u);
  EXPECT_EQ(e.markings(), donor.markings());
  e.Advance(VolumeScores(e));
  EXPECT_EQ(e.population().size(), 30u);
}

TEST(EvolutionTest, TheDynamicThresholdBringsTheSpeciesCountTowardsItsTarget) {
  // Starting far too low, every creature is its own species; the threshold rises until the
  // count nears the desired 4.
  EvolutionConfig config = SmallConfig(Algorithm::kHierarchicalNeat, 60);
  config.neat.speciation.initial_threshold = 0.001;
  Evolution e(config, 9);
  const int first = static_cast<int>(e.species().size());
  EXPECT_GT(first, 20);
  for (int g = 0; g < 25; ++g) e.Advance(VolumeScores(e));
  const int last = static_cast<int>(e.species().size());
  EXPECT_LT(std::abs(last - 4), std::abs(first - 4) / 2);
  EXPECT_GT(e.threshold(), 0.001);
}

TEST(EvolutionTest, MinimalStartIsIdenticalBoxes) {
  EvolutionConfig config = SmallConfig(Algorithm::kHierarchicalNeat);
  config.initial = InitialPopulation::kMinimal;
  const Evolution e(config, 1);
  ASSERT_EQ(e.species().size(), 1u);
  for (const Individual& i : e.population()) {
    EXPECT_EQ(i.genome, e.population()[0].genome);
    EXPECT_EQ(i.genome.nodes.size(), 1u);
  }
}

TEST(EvolutionTest, InitialRandomCreaturesShareTheirMarkings) {
  const Evolution e(SmallConfig(Algorithm::kHierarchicalNeat), 2);
  for (const Individual& i : e.population()) {
    EXPECT_EQ(i.genome.root, 1u);
    EXPECT_EQ(i.genome.nodes[1].marking, 2u);
    EXPECT_EQ(i.genome.connections[0].marking, 1u);
  }
}

}  // namespace
}  // namespace ero

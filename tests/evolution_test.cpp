#include "neat/evolution.h"

#include <map>
#include <set>

#include <gtest/gtest.h>

#include "genome/genome_validation.h"

namespace ero {
namespace {

EvolutionConfig SmallConfig(Algorithm algorithm, int population = 40) {
  EvolutionConfig config;
  config.algorithm = algorithm;
  config.population_size = population;
  config.neat.speciation.desired_species = 4;
  return config;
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
    Evolution e(SmallConfig(algorithm, 60), 3);
    for (int g = 0; g < 15; ++g) e.Advance(VolumeScores(e));
    const std::vector<double> scores = VolumeScores(e);
    double mean = 0.0;
    for (double s : scores) mean += s;
    return mean / static_cast<double>(scores.size());
  };
  const Evolution start(SmallConfig(Algorithm::kHierarchicalNeat, 60), 3);
  double initial = 0.0;
  for (double s : VolumeScores(start)) initial += s / 60.0;
  const double neat = run(Algorithm::kHierarchicalNeat);
  const double ga = run(Algorithm::kStandardGa);
  const double random = run(Algorithm::kRandomSearch);
  EXPECT_GT(neat, 1.5 * initial);
  EXPECT_GT(ga, 1.5 * initial);
  EXPECT_LT(random, neat);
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

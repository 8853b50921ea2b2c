#include "server/neat/speciation.h"

#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "common/random/random.h"
#include "server/neat/compatibility.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

using namespace ero::testing;

TEST(SpeciationTest, OffspringAreProportionalToSpeciesFitnessAndSumToTheTotal) {
  // Eq. 2.7: 9 slots for fitness 3 : 1 : 0 are 6.75 : 2.25 : 0, rounded by largest remainder.
  const std::vector<double> fitness = {3.0, 1.0, 0.0};
  const std::vector<int> sizes = {5, 5, 5};
  EXPECT_EQ(AllocateOffspring(fitness, sizes, 9), (std::vector<int>{7, 2, 0}));
  // Equal remainders go to the earlier species.
  EXPECT_EQ(AllocateOffspring(std::vector<double>{1, 1, 1}, sizes, 4), (std::vector<int>{2, 1, 1}));
  // Nothing scored: slots follow the species' sizes.
  EXPECT_EQ(AllocateOffspring(std::vector<double>{0, 0}, std::vector<int>{3, 1}, 8),
            (std::vector<int>{6, 2}));
  // Many random cases sum exactly.
  Random rng(1);
  for (int trial = 0; trial < 1000; ++trial) {
    const int n = 1 + rng.Index(20);
    std::vector<double> f(n);
    std::vector<int> s(n, 1);
    for (double& x : f) x = rng.Chance(0.2) ? 0.0 : rng.Uniform(0, 10);
    const int total = rng.Index(500);
    const std::vector<int> slots = AllocateOffspring(f, s, total);
    EXPECT_EQ(std::accumulate(slots.begin(), slots.end(), 0), total);
    // Largest remainder: each count is its exact share rounded down or up.
    const double sum = std::accumulate(f.begin(), f.end(), 0.0);
    for (int j = 0; j < n; ++j) {
      EXPECT_GE(slots[j], 0);
      if (sum > 0.0) {
        const double exact = total * f[j] / sum;
        EXPECT_GE(slots[j], std::floor(exact));
        EXPECT_LE(slots[j], std::ceil(exact));
      }
    }
  }
}

TEST(SpeciationTest, SpeciesFitnessIsTheMeanWithYouthBonusAndStagnation) {
  SpeciationParameters p;  // youth 10 generations, c_youth 1.5, stagnation 15
  std::vector<Species> species(3);
  species[0].members = {0, 1};   // scores 2 and 4: Eq. 2.6 gives 3
  species[0].age = 20;
  species[1].members = {2};      // young: Eq. 2.8 gives 1.5 * 6
  species[1].age = 3;
  species[2].members = {3};      // stagnant: 0
  species[2].age = 40;
  species[2].stagnation = 16;
  const std::vector<double> scores = {2.0, 4.0, 6.0, 8.0};
  EXPECT_EQ(SpeciesFitness(species, scores, p, -1), (std::vector<double>{3.0, 9.0, 0.0}));
  // Exactly max_stagnation generations without improvement already discards.
  species[2].stagnation = 15;
  EXPECT_TRUE(Stagnant(species[2], 2, p, -1));
  species[2].stagnation = 14;
  EXPECT_FALSE(Stagnant(species[2], 2, p, -1));
  species[2].stagnation = 16;
  // The superchampion's species is never discarded.
  EXPECT_EQ(SpeciesFitness(species, scores, p, 2)[2], 8.0);
}

TEST(SpeciationTest, DynamicThresholdMovesTowardsTheDesiredCount) {
  SpeciationParameters p;  // desired 10, factor 0.7
  EXPECT_NEAR(AdjustThreshold(0.5, 15, p), 0.5 / 0.7, 1e-12);
  EXPECT_NEAR(AdjustThreshold(0.5, 5, p), 0.35, 1e-12);
  EXPECT_EQ(AdjustThreshold(0.5, 10, p), 0.5);
  EXPECT_EQ(AdjustThreshold(0.9, 30, p), 1.0);
  p.dynamic_threshold = false;
  EXPECT_EQ(AdjustThreshold(0.5, 30, p), 0.5);
}

TEST(SpeciationTest, GenomesJoinTheFirstCloseSpeciesOrFoundANewOne) {
  const Genome a = Figure211(1);
  Genome near = a;
  near.nodes[1].size.x() = 0.39;  // a small difference
  Genome far = Flapper();
  for (auto& n : far.nodes) n.marking += 100;
  for (auto& c : far.connections) {
    c.marking += 100;
    c.source += 100;
    c.target += 100;
  }
  far.root += 100;
  std::vector<Species> species;
  int next_id = 1;
  const std::vector<const Genome*> genomes = {&a, &near, &far};
  const std::vector<int> assigned =
      AssignSpecies(genomes, species, 0.3, DistanceParameters{}, GenomeLimits{}, next_id);
  EXPECT_EQ(assigned, (std::vector<int>{0, 0, 1}));
  ASSERT_EQ(species.size(), 2u);
  EXPECT_EQ(species[0].members, (std::vector<int>{0, 1}));
  EXPECT_EQ(species[1].id, 2);
  EXPECT_EQ(next_id, 3);
}

// Fig. 2.16's matrix: ordered by species as they first appear, symmetric with a zero diagonal,
// each entry the compatibility distance; sampled evenly, every species keeps a row.
TEST(CompatibilityMapTest, RowsAreOrderedBySpeciesAndEverySpeciesKeepsARow) {
  const std::vector<Genome> genomes = {Flapper(1.5), Figure211(), Flapper(0.5), Figure211(2),
                                       Flapper(1.0), Flapper(1.5)};
  const std::vector<int> species = {7, 3, 7, 3, 9, 7};
  const DistanceParameters params;
  const GenomeLimits limits;
  const CompatibilityMap all = MapCompatibility(genomes, species, params, limits, 100);
  EXPECT_EQ(all.population, 6);
  EXPECT_EQ(all.individual, (std::vector<int>{0, 2, 5, 1, 3, 4}));
  EXPECT_EQ(all.species, (std::vector<int>{7, 7, 7, 3, 3, 9}));
  ASSERT_EQ(all.distance.size(), 36u);
  for (int a = 0; a < 6; ++a) {
    EXPECT_EQ(all.distance[a * 6 + a], 0.0);
    for (int b = 0; b < 6; ++b) {
      EXPECT_EQ(all.distance[a * 6 + b], all.distance[b * 6 + a]);
      EXPECT_DOUBLE_EQ(all.distance[a * 6 + b],
                       a == b ? 0.0
                              : CreatureDistance(genomes[all.individual[a]],
                                                 genomes[all.individual[b]], params, limits));
    }
  }
  EXPECT_GT(all.distance[0 * 6 + 3], 0.0);  // a flapper and Fig. 2.11's creature differ
  EXPECT_EQ(all.distance[0 * 6 + 2], 0.0);  // two identical flappers do not
  // Three rows of six: evenly spaced would miss species 9; it takes one of species 7's.
  const CompatibilityMap three = MapCompatibility(genomes, species, params, limits, 3);
  EXPECT_EQ(three.population, 6);
  EXPECT_EQ(three.species, (std::vector<int>{7, 3, 9}));
  EXPECT_EQ(three.distance.size(), 9u);
}

}  // namespace
}  // namespace ero

#include "server/neat/brood.h"

#include <gtest/gtest.h>

#include "common/genome/genome_validation.h"
#include "server/neat/creature_operators.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

// An individual whose genome keeps the genome rules, or breaks one (a box of no width).
Individual Made(std::uint64_t id, bool keeps_the_rules) {
  Individual individual;
  individual.id = id;
  individual.parts = 2;
  individual.genome = testing::Flapper();
  if (!keeps_the_rules) individual.genome.nodes[0].size.x() = 0.0;
  return individual;
}

MarkingCounters CountersOf(std::uint32_t n) { return MarkingCounters{n, n + 1, n + 2}; }

// A child Take replaced: a minimal creature numbered from the counters it was added with.
void ExpectReplaced(const Individual& taken, std::uint64_t id, std::uint32_t n) {
  EXPECT_EQ(taken.id, id);
  MarkingCounters counters = CountersOf(n);
  EXPECT_TRUE(taken.genome == MinimalCreature(counters));
  EXPECT_FALSE(taken.valid);
  EXPECT_EQ(taken.parts, 1);
  EXPECT_TRUE(ValidateGenome(taken.genome, GenomeLimits{}).ok());
}

// An individual Take kept as it was added.
void ExpectKept(const Individual& taken, std::uint64_t id, bool keeps_the_rules) {
  EXPECT_EQ(taken.id, id);
  EXPECT_TRUE(taken.genome == Made(id, keeps_the_rules).genome);
  EXPECT_TRUE(taken.valid);
  EXPECT_EQ(taken.parts, 2);
}

TEST(BroodTest, ChildrenBreakingTheGenomeRulesAreReplacedAndTheRestKeptInOrder) {
  // Every third individual breaks a rule; of those, the copies (id % 2 == 0) are not checked.
  // Many, so that the checking thread is caught up with, overtaken and stopped at any point.
  for (std::size_t count : {0, 1, 5, 300}) {
    Brood brood(count, GenomeLimits{});
    for (std::uint64_t id = 0; id < count; ++id) {
      Individual individual = Made(id, id % 3 != 2);
      if (id % 2 == 0) {
        brood.AddCopy(std::move(individual));
      } else {
        brood.AddChild(std::move(individual), CountersOf(static_cast<std::uint32_t>(id)));
      }
    }
    EXPECT_EQ(brood.size(), count);
    int replaced = -1;
    const std::vector<Individual> taken = brood.Take(&replaced);
    ASSERT_EQ(taken.size(), count);
    int expected_replaced = 0;
    for (std::uint64_t id = 0; id < count; ++id) {
      const bool keeps_the_rules = id % 3 != 2;
      if (!keeps_the_rules && id % 2 == 1) {
        ++expected_replaced;
        ExpectReplaced(taken[id], id, static_cast<std::uint32_t>(id));
      } else {
        ExpectKept(taken[id], id, keeps_the_rules);
      }
    }
    EXPECT_EQ(replaced, expected_replaced);
    EXPECT_EQ(brood.size(), 0u);
  }
}

TEST(BroodTest, BeyondItsCapacityTheRestAreCheckedWhenTaken) {
  Brood brood(2, GenomeLimits{});
  brood.AddChild(Made(0, true), CountersOf(0));
  brood.AddChild(Made(1, false), CountersOf(10));
  brood.AddChild(Made(2, true), CountersOf(20));
  brood.AddChild(Made(3, false), CountersOf(30));
  brood.AddCopy(Made(4, false));
  int replaced = -1;
  const std::vector<Individual> taken = brood.Take(&replaced);
  ASSERT_EQ(taken.size(), 5u);
  EXPECT_EQ(replaced, 2);
  ExpectKept(taken[0], 0, true);
  ExpectReplaced(taken[1], 1, 10);
  ExpectKept(taken[2], 2, true);
  ExpectReplaced(taken[3], 3, 30);
  // A copy is taken as it was added, even one that breaks the rules.
  ExpectKept(taken[4], 4, false);
  EXPECT_FALSE(ValidateGenome(taken[4].genome, GenomeLimits{}).ok());

  // Taken, the brood starts again empty.
  brood.AddChild(Made(5, false), CountersOf(50));
  const std::vector<Individual> again = brood.Take(&replaced);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(replaced, 1);
  ExpectReplaced(again[0], 5, 50);
}

}  // namespace
}  // namespace ero

#include "worker/sim/integration_check.h"

#include <string>

#include <gtest/gtest.h>

#include "client/commands/creature_input.h"
#include "common/genome/genome_io.h"
#include "server/project/project.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

const CheckJobs kInOrder = [](std::vector<std::function<void()>>& jobs) {
  for (auto& job : jobs) job();
};

Genome Paddler() {
  auto genome = LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json");
  EXPECT_TRUE(genome.ok()) << genome.status().message();
  return genome.ok() ? *genome : Genome{};
}

// The defaults in open water, for `seconds`.
EvaluationPlan WaterPlan(double seconds) {
  EvaluationPlan plan;
  plan.base.seconds = seconds;
  plan.environments = {Environment{}};
  return plan;
}

TEST(IntegrationCheckTest, EachRowTestsItsSubstepsAndTheFirstSeedIsTheCreaturesOwn) {
  const Genome genome = Paddler();
  const EvaluationPlan plan = WaterPlan(10.0);
  const EvaluationSeed own(12345, 6);
  const IntegrationCheck check = CheckIntegration(genome, plan, {own}, {{1, 4}, 3}, kInOrder);
  ASSERT_EQ(check.rows.size(), 2u);
  // The plan's own row reproduces the creature's fitness exactly.
  EXPECT_EQ(check.fitness, Evaluate(genome, plan.For(0), own).fitness);
  ASSERT_NE(check.Row(1), nullptr);
  EXPECT_EQ(check.Row(1)->fitness.front(), check.fitness);
  EXPECT_DOUBLE_EQ(check.Row(1)->kept, 1.0);
  // The finer row is the same test at 4 ODE steps per step.
  EvaluationOptions fine = plan.For(0);
  fine.physics.substeps = 4;
  ASSERT_NE(check.Row(4), nullptr);
  EXPECT_EQ(check.Row(4)->fitness.front(), Evaluate(genome, fine, own).fitness);
  EXPECT_DOUBLE_EQ(check.Row(4)->kept, check.Row(4)->fitness.front() / check.fitness);
  // Other seeds are other solver orders: the same creature, nearly the same distance.
  ASSERT_EQ(check.Row(1)->fitness.size(), 3u);
  EXPECT_EQ(check.Row(1)->fitness[1], Evaluate(genome, plan.For(0), CheckSeed(own, 1)).fitness);
  EXPECT_NE(CheckSeed(own, 1).physics, own.physics);
  EXPECT_GT(check.Row(1)->cv, 0.0);
  EXPECT_LT(check.Row(1)->cv, 0.1);
  EXPECT_EQ(check.Row(2), nullptr);
}

TEST(IntegrationCheckTest, APlanOfSeveralEnvironmentsCountsTheWorst) {
  const Genome genome = Paddler();
  EvaluationPlan plan;
  plan.base.seconds = 5.0;
  plan.environments = {*Environment::Named("water"), *Environment::Named("low-viscosity")};
  const std::vector<EvaluationSeed> own = {EvaluationSeed(1, 1), EvaluationSeed(2, 2)};
  const IntegrationCheck check = CheckIntegration(genome, plan, own, {{1}, 1}, kInOrder);
  const double water = Evaluate(genome, plan.For(0), own[0]).fitness;
  const double thin = Evaluate(genome, plan.For(1), own[1]).fitness;
  EXPECT_EQ(check.fitness, std::min(water, thin));
}

// The best of a full run under the defaults (docs/results.md, swimming seed 201): nine boxes in
// four-fold symmetry. Its distance swings over physics seeds because its paddles strike each
// other (docs/physics.md, "Collisions"); with self_collision off it swims a steadier distance.
TEST(IntegrationCheckTest, AnEvolvedSwimmersSpreadOverSeedsComesFromItsPartsStrikingEachOther) {
  const std::string run =
      std::string(ERO_SOURCE_DIR) + "/data/runs/stops-motor/swimming_fitness/seed_201";
  GenomeLimits limits;
  EvaluationFlags flags;
  flags.project = run;
  auto plan = MakeEvaluationPlan(flags, &limits);
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  const auto creature = LoadCreature(run + "/best_gen_0149.json", limits);
  ASSERT_TRUE(creature.ok()) << creature.status().message();
  ASSERT_TRUE(creature->record.has_value());
  const std::vector<EvaluationSeed> own = {TaskSeed(
      EvaluationSeed(creature->record->seed(), creature->record->learning_seed()), 0)};
  const IntegrationCheck with =
      CheckIntegration(creature->genome, *plan, own, {{1}, 10}, kInOrder);
  // The run's record comes out again under today's defaults.
  EXPECT_NEAR(with.fitness, creature->record->fitness(), 1e-6);
  EXPECT_GT(with.fitness, 30.0);
  plan->base.physics.self_collision = false;
  const IntegrationCheck without =
      CheckIntegration(creature->genome, *plan, own, {{1}, 10}, kInOrder);
  EXPECT_NE(without.fitness, with.fitness);
  EXPECT_GT(with.Row(1)->cv, 0.3);
  EXPECT_LT(without.Row(1)->cv, 0.05);
  EXPECT_GT(without.Row(1)->mean, 0.8 * with.fitness);
}

// dWorldStep solves the constraints exactly: the physics seed, which orders QuickStep's passes,
// changes nothing, and the paddler swims about as far as under QuickStep.
TEST(IntegrationCheckTest, TheExactStepLeavesThePhysicsSeedNothingToOrder) {
  const Genome genome = Paddler();
  EvaluationPlan plan = WaterPlan(10.0);
  const std::vector<EvaluationSeed> own = {EvaluationSeed(12345, 6)};
  const IntegrationCheck quick = CheckIntegration(genome, plan, own, {{1}, 3}, kInOrder);
  plan.base.physics.exact_step = true;
  const IntegrationCheck exact = CheckIntegration(genome, plan, own, {{1}, 3}, kInOrder);
  EXPECT_GT(quick.Row(1)->cv, 0.0);
  for (double f : exact.Row(1)->fitness) EXPECT_EQ(f, exact.fitness);
  EXPECT_NE(exact.fitness, quick.fitness);
  EXPECT_NEAR(exact.fitness, quick.fitness, 0.1 * quick.fitness);
}

}  // namespace
}  // namespace ero

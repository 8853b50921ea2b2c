#include "worker/sim/integration_check.h"

#include <string>

#include <gtest/gtest.h>

#include "common/genome/genome_io.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

const CheckJobs kInOrder = [](std::vector<std::function<void()>>& jobs) {
  for (auto& job : jobs) job();
};

TEST(IntegrationCheckTest, EachRowTestsItsSubstepsAndTheFirstSeedIsTheCreaturesOwn) {
  const auto genome =
      LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json");
  ASSERT_TRUE(genome.ok()) << genome.status().message();
  EvaluationPlan plan;
  plan.base.seconds = 10.0;
  plan.environments = {Environment{}};
  const EvaluationSeed own(12345, 6);
  const IntegrationCheck check = CheckIntegration(*genome, plan, {own}, {{1, 4}, 3}, kInOrder);
  ASSERT_EQ(check.rows.size(), 2u);
  // The plan's own row reproduces the creature's fitness exactly.
  EXPECT_EQ(check.fitness, Evaluate(*genome, plan.For(0), own).fitness);
  ASSERT_NE(check.Row(1), nullptr);
  EXPECT_EQ(check.Row(1)->fitness.front(), check.fitness);
  EXPECT_DOUBLE_EQ(check.Row(1)->kept, 1.0);
  // The finer row is the same test at 4 ODE steps per step.
  EvaluationOptions fine = plan.For(0);
  fine.physics.substeps = 4;
  ASSERT_NE(check.Row(4), nullptr);
  EXPECT_EQ(check.Row(4)->fitness.front(), Evaluate(*genome, fine, own).fitness);
  EXPECT_DOUBLE_EQ(check.Row(4)->kept, check.Row(4)->fitness.front() / check.fitness);
  // Other seeds are other solver orders: the same creature, nearly the same distance.
  ASSERT_EQ(check.Row(1)->fitness.size(), 3u);
  EXPECT_EQ(check.Row(1)->fitness[1], Evaluate(*genome, plan.For(0), CheckSeed(own, 1)).fitness);
  EXPECT_NE(CheckSeed(own, 1).physics, own.physics);
  EXPECT_GT(check.Row(1)->cv, 0.0);
  EXPECT_LT(check.Row(1)->cv, 0.1);
  EXPECT_EQ(check.Row(2), nullptr);
}

TEST(IntegrationCheckTest, APlanOfSeveralEnvironmentsCountsTheWorst) {
  const auto genome =
      LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json");
  ASSERT_TRUE(genome.ok());
  EvaluationPlan plan;
  plan.base.seconds = 5.0;
  plan.environments = {*Environment::Named("water"), *Environment::Named("low-viscosity")};
  const std::vector<EvaluationSeed> own = {EvaluationSeed(1, 1), EvaluationSeed(2, 2)};
  const IntegrationCheck check = CheckIntegration(*genome, plan, own, {{1}, 1}, kInOrder);
  const double water = Evaluate(*genome, plan.For(0), own[0]).fitness;
  const double thin = Evaluate(*genome, plan.For(1), own[1]).fitness;
  EXPECT_EQ(check.fitness, std::min(water, thin));
}

}  // namespace
}  // namespace ero

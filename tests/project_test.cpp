#include "project/project.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace ero {
namespace {

ProjectOptions Small(int environments = 1) {
  ProjectOptions o;
  o.evolution.population_size = 12;
  o.generations = 3;
  o.evaluation.environments.assign(environments, Environment{});
  return o;
}

// A stand-in result: fitness from the task, so the test needs no simulation.
EvaluationResult Fake(const Task& t) {
  EvaluationResult r;
  r.fitness = 1.0 + t.individual + 10.0 * t.environment;
  r.final_centre = {static_cast<double>(t.individual), 0, 0};
  return r;
}

TEST(ProjectTest, TasksCoverEveryIndividualAndEnvironmentOnce) {
  Project p(Small(2));
  const std::vector<Task> tasks = p.Tasks();
  ASSERT_EQ(tasks.size(), 24u);
  EXPECT_FALSE(p.GenerationComplete());
  for (const Task& t : tasks) p.Record(t, Fake(t));
  p.Record(tasks[0], EvaluationResult{});  // a duplicate is ignored
  ASSERT_TRUE(p.GenerationComplete());
  const GenerationRecord r = p.FinishGeneration();
  // 3.4: the minimum over environments, here the first.
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(r.results[i].fitness, 1.0 + i);
    EXPECT_EQ(r.results[i].behaviour.x(), i);
    EXPECT_EQ(r.results[i].evaluations.size(), 2u);
  }
  EXPECT_EQ(r.best, 11);
  EXPECT_EQ(r.best_fitness, 12.0);
  EXPECT_EQ(r.evaluations, 24);
}

TEST(ProjectTest, TheOrderResultsArriveInChangesNothing) {
  Project a(Small());
  Project b(Small());
  std::mt19937 shuffle(4);
  while (!a.finished()) {
    std::vector<Task> ta = a.Tasks();
    std::vector<Task> tb = b.Tasks();
    std::shuffle(tb.begin(), tb.end(), shuffle);
    for (const Task& t : ta) a.Record(t, Fake(t));
    for (const Task& t : tb) b.Record(t, Fake(t));
    const GenerationRecord ra = a.FinishGeneration();
    const GenerationRecord rb = b.FinishGeneration();
    ASSERT_EQ(ra.population.size(), rb.population.size());
    for (std::size_t i = 0; i < ra.population.size(); ++i) {
      EXPECT_EQ(ra.population[i].genome, rb.population[i].genome);
    }
  }
  EXPECT_TRUE(b.finished());
  EXPECT_EQ(a.generation(), 2);
}

TEST(ProjectTest, EvaluationSeedsFollowFromTheProjectSeed) {
  Project a(Small(2));
  Project same(Small(2));
  ProjectOptions other = Small(2);
  other.seed = 2;
  Project b(other);
  const std::vector<Task> ta = a.Tasks();
  EXPECT_EQ(ta[0].seed, same.Tasks()[0].seed);
  EXPECT_NE(ta[0].seed.physics, b.Tasks()[0].seed.physics);
  EXPECT_NE(ta[0].seed.physics, ta[1].seed.physics);  // environments differ
  // Physics does not depend on the individual (fitness is a function of the genome); learning
  // does.
  EXPECT_EQ(ta[0].seed.physics, ta[2].seed.physics);
  EXPECT_NE(ta[0].seed.learning, ta[2].seed.learning);
  EXPECT_EQ(ta[1].seed.physics, TaskSeed(a.SeedOf(a.evolution().population()[0]).physics, 1));
  EXPECT_EQ(ta[1].seed.learning, TaskSeed(a.SeedOf(a.evolution().population()[0]).learning, 1));
}

TEST(ProjectTest, StrayResultsAreIgnored) {
  Project p(Small());
  Task t = p.Tasks()[0];
  Task stale = t;
  stale.generation = 5;
  EXPECT_FALSE(p.Record(stale, Fake(t)));
  Task outside = t;
  outside.individual = 99;
  EXPECT_FALSE(p.Record(outside, Fake(t)));
  outside.individual = -1;
  EXPECT_FALSE(p.Record(outside, Fake(t)));
  EvaluationResult nan = Fake(t);
  nan.fitness = std::nan("");
  EXPECT_FALSE(p.Record(t, nan));
  EvaluationResult negative = Fake(t);
  negative.fitness = -1.0;
  EXPECT_FALSE(p.Record(t, negative));
  EXPECT_TRUE(p.Record(t, Fake(t)));
  EXPECT_FALSE(p.Record(t, Fake(t)));
  EXPECT_FALSE(p.GenerationComplete());
}

}  // namespace
}  // namespace ero

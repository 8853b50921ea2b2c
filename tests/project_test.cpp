#include "server/project/project.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "server/project/project_checkpoint.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

ProjectOptions Small(int environments = 1) {
  ProjectOptions o;
  o.evolution.population_size = 12;
  o.generations = 3;
  o.evaluation.environments.assign(environments, Environment{});
  o.carry_elites = false;  // (the stand-in results below are not a genome's)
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

TEST(ProjectTest, NoveltyIsTheMeanDistanceToTheNearestInTheArchive) {
  const std::vector<Eigen::Vector3d> archive = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 5}};
  EXPECT_DOUBLE_EQ(Novelty({0, 0, 0}, archive, 2), 0.5);         // 0 and 1
  EXPECT_DOUBLE_EQ(Novelty({0, 0, 0}, archive, 3), 1.0);         // 0, 1, 2
  EXPECT_DOUBLE_EQ(Novelty({0, 0, 0}, archive, 15), 8.0 / 4.0);  // fewer than k: all of them
  EXPECT_DOUBLE_EQ(Novelty({3, 4, 0}, {{0, 0, 0}}, 15), 5.0);
  EXPECT_EQ(Novelty({1, 1, 1}, {}, 15), 0.0);
}

// Fake results whose behaviours are the given displacements.
void RecordBehaviours(Project& p, const std::vector<Eigen::Vector3d>& behaviours) {
  for (const Task& t : p.Tasks()) {
    EvaluationResult r;
    r.fitness = 1.0;
    r.final_centre = behaviours[t.individual % behaviours.size()];
    p.Record(t, r);
  }
}

TEST(ProjectTest, NovelBehavioursJoinTheArchive) {
  ProjectOptions o = Small();
  o.evolution.population_size = 4;
  o.search.novelty = true;
  o.search.k = 1;
  o.search.threshold = 0.1;
  Project p(o);
  ASSERT_EQ(p.archive().size(), 1u);  // the start
  // Individuals in order, each against the archive as it stands (Algorithm 4.1.1): the first
  // is 5 m from the start and joins; the second repeats it (novelty 0); the third is 5 cm from
  // the start (below the threshold); the fourth is 1 m away and joins.
  RecordBehaviours(p, {{3, 4, 0}, {3, 4, 0}, {0.05, 0, 0}, {0, 0, 1}});
  const GenerationRecord r = p.FinishGeneration();
  EXPECT_TRUE(r.novelty);
  EXPECT_DOUBLE_EQ(r.results[0].novelty, 5.0);
  EXPECT_DOUBLE_EQ(r.results[1].novelty, 0.0);
  EXPECT_DOUBLE_EQ(r.results[2].novelty, 0.05);
  EXPECT_DOUBLE_EQ(r.results[3].novelty, 1.0);
  ASSERT_EQ(p.archive().size(), 3u);
  EXPECT_EQ(p.archive()[1], Eigen::Vector3d(3, 4, 0));
  EXPECT_EQ(p.archive()[2], Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(r.archive_size, 3);
  EXPECT_EQ(r.results[0].score, 5.0);  // selection used novelty
  EXPECT_EQ(r.results[0].fitness, 1.0);  // and the fitness is still recorded
}

TEST(ProjectTest, CoverageCountsOneMetreCellsCumulatively) {
  ProjectOptions o = Small();
  o.evolution.population_size = 4;
  Project p(o);
  // Cells are centred on the start: (0.6, 0.6, 0.6) and (0.7, 0.8, 1.4) share one; (1.6, 0, 0)
  // and (-0.4, 0, 0) (the start's own) do not.
  RecordBehaviours(p, {{0.6, 0.6, 0.6}, {0.7, 0.8, 1.4}, {1.6, 0, 0}, {-0.4, 0, 0}});
  EXPECT_EQ(p.FinishGeneration().coverage, 3);
  RecordBehaviours(p, {{0.1, 0.1, 0.1}, {2.6, 0, 0}, {1.6, 0, 0}, {-0.1, 0, 0}});
  EXPECT_EQ(p.FinishGeneration().coverage, 4);
}

TEST(ProjectTest, CreaturesThatStayPutCoverOneCell) {
  ProjectOptions o = Small();
  o.evolution.population_size = 4;
  o.generations = 2;
  Project p(o);
  // Rounding noise on either side of the start is the start's cell.
  RecordBehaviours(p, {{1e-17, -1e-17, 0}, {-3e-17, 2e-17, -1e-17}, {0, 0, 0}, {-1e-9, 0, 1e-9}});
  EXPECT_EQ(p.FinishGeneration().coverage, 1);
}

TEST(ProjectTest, StoppedAndInvalidCreaturesStayAtTheStart) {
  ProjectOptions o = Small();
  o.evolution.population_size = 3;
  o.search.novelty = true;
  o.search.k = 1;
  Project p(o);
  const std::vector<Task> tasks = p.Tasks();
  for (const Task& t : tasks) {
    EvaluationResult r;
    r.final_centre = {40.0 + t.individual, 0, 0};  // a blow-up flings the centre far
    r.stop_reason = t.individual == 0   ? StopReason::kFinished
                    : t.individual == 1 ? StopReason::kAngularSpeed
                                        : StopReason::kInvalid;
    if (t.individual == 0) r.fitness = 40.0;
    p.Record(t, r);
  }
  const GenerationRecord g = p.FinishGeneration();
  EXPECT_EQ(g.results[0].behaviour, Eigen::Vector3d(40, 0, 0));
  EXPECT_EQ(g.results[1].behaviour, Eigen::Vector3d::Zero());
  EXPECT_EQ(g.results[2].behaviour, Eigen::Vector3d::Zero());
  // Novelty against the nearest of the archive (the start, then the first creature): none for
  // staying put.
  EXPECT_GT(g.results[0].novelty, 0.0);
  EXPECT_EQ(g.results[1].novelty, 0.0);
  EXPECT_EQ(g.coverage, 2);
}

TEST(ProjectTest, BestSoFarIsTheRunningMaximumAndSurvivesACheckpoint) {
  ProjectOptions o = Small();
  o.evolution.population_size = 2;
  o.generations = 4;
  Project p(o);
  const std::vector<double> best = {3.0, 5.0, 2.0, 6.0};
  const std::vector<double> expected = {3.0, 5.0, 5.0, 6.0};
  for (std::size_t g = 0; g < best.size(); ++g) {
    if (g == 2) p = Project(o, p.State());  // resumed from its state between generations
    for (const Task& t : p.Tasks()) {
      EvaluationResult r;
      r.fitness = t.individual == 0 ? best[g] : 1.0;
      p.Record(t, r);
    }
    const GenerationRecord r = p.FinishGeneration();
    EXPECT_EQ(r.best_fitness, best[g]);
    EXPECT_EQ(r.best_so_far, expected[g]) << g;
  }
}

TEST(ProjectTest, NoveltySearchSwitchesToFitness) {
  ProjectOptions o = Small();
  o.evolution.population_size = 4;
  o.generations = 4;
  o.search.novelty = true;
  o.search.switch_generation = 2;
  Project p(o);
  for (int g = 0; g < 4; ++g) {
    RecordBehaviours(p, {{1.0 * g, 0, 0}, {0, 2.0 * g, 0}});
    const GenerationRecord r = p.FinishGeneration();
    EXPECT_EQ(r.novelty, g < 2) << g;
    EXPECT_EQ(r.results[0].score, g < 2 ? r.results[0].novelty : r.results[0].fitness);
  }
}

// Issue 16, goal 3: without learning an elite scores what it scored, so its results are carried
// into the next generation instead of evaluated again; the run is the one that evaluates them.
// With learning (the seed is the individual's own) every individual is evaluated.
TEST(ProjectTest, AnElitesResultsAreCarriedOverAndTheRunIsTheSame) {
  auto run = [](bool carry, bool learning, std::vector<int>* tasks) {
    ProjectOptions o = Small(2);
    o.carry_elites = carry;
    o.generations = 4;
    o.evolution.initial = InitialPopulation::kRandom;
    o.evaluation.base.seconds = 2.0;
    o.evaluation.base.learning.enabled = learning;
    o.evaluation.base.learning.steps = 1;
    o.evaluation.base.learning.step_seconds = 0.5;
    Project p(o);
    std::vector<std::string> results;
    while (!p.finished()) {
      const std::vector<Task> generation = p.Tasks();
      tasks->push_back(static_cast<int>(generation.size()));
      for (const Task& t : generation) {
        p.Record(t, Evaluate(p.GenomeOf(t), o.evaluation.For(t.environment), t.seed));
      }
      EXPECT_TRUE(p.GenerationComplete());
      const GenerationRecord record = p.FinishGeneration();
      for (std::size_t i = 0; i < record.results.size(); ++i) {
        const IndividualResult& r = record.results[i];
        std::string line = std::to_string(record.population[i].id);
        for (const EvaluationResult& e : r.evaluations) {
          line += fmt::format(" {:.17g} {} {} {}", e.fitness, e.steps, e.parts,
                              StopReasonName(e.stop_reason));
        }
        results.push_back(line);
      }
    }
    return results;
  };
  std::vector<int> carried_tasks, all_tasks;
  const std::vector<std::string> carried = run(true, false, &carried_tasks);
  EXPECT_EQ(carried, run(false, false, &all_tasks));
  EXPECT_EQ(all_tasks, (std::vector<int>{24, 24, 24, 24}));
  ASSERT_EQ(carried_tasks.size(), 4u);
  EXPECT_EQ(carried_tasks[0], 24);  // generation 0 has no elites
  for (int g = 1; g < 4; ++g) {
    EXPECT_LT(carried_tasks[g], 24) << "generation " << g << ": its elites are not evaluated";
    EXPECT_EQ(carried_tasks[g] % 2, 0) << "an elite carries both environments";
  }
  std::vector<int> learning_tasks;
  run(true, true, &learning_tasks);
  EXPECT_EQ(learning_tasks, (std::vector<int>{24, 24, 24, 24}));
}

// Issue 16: the next generation's speciation can wait while it is evaluated (the server's
// order, Project::Speciation::kLater): its tasks are the same, and so is the run, whether it is
// done by Speciate() or by the next FinishGeneration.
TEST(ProjectTest, TheNextGenerationsSpeciationCanWaitAndTheRunIsTheSame) {
  ProjectOptions o = Small(2);
  o.generations = 5;
  o.evolution.initial = InitialPopulation::kRandom;
  Project now(o), later(o), left(o);
  std::size_t most_species = 0;
  while (!now.finished()) {
    const std::vector<Task> tasks = now.Tasks();
    for (Project* p : {&later, &left}) {
      const std::vector<Task> theirs = p->Tasks();
      ASSERT_EQ(theirs.size(), tasks.size());
      for (std::size_t k = 0; k < tasks.size(); ++k) {
        EXPECT_EQ(theirs[k].individual, tasks[k].individual);
        EXPECT_EQ(theirs[k].environment, tasks[k].environment);
        EXPECT_TRUE(theirs[k].seed == tasks[k].seed);
        EXPECT_TRUE(p->GenomeOf(theirs[k]) == now.GenomeOf(tasks[k]));
      }
      for (const Task& t : theirs) p->Record(t, Fake(t));
    }
    for (const Task& t : tasks) now.Record(t, Fake(t));
    const GenerationRecord a = now.FinishGeneration();
    const GenerationRecord b = later.FinishGeneration(Project::Speciation::kLater);
    const GenerationRecord c = left.FinishGeneration(Project::Speciation::kLater);
    EXPECT_EQ(later.speciation_pending(), !later.finished());
    most_species = std::max(most_species, now.evolution().species().size());
    for (const GenerationRecord* r : {&b, &c}) {
      EXPECT_EQ(r->best_fitness, a.best_fitness);
      EXPECT_EQ(r->threshold, a.threshold);
      ASSERT_EQ(r->species.size(), a.species.size());
      for (std::size_t j = 0; j < a.species.size(); ++j) {
        EXPECT_EQ(r->species[j].id, a.species[j].id);
        EXPECT_EQ(r->species[j].size, a.species[j].size);
        EXPECT_EQ(r->species[j].offspring, a.species[j].offspring);
      }
    }
    later.Speciate();
    EXPECT_FALSE(later.speciation_pending());
    EXPECT_EQ(ToProto(later.State()).SerializeAsString(), ToProto(now.State()).SerializeAsString());
  }
  EXPECT_TRUE(later.finished() && left.finished());
  EXPECT_GT(most_species, 1u) << "a run of one species would not show the speciation's order";
}

// A project restored from a checkpoint taken between generations (through its encoding) does
// not evaluate the elites of the generation it resumes: their carried results are in the
// checkpoint, and it goes on as the project it was taken from.
TEST(ProjectTest, ARestoredProjectCarriesItsElitesResultsOver) {
  ProjectOptions o = Small(2);
  o.carry_elites = true;
  o.generations = 4;
  Project a(o);
  for (const Task& t : a.Tasks()) a.Record(t, Fake(t));
  a.FinishGeneration();
  const std::vector<Task> carried = a.Tasks();
  ASSERT_LT(carried.size(), 24u) << "generation 1 has elites";
  const v1::SavedProject saved = ToProto(a.State());
  EXPECT_EQ(saved.carried_size(), static_cast<int>(24 - carried.size()));
  StatusOr<ProjectState> state = FromProto(saved, o.evolution.neat.limits);
  ASSERT_TRUE(state.ok()) << state.status().ToString();
  Project b(o, *std::move(state));
  while (!a.finished()) {
    const std::vector<Task> tasks = a.Tasks();
    const std::vector<Task> theirs = b.Tasks();
    ASSERT_EQ(theirs.size(), tasks.size()) << "generation " << a.generation();
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      EXPECT_EQ(theirs[k].individual, tasks[k].individual);
      EXPECT_EQ(theirs[k].environment, tasks[k].environment);
    }
    for (const Task& t : tasks) a.Record(t, Fake(t));
    for (const Task& t : theirs) b.Record(t, Fake(t));
    ASSERT_TRUE(b.GenerationComplete());
    const GenerationRecord ra = a.FinishGeneration();
    const GenerationRecord rb = b.FinishGeneration();
    EXPECT_EQ(rb.carried, ra.carried);
    ASSERT_EQ(rb.results.size(), ra.results.size());
    for (std::size_t i = 0; i < ra.results.size(); ++i) {
      EXPECT_EQ(rb.results[i].fitness, ra.results[i].fitness) << "individual " << i;
    }
    EXPECT_EQ(ToProto(b.State()).SerializeAsString(), ToProto(a.State()).SerializeAsString());
  }
  // A damaged checkpoint's carried result that fits no task is evaluated instead.
  v1::SavedProject damaged = saved;
  damaged.mutable_carried(0)->set_individual(1000);
  StatusOr<ProjectState> restored = FromProto(damaged, o.evolution.neat.limits);
  ASSERT_TRUE(restored.ok());
  EXPECT_EQ(Project(o, *std::move(restored)).Tasks().size(), carried.size() + 1);
}

// A result the scheduler gave up on (every attempt lost) is a stand-in, not the genome's score:
// an elite whose parent has one is evaluated again.
TEST(ProjectTest, AGivenUpResultIsNotCarriedOver) {
  for (const bool given_up : {false, true}) {
    ProjectOptions o = Small();
    o.carry_elites = true;
    Project p(o);
    for (const Task& t : p.Tasks()) {
      EvaluationResult r = Fake(t);
      if (given_up) {
        r.fitness = 0.0;
        r.stop_reason = StopReason::kFailed;
      }
      p.Record(t, r);
    }
    const GenerationRecord record = p.FinishGeneration();
    EXPECT_EQ(record.carried, 0);
    if (given_up) {
      EXPECT_EQ(p.Tasks().size(), 12u) << "every elite evaluated again";
    } else {
      EXPECT_LT(p.Tasks().size(), 12u) << "the elites carried over";
    }
  }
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

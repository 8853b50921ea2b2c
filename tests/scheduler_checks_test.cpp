// The integration check of every generation's best (EvaluationPlan::check): side tasks at the
// check's substeps, reported to the sink, and a project that finishes once its checks are in.
#include <map>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "server/scheduler/scheduler.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

struct FakeClock {
  double now = 1000.0;
};

Scheduler::Options Opts(FakeClock& clock) {
  Scheduler::Options o;
  o.clock = [&clock] { return clock.now; };
  return o;
}

ProjectOptions Checked(int population, int generations, int substeps = 4) {
  ProjectOptions o;
  o.evolution.population_size = population;
  o.evolution.initial = InitialPopulation::kRandom;
  o.generations = generations;
  o.evaluation.base.seconds = 1.0;
  o.evaluation.environments = {Environment{}};
  o.evaluation.check.substeps = substeps;
  return o;
}

struct Log {
  std::map<int, CheckReport> checks;  // by generation
  std::map<int, CheckRequest> bests;  // each generation's best, as a check would ask for it
  std::vector<CheckRequest> unchecked;                    // what UncheckedGenerations gives
};

class CheckSink : public ProjectSink {
 public:
  explicit CheckSink(Log* log) : log_(log) {}
  Status OnGeneration(const GenerationRecord& r, bool, double) override {
    const auto b = static_cast<std::size_t>(r.best);
    log_->bests[r.generation] = CheckRequest{r.generation, r.population[b].id,
                                             r.population[b].genome, r.results[b].seed,
                                             r.best_fitness};
    return Status::Ok();
  }
  Status OnCheck(const CheckReport& report) override {
    EXPECT_EQ(log_->checks.count(report.generation), 0u) << "one report a generation";
    log_->checks[report.generation] = report;
    return Status::Ok();
  }
  std::vector<CheckRequest> UncheckedGenerations() override { return log_->unchecked; }

 private:
  Log* log_;
};

std::vector<LeasedTask> Take(Scheduler& s, std::uint64_t worker) {
  std::vector<LeasedTask> out;
  s.Lease(worker, 1000, 0.0, [&](StatusOr<std::vector<LeasedTask>> r) {
    ASSERT_TRUE(r.ok()) << r.status().message();
    out = *std::move(r);
  });
  return out;
}

// Evaluates what is leased; with `scale`, a check task's result is that times the fitness at
// the run's integration (a worker whose finer test finds that share).
std::vector<TaskOutcome> Evaluated(const std::vector<LeasedTask>& tasks, double scale = 0.0) {
  std::vector<TaskOutcome> out;
  for (const LeasedTask& t : tasks) {
    EvaluationOptions options = *t.options;
    if (scale > 0.0) options.physics.substeps = 1;
    EvaluationResult r = Evaluate(t.genome(), options, t.task.seed);
    if (scale > 0.0 && t.options->physics.substeps > 1) r.fitness *= scale;
    out.push_back({t.task_id, r, 0.01, nullptr});
  }
  return out;
}

int CheckTasks(const std::vector<LeasedTask>& tasks) {
  int n = 0;
  for (const LeasedTask& t : tasks) n += t.options->physics.substeps == 4 ? 1 : 0;
  return n;
}

TEST(SchedulerCheckTest, EveryGenerationsBestIsCheckedFirstInLineWhileTheNextIsEvaluated) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  Log log;
  const std::uint64_t id = s.AddProject(Checked(6, 4), std::make_unique<CheckSink>(&log));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  // Generation 0: no check yet.
  std::vector<LeasedTask> tasks = Take(s, w);
  EXPECT_EQ(CheckTasks(tasks), 0);
  s.Submit(w, Evaluated(tasks));
  // Each next generation's lease begins with the last one's best, at the check's 4 ODE steps a
  // step (unless that best is the one checked before: the same test, not made again).
  int checked = 0;
  for (int g = 1; g < 4; ++g) {
    tasks = Take(s, w);
    ASSERT_FALSE(tasks.empty());
    if (tasks.front().options->physics.substeps == 4) {
      EXPECT_EQ(tasks.front().task.generation, g - 1);
      ++checked;
    }
    EXPECT_LE(CheckTasks(tasks), 1);
    s.Submit(w, Evaluated(tasks));
  }
  while (s.Get(id)->state() == v1::PROJECT_RUNNING) {
    tasks = Take(s, w);
    ASSERT_EQ(tasks.size(), 1u) << "the last generation's check alone";
    checked += CheckTasks(tasks);
    s.Submit(w, Evaluated(tasks));
  }
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  ASSERT_EQ(log.checks.size(), 4u);
  int made = 0;
  for (const auto& [g, report] : log.checks) {
    EXPECT_TRUE(report.checked) << report.error;
    EXPECT_EQ(report.substeps, 4);
    EXPECT_EQ(report.fitness, log.bests.at(g).fitness);
    EXPECT_EQ(report.id, log.bests.at(g).id);
    made += report.repeated ? 0 : 1;
    if (report.repeated) {
      EXPECT_EQ(log.bests.at(g).genome, log.bests.at(g - 1).genome);
      EXPECT_EQ(report.robust_fitness, log.checks.at(g - 1).robust_fitness);
    }
  }
  EXPECT_EQ(made, checked);
  EXPECT_EQ(s.Get(id)->alarms(), 0u) << s.Get(id)->last_alarm();
}

TEST(SchedulerCheckTest, AProjectFinishesOnlyOnceItsLastBestIsChecked) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  Log log;
  const std::uint64_t id = s.AddProject(Checked(6, 1), std::make_unique<CheckSink>(&log));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> tasks = Take(s, w);
  ASSERT_EQ(tasks.size(), 6u);
  s.Submit(w, Evaluated(tasks));
  // Every evaluation is in; the check is out: running, nothing but the check to lease.
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_RUNNING);
  EXPECT_TRUE(log.checks.empty());
  const std::vector<LeasedTask> check = Take(s, w);
  ASSERT_EQ(check.size(), 1u);
  EXPECT_EQ(check.front().options->physics.substeps, 4);
  EXPECT_EQ(check.front().genome(), log.bests.at(0).genome);
  s.Submit(w, Evaluated(check));
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  ASSERT_EQ(log.checks.size(), 1u);
  EXPECT_EQ(log.checks.at(0).robust_fitness,
            Evaluate(check.front().genome(), *check.front().options, check.front().task.seed)
                .fitness);
}

TEST(SchedulerCheckTest, ABestThatLosesMoreThanTheAlarmShareRaisesTheAlarm) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  Log log;
  ProjectOptions options = Checked(6, 2);
  const std::uint64_t id = s.AddProject(options, std::make_unique<CheckSink>(&log));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  // A check at a finer step that finds half the fitness.
  for (int i = 0; i < 3; ++i) s.Submit(w, Evaluated(Take(s, w), 0.5));
  ASSERT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  ASSERT_EQ(log.checks.size(), 2u);
  int alarms = 0;
  for (const auto& [g, report] : log.checks) {
    EXPECT_DOUBLE_EQ(report.robust_fitness, 0.5 * report.fitness);
    EXPECT_EQ(report.alarm, report.fitness > 0.0);
    alarms += report.alarm && !report.repeated ? 1 : 0;  // (a best alarms once)
  }
  EXPECT_EQ(s.Get(id)->alarms(), static_cast<std::uint32_t>(alarms));
  ASSERT_GT(alarms, 0);
  EXPECT_NE(s.Get(id)->last_alarm().find("keeps 50 %"), std::string::npos)
      << s.Get(id)->last_alarm();
}

TEST(SchedulerCheckTest, AProjectWithoutChecksHasNoCheckTasks) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  Log log;
  const std::uint64_t id = s.AddProject(Checked(4, 2, 0), std::make_unique<CheckSink>(&log));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  for (int i = 0; i < 2; ++i) {
    const std::vector<LeasedTask> tasks = Take(s, w);
    for (const LeasedTask& t : tasks) EXPECT_EQ(t.options->physics.substeps, 1);
    s.Submit(w, Evaluated(tasks));
  }
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_TRUE(log.checks.empty());
}

TEST(SchedulerCheckTest, AFinishedProjectRestoredWithUncheckedBestsFinishesOnceTheyAreChecked) {
  FakeClock clock;
  const ProjectOptions options = Checked(6, 2);
  // The whole run, to take its final state and its bests from.
  Scheduler first(Opts(clock));
  Log whole;
  ProjectState state;
  {
    class Keeping : public CheckSink {
     public:
      Keeping(Log* log, ProjectState* state) : CheckSink(log), state_(state) {}
      Status OnCheckpoint(const Project& project, const ProjectProgress&) override {
        *state_ = project.State();
        return Status::Ok();
      }
     private:
      ProjectState* state_;
    };
    const std::uint64_t id = first.AddProject(options, std::make_unique<Keeping>(&whole, &state));
    const std::uint64_t w = first.RegisterWorker("w", 64);
    for (int i = 0; i < 3; ++i) first.Submit(w, Evaluated(Take(first, w)));
    ASSERT_EQ(first.Get(id)->state(), v1::PROJECT_FINISHED);
  }
  ASSERT_TRUE(state.finished);
  // Restored as a stop between the last checkpoint and the last check leaves it.
  Log after;
  after.unchecked.push_back(whole.bests.at(1));
  Scheduler s(Opts(clock));
  RestoredProject restored;
  restored.id = 3;
  restored.options = options;
  restored.state = state;
  restored.sink = std::make_unique<CheckSink>(&after);
  restored.project_state = v1::PROJECT_RUNNING;
  s.Restore(std::move(restored));
  EXPECT_EQ(s.Get(3)->state(), v1::PROJECT_RUNNING) << "waiting for its check";
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> tasks = Take(s, w);
  ASSERT_EQ(tasks.size(), 1u);
  EXPECT_EQ(tasks.front().task.generation, 1);
  s.Submit(w, Evaluated(tasks));
  EXPECT_EQ(s.Get(3)->state(), v1::PROJECT_FINISHED);
  ASSERT_EQ(after.checks.size(), 1u);
  EXPECT_TRUE(after.checks.at(1).checked);
  // The same test as the run's own check of it.
  EXPECT_EQ(after.checks.at(1).robust_fitness, whole.checks.at(1).robust_fitness);
}

}  // namespace
}  // namespace ero

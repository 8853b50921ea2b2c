#include "server/scheduler/scheduler.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/project/project_spec.h"
#include "server/scheduler/task_order.h"
#include "tests/test_genomes.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/replay_recorder.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using ero::testing::Flapper;

// A clock the test moves by hand.
struct FakeClock {
  double now = 1000.0;
};

Scheduler::Options Opts(FakeClock& clock) {
  Scheduler::Options o;
  o.lease_seconds = 10.0;
  o.worker_timeout = 100.0;
  o.clock = [&clock] { return clock.now; };
  return o;
}

ProjectOptions Small(int population = 6, int generations = 2) {
  ProjectOptions o;
  o.evolution.population_size = population;
  o.generations = generations;
  o.evaluation.base.seconds = 1.0;
  o.evaluation.environments = {Environment{}};
  o.carry_elites = false;  // every individual evaluated: the tests count tasks (but below)
  o.evaluation.check.substeps = 0;  // nor checks of the bests (CheckTest has them)
  return o;
}

// Counts the generations it was given.
class CountingSink : public ProjectSink {
 public:
  explicit CountingSink(int* generations) : generations_(generations) {}
  Status OnGeneration(const GenerationRecord&, bool, double) override {
    ++*generations_;
    return Status::Ok();
  }

 private:
  int* generations_;
};

class FailingSink : public ProjectSink {
 public:
  Status OnGeneration(const GenerationRecord&, bool, double) override {
    return FailedPreconditionError("disk full");
  }
};

// A synchronous lease without waiting.
std::vector<LeasedTask> Take(Scheduler& s, std::uint64_t worker, int max) {
  std::vector<LeasedTask> out;
  s.Lease(worker, max, 0.0, [&](StatusOr<std::vector<LeasedTask>> r) {
    ASSERT_TRUE(r.ok()) << r.status().message();
    out = *std::move(r);
  });
  return out;
}

std::vector<TaskOutcome> Evaluated(const std::vector<LeasedTask>& tasks) {
  std::vector<TaskOutcome> out;
  for (const LeasedTask& t : tasks) {
    out.push_back({t.task_id, Evaluate(t.genome(), *t.options, t.task.seed), 0.01, nullptr});
  }
  return out;
}

TEST(SchedulerTest, RunsAProjectToTheEnd) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(6, 3), std::make_unique<CountingSink>(&generations));
  EXPECT_EQ(id, 1u);
  const std::uint64_t w = s.RegisterWorker("w", 64);
  for (int g = 0; g < 3; ++g) {
    ASSERT_EQ(s.Get(id)->state(), v1::PROJECT_RUNNING);
    EXPECT_EQ(s.Get(id)->tasks_queued(), 6u);
    const std::vector<LeasedTask> tasks = Take(s, w, 100);
    ASSERT_EQ(tasks.size(), 6u);
    EXPECT_EQ(s.Get(id)->tasks_in_flight(), 6u);
    EXPECT_EQ(s.Get(id)->workers(), 1u);
    for (const LeasedTask& t : tasks) EXPECT_EQ(t.task.generation, g);
    const SubmitSummary summary = s.Submit(w, Evaluated(tasks));
    EXPECT_EQ(summary.accepted, 6);
    EXPECT_EQ(summary.ignored, 0);
  }
  const v1::ProjectStatus status = *s.Get(id);
  EXPECT_EQ(status.state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(status.generation(), 3u);
  EXPECT_EQ(status.tasks_generated(), 18u);
  EXPECT_EQ(status.tasks_finished(), 18u);
  EXPECT_EQ(generations, 3);
  EXPECT_TRUE(Take(s, w, 10).empty());
  const v1::ProjectStatistics stats = *s.Statistics(id);
  ASSERT_EQ(stats.generations_size(), 3);
  EXPECT_EQ(stats.generations(2).generation(), 2u);
  EXPECT_NEAR(stats.simulating_seconds(), 18 * 0.01, 1e-9);
  EXPECT_EQ(s.Workers().at(0).tasks_done(), 18u);
}

TEST(SchedulerTest, DuplicateAndUnknownResultsAreIgnored) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 2), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> tasks = Take(s, w, 1);
  ASSERT_EQ(tasks.size(), 1u);
  std::vector<TaskOutcome> twice = Evaluated(tasks);
  twice.push_back(twice.front());
  twice.push_back({999999, EvaluationResult{}, 0.0, nullptr});
  const SubmitSummary summary = s.Submit(w, twice);
  EXPECT_EQ(summary.accepted, 1);
  EXPECT_EQ(summary.ignored, 2);
  EXPECT_EQ(s.Get(id)->tasks_finished(), 1u);
  // A result whose fitness is not a number is refused and puts the task back in the queue.
  std::vector<LeasedTask> next = Take(s, w, 1);
  std::vector<TaskOutcome> bad = Evaluated(next);
  bad[0].result.fitness = std::nan("");
  const SubmitSummary refused = s.Submit(w, bad);
  EXPECT_EQ(refused.refused, 1);
  ASSERT_EQ(refused.refusals.size(), 1u);
  EXPECT_THAT(refused.refusals[0], HasSubstr("fitness: nan"));
  EXPECT_EQ(s.Get(id)->tasks_queued(), 3u);
  EXPECT_EQ(s.counters().ignored, 2);
  EXPECT_EQ(s.counters().refused, 1);
}

TEST(SchedulerTest, ExpiredLeasesGoToAnotherWorkerAndTheFirstResultWins) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.backups = false;  // this test is about expiry alone
  Scheduler s(options);
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 64);
  const std::uint64_t b = s.RegisterWorker("b", 64);
  const std::vector<LeasedTask> held = Take(s, a, 4);
  ASSERT_EQ(held.size(), 4u);
  EXPECT_TRUE(Take(s, b, 4).empty());
  // A heartbeat keeps the leases alive past their first deadline.
  clock.now += 8.0;
  std::vector<std::uint64_t> ids;
  for (const LeasedTask& t : held) ids.push_back(t.task_id);
  EXPECT_TRUE(s.Heartbeat(a, ids)->empty());
  clock.now += 8.0;
  s.Tick();
  EXPECT_TRUE(Take(s, b, 4).empty());
  // Silence: after the deadline the tasks are queued again and b takes them.
  clock.now += 11.0;
  s.Tick();
  EXPECT_EQ(s.counters().expired, 4);
  // Lost together: none is charged an attempt, and each goes alone to a worker that holds
  // nothing else, first in line.
  EXPECT_EQ(s.counters().suspects, 4);
  std::vector<LeasedTask> retried;
  for (int i = 0; i < 2; ++i) {
    const std::vector<LeasedTask> one = Take(s, b, 4);
    ASSERT_EQ(one.size(), 1u) << i;
    EXPECT_EQ(one[0].task_id, held[static_cast<std::size_t>(i)].task_id);
    EXPECT_TRUE(Take(s, b, 4).empty()) << "b holds a suspect: the others wait";
    // b finishes it; a's late result for it is ignored below.
    EXPECT_EQ(s.Submit(b, Evaluated(one)).accepted, 1);
    retried.push_back(one[0]);
  }
  EXPECT_EQ(s.Get(id)->tasks_queued(), 2u);
  const SubmitSummary late = s.Submit(a, Evaluated(held));
  EXPECT_EQ(late.accepted, 2);
  EXPECT_EQ(late.ignored, 2);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(s.counters().failed, 0);
}

// No straggler copies, and a single charged loss fails the task.
Scheduler::Options Unforgiving(FakeClock& clock) {
  Scheduler::Options options = Opts(clock);
  options.backups = false;
  options.max_attempts = 1;
  return options;
}

// A task lost alone is charged an attempt; lost with others, not: the worker may not have started
// them (a poison task among prefetched ones, docs/reliability.md row 5).
TEST(SchedulerTest, TasksLostTogetherAreNotChargedAndThenGoAlone) {
  FakeClock clock;
  Scheduler s(Unforgiving(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 1);
  ASSERT_EQ(Take(s, a, 8).size(), 3u);  // one thread and a prefetch of 2
  clock.now += 11.0;
  s.Tick();
  EXPECT_EQ(s.counters().suspects, 3);
  EXPECT_EQ(s.counters().failed, 0);
  // A suspect goes only to a worker with empty hands, and then alone: while b holds it, b is
  // given nothing else (so that losing it is b's suspect's doing, never in company again).
  const std::uint64_t b = s.RegisterWorker("b", 4);
  const std::vector<LeasedTask> for_b = Take(s, b, 8);
  ASSERT_EQ(for_b.size(), 1u);
  EXPECT_TRUE(Take(s, b, 8).empty());
  EXPECT_EQ(s.Get(id)->tasks_queued(), 3u);
  // b finishes it, then takes the next suspect, alone again, and dies with it: that one is
  // charged (and with max_attempts 1, failed).
  s.Submit(b, Evaluated(for_b));
  const std::vector<LeasedTask> next = Take(s, b, 8);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_TRUE(Take(s, b, 8).empty());
  clock.now += 11.0;
  s.Tick();
  EXPECT_EQ(s.counters().failed, 1);
  // An honest worker finishes the rest.
  const std::uint64_t honest = s.RegisterWorker("honest", 8);
  while (s.Get(id)->state() == v1::PROJECT_RUNNING) {
    const std::vector<LeasedTask> tasks = Take(s, honest, 8);
    ASSERT_FALSE(tasks.empty());
    s.Submit(honest, Evaluated(tasks));
  }
  EXPECT_EQ(s.Get(id)->tasks_failed(), 1u);
}

// A worker's leases run out together: one leased after its last heartbeat is due later than
// the others, yet it is lost with them (in company, so none is charged), not alone afterwards.
TEST(SchedulerTest, AGoneWorkersLeasesRunOutTogether) {
  FakeClock clock;
  Scheduler s(Unforgiving(clock));
  int generations = 0;
  s.AddProject(Small(4, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 1);
  const std::vector<LeasedTask> first = Take(s, a, 1);
  ASSERT_EQ(first.size(), 1u);
  clock.now += 5.0;
  ASSERT_TRUE(s.Heartbeat(a, {first[0].task_id}).ok());
  clock.now += 3.0;
  ASSERT_EQ(Take(s, a, 2).size(), 2u);  // heard 3 s after the heartbeat
  clock.now += 7.5;                     // the first is due, the other two not yet
  s.Tick();
  EXPECT_EQ(s.counters().expired, 3);
  EXPECT_EQ(s.counters().suspects, 3);
  EXPECT_EQ(s.counters().failed, 0);
}

// A long poll that cannot be served (its worker's hands are full) does not hold up the ones
// behind it when tasks appear.
TEST(SchedulerTest, AWaiterWithoutRoomDoesNotHoldUpTheOthers) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.hand_over = false;  // (the idle worker would take over one of the full one's)
  Scheduler s(options);
  int generations = 0;
  s.AddProject(Small(3, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t full = s.RegisterWorker("full", 1);
  ASSERT_EQ(Take(s, full, 3).size(), 3u);  // one thread and 2 ready: no room
  std::optional<StatusOr<std::vector<LeasedTask>>> for_full, for_idle;
  s.Lease(full, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { for_full = std::move(r); });
  const std::uint64_t idle = s.RegisterWorker("idle", 1);
  s.Lease(idle, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { for_idle = std::move(r); });
  EXPECT_FALSE(for_full.has_value());
  EXPECT_FALSE(for_idle.has_value());
  s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  EXPECT_FALSE(for_full.has_value());
  ASSERT_TRUE(for_idle.has_value());
  ASSERT_TRUE(for_idle->ok());
  EXPECT_EQ((*for_idle)->size(), 1u);
}

// Removing a project frees the hands of the workers holding its tasks: a long poll held for want
// of room is answered then with another project's tasks, not at the next tick.
TEST(SchedulerTest, RemovingAProjectAnswersALongPollItsTasksHeldUp) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.hand_over = false;
  Scheduler s(options);
  int generations = 0;
  const std::uint64_t first = s.AddProject(Small(3, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 1);
  ASSERT_EQ(Take(s, w, 3).size(), 3u);  // one thread and 2 ready: no room
  const std::uint64_t second = s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  std::optional<StatusOr<std::vector<LeasedTask>>> answer;
  s.Lease(w, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { answer = std::move(r); });
  EXPECT_FALSE(answer.has_value());
  ASSERT_TRUE(s.Remove(first).ok());
  ASSERT_TRUE(answer.has_value()) << "answered at once";
  ASSERT_TRUE(answer->ok());
  ASSERT_EQ((*answer)->size(), 1u);
  EXPECT_EQ((*answer)->front().project_id, second);
}

TEST(SchedulerTest, LongPollsAreServedWhenTasksAppearAndAnswerEmptyWhenTheWaitEnds) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  std::optional<StatusOr<std::vector<LeasedTask>>> answer;
  s.Lease(w, 2, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { answer = std::move(r); });
  EXPECT_FALSE(answer.has_value());  // waiting
  int generations = 0;
  s.AddProject(Small(4, 1), std::make_unique<CountingSink>(&generations));
  ASSERT_TRUE(answer.has_value());
  ASSERT_TRUE(answer->ok());
  EXPECT_EQ((*answer)->size(), 2u);
  // With the queue empty, a second waiter's time runs out.
  Take(s, w, 2);
  answer.reset();
  s.Lease(w, 2, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { answer = std::move(r); });
  clock.now += 3.0;
  s.Tick();
  EXPECT_FALSE(answer.has_value());
  clock.now += 3.0;
  s.Tick();
  ASSERT_TRUE(answer.has_value());
  EXPECT_TRUE((*answer)->empty());
  // Shutdown answers waiters with Unavailable.
  answer.reset();
  s.Lease(w, 2, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { answer = std::move(r); });
  s.Shutdown();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status().code(), StatusCode::kUnavailable);
}

TEST(SchedulerTest, RunningProjectsShareTheWorkers) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int g1 = 0, g2 = 0;
  const std::uint64_t big = s.AddProject(Small(20, 1), std::make_unique<CountingSink>(&g1));
  const std::uint64_t small = s.AddProject(Small(8, 1), std::make_unique<CountingSink>(&g2));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> tasks = Take(s, w, 8);
  int from_big = 0;
  for (const LeasedTask& t : tasks) from_big += t.project_id == big;
  EXPECT_EQ(from_big, 4);
  EXPECT_EQ(s.Get(small)->tasks_in_flight(), 4u);
  // A paused project leases nothing new, but takes results in flight.
  ASSERT_EQ(s.Pause(small)->state(), v1::PROJECT_PAUSED);
  const std::vector<LeasedTask> more = Take(s, w, 8);
  ASSERT_EQ(more.size(), 8u);
  for (const LeasedTask& t : more) EXPECT_EQ(t.project_id, big);
  std::vector<LeasedTask> small_tasks;
  for (const LeasedTask& t : tasks) {
    if (t.project_id == small) small_tasks.push_back(t);
  }
  EXPECT_EQ(s.Submit(w, Evaluated(small_tasks)).accepted, 4);
  EXPECT_EQ(s.Get(small)->tasks_finished(), 4u);
  EXPECT_EQ(s.Get(small)->tasks_queued(), 4u);
  ASSERT_EQ(s.Resume(small)->state(), v1::PROJECT_RUNNING);
  const std::vector<LeasedTask> after = Take(s, w, 4);
  ASSERT_EQ(after.size(), 4u);
  for (const LeasedTask& t : after) EXPECT_EQ(t.project_id, small);
}

TEST(SchedulerTest, RemoveCancelsTasksAndForgetsTheProject) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 2), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  std::vector<v1::WatchEvent> events;
  ASSERT_TRUE(s.Watch(id, [&](const v1::WatchEvent& e) { events.push_back(e); }).ok());
  ASSERT_EQ(events.size(), 1u);
  const std::vector<LeasedTask> tasks = Take(s, w, 2);
  ASSERT_EQ(s.Remove(id)->state(), v1::PROJECT_REMOVED);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events.back().status().state(), v1::PROJECT_REMOVED);
  EXPECT_EQ(*s.Heartbeat(w, {tasks[0].task_id, tasks[1].task_id}),
            (std::vector<std::uint64_t>{tasks[0].task_id, tasks[1].task_id}));
  EXPECT_EQ(s.Submit(w, Evaluated(tasks)).ignored, 2);
  EXPECT_THAT(std::string(s.Get(id).status().message()), HasSubstr("no project 1"));
  EXPECT_EQ(s.Remove(id).status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(s.List().empty());
}

TEST(SchedulerTest, ErrorsNameWhatIsWrong) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  EXPECT_THAT(std::string(s.Pause(7).status().message()), HasSubstr("no project 7"));
  EXPECT_EQ(s.Watch(7, [](const v1::WatchEvent&) {}).status().code(), StatusCode::kNotFound);
  std::optional<Status> lease;
  s.Lease(42, 1, 0.0, [&](StatusOr<std::vector<LeasedTask>> r) { lease = r.status(); });
  ASSERT_TRUE(lease.has_value());
  EXPECT_EQ(lease->code(), StatusCode::kNotFound);
  EXPECT_THAT(std::string(lease->message()), HasSubstr("unknown worker 42"));
  EXPECT_EQ(s.Heartbeat(42, {}).status().code(), StatusCode::kNotFound);
  // Pausing or resuming a finished project.
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  s.Submit(w, Evaluated(Take(s, w, 2)));
  ASSERT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_THAT(std::string(s.Pause(id).status().message()),
              HasSubstr("project 1 is finished: only a running project can be paused"));
  EXPECT_EQ(s.Resume(id).status().code(), StatusCode::kFailedPrecondition);
  // A silent worker is forgotten.
  clock.now += 101.0;
  s.Tick();
  EXPECT_TRUE(s.Workers().empty());
}

TEST(SchedulerTest, ASinkErrorFailsTheProject) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  const std::uint64_t id = s.AddProject(Small(2, 3), std::make_unique<FailingSink>());
  const std::uint64_t w = s.RegisterWorker("w", 64);
  s.Submit(w, Evaluated(Take(s, w, 2)));
  const v1::ProjectStatus status = *s.Get(id);
  EXPECT_EQ(status.state(), v1::PROJECT_FAILED);
  EXPECT_EQ(status.error(), "disk full");
  EXPECT_TRUE(Take(s, w, 2).empty());
}

TEST(SchedulerTest, WatchersSeeEveryGeneration) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(3, 2), std::make_unique<CountingSink>(&generations));
  std::vector<v1::WatchEvent> events;
  const std::uint64_t watch = *s.Watch(id, [&](const v1::WatchEvent& e) { events.push_back(e); });
  const std::uint64_t w = s.RegisterWorker("w", 64);
  s.Submit(w, Evaluated(Take(s, w, 3)));
  ASSERT_EQ(events.size(), 2u);
  ASSERT_EQ(events[1].generations_size(), 1);
  EXPECT_EQ(events[1].generations(0).generation(), 0u);
  EXPECT_EQ(events[1].generations(0).evaluations(), 3u);
  s.Unwatch(watch);
  s.Submit(w, Evaluated(Take(s, w, 3)));
  EXPECT_EQ(events.size(), 2u);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
}

}  // namespace
}  // namespace ero

namespace ero {
namespace {

TEST(SchedulerTest, IdleWorkersRunCopiesOfStragglersAndTheFirstResultWins) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 64);
  const std::uint64_t b = s.RegisterWorker("b", 64);
  const std::vector<LeasedTask> held = Take(s, a, 4);
  ASSERT_EQ(held.size(), 4u);
  // Three results come in at once; the fourth straggles.
  EXPECT_EQ(s.Submit(a, Evaluated({held[0], held[1], held[2]})).accepted, 3);
  EXPECT_TRUE(Take(s, b, 1).empty());  // not yet overdue
  EXPECT_TRUE(Take(s, a, 1).empty());  // never a copy for the worker that holds it
  clock.now += 2.0;
  const std::vector<LeasedTask> copy = Take(s, b, 1);
  ASSERT_EQ(copy.size(), 1u);
  EXPECT_EQ(copy[0].task_id, held[3].task_id);
  EXPECT_TRUE(Take(s, b, 1).empty());  // one copy per task
  EXPECT_EQ(s.counters().backups, 1);
  EXPECT_EQ(s.Submit(b, Evaluated(copy)).accepted, 1);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  // The original's result, late, is not applied twice.
  EXPECT_EQ(s.Submit(a, Evaluated({held[3]})).ignored, 1);
  EXPECT_EQ(s.Get(id)->tasks_finished(), 4u);
  EXPECT_EQ(s.counters().expired, 0);
}

// A copy of a straggler is in its worker's hands as a leased task is: it counts against the
// worker's threads and prefetch, shows in `ero workers`, and leaves its hands when the task ends.
TEST(SchedulerTest, CopiesOfStragglersCountAgainstTheWorkersRoom) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.prefetch = 0;
  Scheduler s(options);
  int generations = 0;
  s.AddProject(Small(3, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 64);
  const std::uint64_t b = s.RegisterWorker("b", 1);
  const std::vector<LeasedTask> held = Take(s, a, 3);
  ASSERT_EQ(held.size(), 3u);
  EXPECT_EQ(s.Submit(a, Evaluated({held[0]})).accepted, 1);  // two stragglers left
  clock.now += 2.0;
  const std::vector<LeasedTask> copy = Take(s, b, 1);
  ASSERT_EQ(copy.size(), 1u);
  EXPECT_TRUE(Take(s, b, 1).empty());  // its one thread is busy with the copy
  const auto in_flight = [&](std::uint64_t w) {
    for (const v1::WorkerInfo& info : s.Workers()) {
      if (info.id() == w) return info.tasks_in_flight();
    }
    return 0u;
  };
  EXPECT_EQ(in_flight(b), 1u);
  // The original's result ends the task: the copy leaves b's hands, and b may take the other.
  EXPECT_EQ(s.Submit(a, Evaluated({copy[0]})).accepted, 1);
  EXPECT_EQ(in_flight(b), 0u);
  EXPECT_EQ(Take(s, b, 1).size(), 1u);
  EXPECT_EQ(s.counters().backups, 2);
}

TEST(SchedulerTest, NoCopiesOfTasksWhoseHolderWentSilentOrThatFailedBefore) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.heartbeat_seconds = 1.0;  // alive: heard within 3 s
  Scheduler s(options);
  int generations = 0;
  s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 64);
  const std::uint64_t b = s.RegisterWorker("b", 64);
  const std::vector<LeasedTask> held = Take(s, a, 2);
  ASSERT_EQ(held.size(), 2u);
  clock.now += 5.0;  // a is silent: perhaps it crashed on these
  EXPECT_TRUE(Take(s, b, 1).empty());
  ASSERT_TRUE(s.Heartbeat(a, {held[0].task_id}).ok());  // a lives, and still works on task 0
  const std::vector<LeasedTask> copy = Take(s, b, 1);
  ASSERT_EQ(copy.size(), 1u);
  EXPECT_EQ(copy[0].task_id, held[0].task_id);
  // Task 1's lease runs out (a lost attempt), task 0's is kept: leased again, task 1 is never
  // copied.
  clock.now += 4.0;
  ASSERT_TRUE(s.Heartbeat(a, {held[0].task_id}).ok());
  clock.now += 1.0;
  s.Tick();
  EXPECT_EQ(s.counters().expired, 1);
  const std::uint64_t c = s.RegisterWorker("c", 64);
  ASSERT_EQ(Take(s, c, 1).size(), 1u);
  clock.now += 2.0;
  EXPECT_TRUE(Take(s, a, 1).empty());
}

TEST(SchedulerTest, ReleasedTasksAreQueuedAgainWithoutLosingAnAttempt) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.max_attempts = 1;  // a single lost attempt would fail the task
  Scheduler s(options);
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 64);
  const std::uint64_t b = s.RegisterWorker("b", 64);
  for (int i = 0; i < 3; ++i) {
    const std::vector<LeasedTask> held = Take(s, a, 2);
    ASSERT_EQ(held.size(), 2u);
    EXPECT_EQ(s.Release(b, {held[0].task_id}), 0);  // only the holder can give it back
    EXPECT_EQ(s.Release(a, {held[0].task_id, held[1].task_id, 12345}), 2);
    EXPECT_EQ(s.Get(id)->tasks_queued(), 2u);
    EXPECT_EQ(s.Get(id)->tasks_in_flight(), 0u);
  }
  EXPECT_EQ(s.counters().failed, 0);
  s.Submit(b, Evaluated(Take(s, b, 2)));
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
}

// A stopping worker holds one task running and one ready, with a long poll open for more. It
// gives the ready one back: that ends its own poll (with nothing), and the task goes to the next
// worker instead of back to the one that is stopping (a lease into a poll nobody reads any more
// would be lost until it ran out).
TEST(SchedulerTest, ReleasingEndsTheWorkersOwnLongPoll) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t stopping = s.RegisterWorker("stopping", 1);
  const std::vector<LeasedTask> held = Take(s, stopping, 3);
  ASSERT_EQ(held.size(), 2u);
  std::optional<StatusOr<std::vector<LeasedTask>>> poll;
  s.Lease(stopping, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { poll = std::move(r); });
  ASSERT_FALSE(poll.has_value());
  EXPECT_EQ(s.Release(stopping, {held[1].task_id}), 1);
  ASSERT_TRUE(poll.has_value());
  ASSERT_TRUE(poll->ok());
  EXPECT_TRUE((*poll)->empty());
  const std::vector<LeasedTask> next = Take(s, s.RegisterWorker("next", 1), 3);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].task_id, held[1].task_id);
  // An empty release only ends the wait.
  poll.reset();
  s.Lease(stopping, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { poll = std::move(r); });
  EXPECT_EQ(s.Release(stopping, {}), 0);
  ASSERT_TRUE(poll.has_value());
  EXPECT_TRUE((*poll)->empty());
}

// Issue 16: ero-worker asks for more as soon as a task ends and sends the result meanwhile, so
// its lease call often comes first and finds its hands full. Its result then answers that long
// poll at once; it used to wait for the next tick (up to 0.1 s, while the worker's threads ran
// out of work: one ero-worker of 2 threads was busy 25–29 % of the time, docs/performance.md).
TEST(SchedulerTest, AWorkersResultAnswersItsOwnLongPollThatFoundNoRoom) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  s.AddProject(Small(8, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 1);
  const std::vector<LeasedTask> held = Take(s, w, 8);
  ASSERT_EQ(held.size(), 3u);  // one thread and a prefetch of 2: no room left
  std::optional<StatusOr<std::vector<LeasedTask>>> poll;
  s.Lease(w, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { poll = std::move(r); });
  ASSERT_FALSE(poll.has_value()) << "no room: the call waits";
  // Another worker's result makes no room in w's hands: w's poll still waits.
  const std::uint64_t other = s.RegisterWorker("other", 1);
  const std::vector<LeasedTask> theirs = Take(s, other, 1);
  ASSERT_EQ(theirs.size(), 1u);
  EXPECT_EQ(s.Submit(other, Evaluated(theirs)).accepted, 1);
  EXPECT_FALSE(poll.has_value());
  // w's own result does, and the poll is answered then, with no tick.
  EXPECT_EQ(s.Submit(w, Evaluated({held[0]})).accepted, 1);
  ASSERT_TRUE(poll.has_value()) << "answered by the worker's own result";
  ASSERT_TRUE(poll->ok());
  ASSERT_EQ((*poll)->size(), 1u);
  for (const LeasedTask& t : held) EXPECT_NE((*poll)->front().task_id, t.task_id);
}

// Keeps the fitness of every individual of every generation.
class FitnessSink : public ProjectSink {
 public:
  explicit FitnessSink(std::vector<std::vector<double>>* out) : out_(out) {}
  Status OnGeneration(const GenerationRecord& record, bool, double) override {
    std::vector<double>& g = out_->emplace_back();
    for (const IndividualResult& r : record.results) g.push_back(r.fitness);
    return Status::Ok();
  }

 private:
  std::vector<std::vector<double>>* out_;
};

// Issue 16, goal 2: a generation's tasks are leased largest phenotype first, and the order
// changes no result: the same project run with and without it gives the same fitness to every
// individual of every generation.
// Issue 16, goal 3: an elite's results are carried over (Project::Tasks leaves it out); the
// generation's tasks still go longest predicted first, and the status counts the carried ones.
TEST(SchedulerTest, ElitesAreCarriedOverAndTheRestGoLongestFirst) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  ProjectOptions project = Small(16, 3);
  project.carry_elites = true;
  project.evolution.initial = InitialPopulation::kRandom;
  int generations = 0;
  const std::uint64_t id = s.AddProject(project, std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  EXPECT_EQ(s.Submit(w, Evaluated(Take(s, w, 64))).accepted, 16);
  const std::vector<LeasedTask> second = Take(s, w, 64);
  ASSERT_LT(second.size(), 16u) << "generation 1's elites are not leased";
  ASSERT_GT(second.size(), 1u);
  EXPECT_EQ(s.Get(id)->tasks_carried(), 16u - second.size());
  for (std::size_t i = 1; i < second.size(); ++i) {
    EXPECT_GE(PredictedCost(second[i - 1].genome(), 40), PredictedCost(second[i].genome(), 40))
        << "task " << i;
  }
  s.Submit(w, Evaluated(second));
  s.Submit(w, Evaluated(Take(s, w, 64)));  // the last generation
  const v1::ProjectStatus status = *s.Get(id);
  EXPECT_EQ(status.state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(status.tasks_finished() + status.tasks_carried(), 48u);
  EXPECT_EQ(status.tasks_generated(), status.tasks_finished());
  EXPECT_EQ(generations, 3);
}

// A generation of elites alone (a population of 2: the superchampion and its species'
// champion) has no task at all: it is finished at once, and the project runs to its end.
TEST(SchedulerTest, AGenerationOfElitesAloneIsFinishedAtOnce) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  ProjectOptions project = Small(2, 4);
  project.carry_elites = true;
  int generations = 0;
  const std::uint64_t id = s.AddProject(project, std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  EXPECT_EQ(s.Submit(w, Evaluated(Take(s, w, 8))).accepted, 2);
  const v1::ProjectStatus status = *s.Get(id);
  EXPECT_EQ(status.state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(status.tasks_generated(), 2u);
  EXPECT_EQ(status.tasks_carried(), 6u);
  EXPECT_EQ(generations, 4);
}

TEST(SchedulerTest, TasksGoLongestPredictedFirstAndTheOrderChangesNoResult) {
  ProjectOptions project = Small(16, 3);
  project.evolution.initial = InitialPopulation::kRandom;
  project.evaluation.base.seconds = 2.0;
  std::vector<std::vector<double>> fitness[2];
  std::vector<int> order[2];  // individuals in the order they were leased
  for (int longest = 0; longest < 2; ++longest) {
    FakeClock clock;
    Scheduler::Options options = Opts(clock);
    options.longest_first = longest == 1;
    Scheduler s(options);
    const std::uint64_t id =
        s.AddProject(project, std::make_unique<FitnessSink>(&fitness[longest]));
    const std::uint64_t w = s.RegisterWorker("w", 1);
    while (s.Get(id)->state() == v1::PROJECT_RUNNING) {
      double last_parts = 1e9;
      for (;;) {  // one generation, one task at a time
        const std::vector<LeasedTask> one = Take(s, w, 1);
        if (one.empty()) break;
        ASSERT_EQ(one.size(), 1u);
        order[longest].push_back(one[0].task.individual);
        const double parts = PredictedCost(one[0].genome(), 40);
        if (longest == 1) {
          EXPECT_LE(parts, last_parts) << "generation " << one[0].task.generation;
        }
        last_parts = parts;
        const bool last_of_generation = s.Get(id)->tasks_queued() == 0;
        s.Submit(w, Evaluated(one));
        if (last_of_generation) break;
      }
    }
    EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  }
  ASSERT_EQ(fitness[0].size(), 3u);
  EXPECT_EQ(fitness[0], fitness[1]);
  EXPECT_NE(order[0], order[1]) << "random creatures of different sizes, yet the same order";
}

// A one-thread worker that holds nothing asks for its thread and 2 ready: it runs the longest
// predicted task now, and holds the two shortest, so that the next-longest start at once on
// the next workers. Once it holds tasks, what it leases comes from the front again.
TEST(SchedulerTest, AWorkerHoldingNothingGetsItsReadyTasksFromTheBack) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  ProjectOptions project = Small(16, 1);
  project.evolution.initial = InitialPopulation::kRandom;
  int generations = 0;
  s.AddProject(project, std::make_unique<CountingSink>(&generations));
  std::vector<double> all;  // every task's predicted cost, from a worker that takes them one by one
  {
    FakeClock other_clock;
    Scheduler one(Opts(other_clock));
    one.AddProject(project, std::make_unique<CountingSink>(&generations));
    const std::uint64_t w = one.RegisterWorker("w", 64);
    for (const LeasedTask& t : Take(one, w, 64)) all.push_back(PredictedCost(t.genome(), 40));
  }
  ASSERT_EQ(all.size(), 16u);
  ASSERT_TRUE(std::is_sorted(all.rbegin(), all.rend())) << "a 64-thread worker: all from the front";
  ASSERT_LT(all.back(), all.front()) << "random creatures of different sizes";
  const std::uint64_t a = s.RegisterWorker("a", 1);
  const std::vector<LeasedTask> first = Take(s, a, 3);
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(PredictedCost(first[0].genome(), 40), all[0]);
  EXPECT_EQ(PredictedCost(first[1].genome(), 40), all[15]);
  EXPECT_EQ(PredictedCost(first[2].genome(), 40), all[14]);
  s.Submit(a, Evaluated({first[0]}));
  const std::vector<LeasedTask> next = Take(s, a, 1);  // holding two: from the front
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(PredictedCost(next[0].genome(), 40), all[1]);
}

// A worker's ready places are filled only while the tasks not yet leased leave each worker its
// share, by threads (Options::taper_prefetch): at a generation's end a task does not wait
// behind another on one worker while another's thread is idle. Who runs what changes no result.
TEST(SchedulerTest, ReadyPlacesAreFilledOnlyWhileEachWorkerHasItsShareOfWhatIsLeft) {
  std::vector<std::vector<double>> fitness[2];
  for (int taper = 0; taper < 2; ++taper) {
    FakeClock clock;
    Scheduler::Options options = Opts(clock);
    options.taper_prefetch = taper == 1;
    options.hand_over = false;  // (the tail's last task would go to an idle worker)
    Scheduler s(options);
    const std::uint64_t id =
        s.AddProject(Small(8, 2), std::make_unique<FitnessSink>(&fitness[taper]));
    const std::uint64_t a = s.RegisterWorker("a", 1);
    const std::uint64_t b = s.RegisterWorker("b", 1);
    const std::uint64_t c = s.RegisterWorker("c", 2);
    // 8 tasks for 4 threads: 2 each, so every worker fills its 2 ready places.
    const std::vector<LeasedTask> at_a = Take(s, a, 8);
    EXPECT_EQ(at_a.size(), 3u);
    // 5 left: a one-thread worker's share is 1 (5 x 1 / 4), so 1 ready place with the taper.
    const std::vector<LeasedTask> at_b = Take(s, b, 8);
    EXPECT_EQ(at_b.size(), taper ? 2u : 3u);
    // 3 left (2 without the taper): a two-thread worker's share of 3 is 1 (3 x 2 / 4).
    const std::vector<LeasedTask> at_c = Take(s, c, 8);
    EXPECT_EQ(at_c.size(), taper ? 3u : 2u);
    EXPECT_EQ(s.Get(id)->tasks_queued(), 0u);
    // Every worker's hands emptied, the next generation is all queued again: full places.
    s.Submit(a, Evaluated(at_a));
    s.Submit(b, Evaluated(at_b));
    s.Submit(c, Evaluated(at_c));
    std::vector<LeasedTask> rest = Take(s, a, 8);
    EXPECT_EQ(rest.size(), 3u);
    // a's first result in, 5 still queued: a one-thread worker's share is 1, so a, holding 2,
    // gets nothing more with the taper (1 without).
    s.Submit(a, Evaluated({rest[0]}));
    rest.erase(rest.begin());
    std::vector<LeasedTask> more = Take(s, a, 8);
    EXPECT_EQ(more.size(), taper ? 0u : 1u);
    for (const std::uint64_t w : {a, b, c}) {  // the generation to its end
      for (std::vector<LeasedTask> got = Take(s, w, 8); !got.empty(); got = Take(s, w, 8)) {
        s.Submit(w, Evaluated(got));
      }
    }
    s.Submit(a, Evaluated(rest));
    if (!more.empty()) s.Submit(a, Evaluated(more));
    EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  }
  ASSERT_EQ(fitness[0].size(), 2u);
  EXPECT_EQ(fitness[0], fitness[1]);
}

// The taper shares what is left among the live workers' threads: a worker silent past a lease's
// life (dead, its leases run out or about to) no longer counts, though it is not forgotten yet.
TEST(SchedulerTest, ASilentWorkersThreadsLeaveThePoolOnceItsLeasesWouldHaveRunOut) {
  for (const double silent : {5.0, 11.0}) {  // within, past the lease's 10 s
    FakeClock clock;
    Scheduler::Options options = Opts(clock);
    options.hand_over = false;
    Scheduler s(options);
    int generations = 0;
    s.AddProject(Small(8, 1), std::make_unique<CountingSink>(&generations));
    const std::uint64_t a = s.RegisterWorker("a", 1);
    s.RegisterWorker("dead", 7);
    clock.now += silent;
    ASSERT_TRUE(s.Heartbeat(a, {}).ok());
    s.Tick();
    ASSERT_EQ(s.Workers().size(), 2u) << "silent " << silent << " s: not forgotten yet";
    // 8 queued: a's share is 8 x 1 / 8 = 1 ready place while the silent one's 7 threads
    // count, its 2 ready places once they do not.
    EXPECT_EQ(Take(s, a, 8).size(), silent < 10.0 ? 2u : 3u) << "silent " << silent << " s";
  }
}

// When nothing is queued, a worker with an idle thread takes over the task leased last to the
// worker holding the most waiting behind its threads (Options::hand_over), which is told in the
// answer to its next results. A result from the first holder still counts if it comes first,
// and who runs what changes no result.
TEST(SchedulerTest, AnIdleWorkerTakesOverATaskWaitingOnAnother) {
  std::vector<std::vector<double>> fitness[2];
  for (int hand_over = 0; hand_over < 2; ++hand_over) {
    FakeClock clock;
    Scheduler::Options options = Opts(clock);
    options.hand_over = hand_over == 1;
    options.taper_prefetch = false;  // (so that one worker holds three)
    options.backups = false;
    Scheduler s(options);
    const std::uint64_t id =
        s.AddProject(Small(4, 2), std::make_unique<FitnessSink>(&fitness[hand_over]));
    const std::uint64_t a = s.RegisterWorker("a", 1);
    const std::uint64_t c = s.RegisterWorker("c", 1);
    const std::uint64_t b = s.RegisterWorker("b", 1);
    const std::vector<LeasedTask> at_a = Take(s, a, 8);  // one running, two waiting
    ASSERT_EQ(at_a.size(), 3u);
    const std::vector<LeasedTask> at_c = Take(s, c, 8);  // the last queued
    ASSERT_EQ(at_c.size(), 1u);
    const std::vector<LeasedTask> at_b = Take(s, b, 8);
    if (!hand_over) {
      EXPECT_TRUE(at_b.empty());
      s.Submit(a, Evaluated(at_a));
      s.Submit(c, Evaluated(at_c));
    } else {
      ASSERT_EQ(at_b.size(), 1u);
      EXPECT_EQ(at_b[0].task_id, at_a[2].task_id) << "the last leased to a";
      EXPECT_EQ(s.counters().handed_over, 1);
      EXPECT_TRUE(Take(s, b, 8).empty()) << "its one thread is busy now";
      const SubmitSummary first = s.Submit(a, Evaluated({at_a[0]}));
      EXPECT_EQ(first.handed_over, std::vector<std::uint64_t>{at_a[2].task_id});
      EXPECT_TRUE(s.Submit(a, Evaluated({at_a[1]})).handed_over.empty()) << "told once";
      // a started it before it heard: its result comes first and counts; b's is a twin.
      EXPECT_EQ(s.Submit(a, Evaluated({at_a[2]})).accepted, 1);
      EXPECT_EQ(s.Submit(b, Evaluated(at_b)).ignored, 1);
      s.Submit(c, Evaluated(at_c));
    }
    for (std::vector<LeasedTask> got = Take(s, a, 8); !got.empty(); got = Take(s, a, 8)) {
      s.Submit(a, Evaluated(got));
    }
    EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  }
  ASSERT_EQ(fitness[0].size(), 2u);
  EXPECT_EQ(fitness[0], fitness[1]);
}

Scheduler::Options HandOvers(FakeClock& clock) {
  Scheduler::Options options = Opts(clock);
  options.taper_prefetch = false;  // (so that one worker holds three)
  options.backups = false;
  return options;
}

// An idle worker's long poll held behind one without room is offered a hand-over too (here when
// the project is resumed; also at each tick).
TEST(SchedulerTest, AHandOverReachesAnIdleLongPollBehindOneWithoutRoom) {
  FakeClock clock;
  Scheduler s(HandOvers(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t c = s.RegisterWorker("c", 1);
  const std::vector<LeasedTask> at_c = Take(s, c, 8);  // one running, two waiting
  ASSERT_EQ(at_c.size(), 3u);
  ASSERT_EQ(Take(s, s.RegisterWorker("a", 1), 8).size(), 1u);  // the last queued
  ASSERT_TRUE(s.Pause(id).ok());
  std::optional<StatusOr<std::vector<LeasedTask>>> for_c, for_b;
  s.Lease(c, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { for_c = std::move(r); });
  const std::uint64_t b = s.RegisterWorker("b", 1);
  s.Lease(b, 1, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { for_b = std::move(r); });
  EXPECT_FALSE(for_b.has_value()) << "a paused project's tasks are not taken over";
  ASSERT_TRUE(s.Resume(id).ok());
  EXPECT_FALSE(for_c.has_value()) << "no room";
  ASSERT_TRUE(for_b.has_value() && for_b->ok());
  ASSERT_EQ((*for_b)->size(), 1u);
  EXPECT_EQ((*for_b)->front().task_id, at_c[2].task_id);
}

// A gone worker's tasks taken over before it heard were lost in its company: the one left on it
// is not charged an attempt when its lease runs out (with one attempt allowed, it would fail).
TEST(SchedulerTest, ATaskLeftOnAGoneWorkerAfterAHandOverIsLostInCompany) {
  FakeClock clock;
  Scheduler::Options options = HandOvers(clock);
  options.max_attempts = 1;
  Scheduler s(options);
  int generations = 0;
  s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t c = s.RegisterWorker("c", 1);
  ASSERT_EQ(Take(s, c, 8).size(), 2u);
  const std::uint64_t b = s.RegisterWorker("b", 1);
  const std::vector<LeasedTask> at_b = Take(s, b, 8);
  ASSERT_EQ(at_b.size(), 1u);  // c's waiting one; c is silent from now on
  clock.now += 6.0;
  ASSERT_TRUE(s.Heartbeat(b, {at_b[0].task_id}).ok());
  clock.now += 6.0;  // c's lease has run out, b's not
  s.Tick();
  EXPECT_EQ(s.counters().expired, 1);
  EXPECT_EQ(s.counters().suspects, 1);
  EXPECT_EQ(s.counters().failed, 0);
}

// A task taken over and then leased back to its first holder (given back by the other) is not
// one it is told to drop.
TEST(SchedulerTest, AWorkerIsNotToldOfAHandOverOfATaskLeasedBackToIt) {
  FakeClock clock;
  Scheduler s(HandOvers(clock));
  int generations = 0;
  s.AddProject(Small(3, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t a = s.RegisterWorker("a", 1);
  const std::vector<LeasedTask> at_a = Take(s, a, 8);
  ASSERT_EQ(at_a.size(), 3u);
  const std::uint64_t b = s.RegisterWorker("b", 1);
  ASSERT_EQ(Take(s, b, 8).size(), 1u);
  EXPECT_EQ(s.Release(b, {at_a[2].task_id}), 1);  // b stops: queued again
  const std::vector<LeasedTask> back = Take(s, a, 8);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].task_id, at_a[2].task_id);
  EXPECT_TRUE(s.Submit(a, Evaluated({at_a[0]})).handed_over.empty());
}

TEST(SchedulerTest, TaskIdsDifferFromOneStartToTheNext) {
  FakeClock clock;
  Scheduler one(Opts(clock)), two(Opts(clock));
  int generations = 0;
  one.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  two.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  const auto a = Take(one, one.RegisterWorker("w", 64), 1);
  const auto b = Take(two, two.RegisterWorker("w", 64), 1);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NE(a[0].task_id, b[0].task_id);  // a result meant for one is unknown to the other
  EXPECT_EQ(two.Submit(1, Evaluated(a)).ignored, 1);
}

TEST(SchedulerTest, ATaskLostMaxAttemptsTimesIsRecordedAsFailedAndTheProjectGoesOn) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.backups = false;
  options.max_attempts = 3;
  Scheduler s(options);
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(2, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> first = Take(s, w, 2);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(s.Submit(w, Evaluated({first[0]})).accepted, 1);
  // The second task kills its worker (w, then two more): its lease runs out each time.
  for (int attempt = 1; attempt <= 3; ++attempt) {
    if (attempt > 1) {
      const std::uint64_t next = s.RegisterWorker("next", 1);
      ASSERT_EQ(Take(s, next, 1).size(), 1u) << "attempt " << attempt;
    }
    clock.now += 11.0;
    s.Tick();
  }
  EXPECT_EQ(s.counters().failed, 1);
  EXPECT_EQ(s.counters().expired, 3);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(s.Get(id)->tasks_failed(), 1u);  // what `ero status` shows
  EXPECT_EQ(generations, 1);
}

// A streamed boundary: the generation's task table is let go when the next generation starts to
// be made, and its stats enter the history only once it is made. Meanwhile the status still
// counts the tasks it gave up (it showed none for those milliseconds).
TEST(SchedulerTest, TheTasksAGenerationGaveUpStayCountedWhileTheNextIsMade) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.backups = false;
  options.max_attempts = 1;
  Scheduler* scheduler = nullptr;
  std::uint64_t id = 0;
  std::vector<std::uint64_t> seen;  // tasks_failed as each child of generation 1 is queued
  options.on_child_queued = [&](int) { seen.push_back(scheduler->Get(id)->tasks_failed()); };
  Scheduler s(options);
  scheduler = &s;
  int generations = 0;
  id = s.AddProject(Small(2, 3), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> first = Take(s, w, 2);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(s.Submit(w, Evaluated({first[0]})).accepted, 1);
  clock.now += 11.0;  // the second's lease runs out: given up, and the generation is complete
  s.Tick();
  EXPECT_EQ(s.counters().failed, 1);
  ASSERT_EQ(seen.size(), 2u) << "generation 1 was streamed";
  EXPECT_EQ(seen, (std::vector<std::uint64_t>{1, 1}));
  EXPECT_EQ(s.Get(id)->tasks_failed(), 1u);  // and once its stats are in the history
}

// Issue 12: one worker that leases and lets its leases run out, again and again, condemns no
// task (its losses count once), and it holds no more than its threads and a small prefetch.
TEST(SchedulerTest, OneWorkerCannotFailAProjectByLettingItsLeasesRunOut) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.max_attempts = 3;
  Scheduler s(options);
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(8, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t rogue = s.RegisterWorker("rogue", 1);
  for (int round = 0; round < 10; ++round) {
    // One thread and a prefetch of 2; after the first round, what it lost together goes to it
    // only alone.
    EXPECT_EQ(Take(s, rogue, 256).size(), round == 0 ? 3u : 1u) << "round " << round;
    clock.now += 11.0;
    s.Tick();
    ASSERT_TRUE(s.Heartbeat(rogue, {}).ok());  // it stays registered
  }
  EXPECT_EQ(s.counters().failed, 0);
  EXPECT_EQ(s.Get(id)->tasks_failed(), 0u);
  // An honest worker still evaluates every individual.
  const std::uint64_t honest = s.RegisterWorker("honest", 8);
  while (s.Get(id)->state() == v1::PROJECT_RUNNING) {
    const std::vector<LeasedTask> tasks = Take(s, honest, 8);
    ASSERT_FALSE(tasks.empty());
    s.Submit(honest, Evaluated(tasks));
  }
  EXPECT_EQ(generations, 1);
  EXPECT_EQ(s.Get(id)->tasks_failed(), 0u);
}

// Issue 12: a result counts only from a worker that was leased the task, and only when an
// evaluation could give it; refusals say why.
TEST(SchedulerTest, ResultsFromOtherWorkersOrThatNoEvaluationGivesAreRefused) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 2), std::make_unique<CountingSink>(&generations));
  const std::uint64_t holder = s.RegisterWorker("holder", 4);
  const std::uint64_t other = s.RegisterWorker("other", 4);
  const std::vector<LeasedTask> tasks = Take(s, holder, 2);
  ASSERT_EQ(tasks.size(), 2u);
  // Another worker, or one never registered, cannot answer for the holder's task.
  for (const std::uint64_t forger : {other, std::uint64_t{12345}}) {
    const SubmitSummary forged = s.Submit(forger, Evaluated({tasks[0]}));
    EXPECT_EQ(forged.refused, 1);
    ASSERT_EQ(forged.refusals.size(), 1u);
    EXPECT_THAT(forged.refusals[0], HasSubstr("never leased to worker"));
  }
  EXPECT_EQ(s.Get(id)->tasks_finished(), 0u);
  // The holder's impossible results are refused, each naming its field.
  auto with = [&](auto change) {
    std::vector<TaskOutcome> out = Evaluated({tasks[1]});
    change(out[0]);
    return s.Submit(holder, out);
  };
  const std::vector<std::pair<std::function<void(TaskOutcome&)>, std::string>> lies = {
      {[](TaskOutcome& o) { o.result.fitness = 1e308; }, "fitness"},
      {[](TaskOutcome& o) { o.result.parts = -100; }, "parts"},
      {[](TaskOutcome& o) { o.result.parts += 1; }, "parts: the genome makes"},
      {[](TaskOutcome& o) { o.result.volume *= 1.5; }, "volume: the genome's parts make"},
      {[](TaskOutcome& o) { o.result.volume = std::nan(""); }, "volume"},
      {[](TaskOutcome& o) { o.wall_seconds = 1e308; }, "wall_seconds"},
      {[](TaskOutcome& o) { o.result.steps = 1000000; }, "steps"},
      {[](TaskOutcome& o) { o.result.final_centre.x() = std::nan(""); }, "final_centre"},
  };
  for (const auto& [lie, field] : lies) {
    const std::vector<LeasedTask> again = Take(s, holder, 1);  // the refused task, queued again
    const SubmitSummary summary = with(lie);
    EXPECT_EQ(summary.refused, 1) << field;
    ASSERT_EQ(summary.refusals.size(), 1u) << field;
    EXPECT_THAT(summary.refusals[0], HasSubstr(field));
  }
  EXPECT_EQ(s.Get(id)->tasks_finished(), 0u);
  EXPECT_EQ(s.counters().refused, 10);
  // The truth is taken.
  EXPECT_EQ(s.Submit(holder, Evaluated({tasks[0]})).accepted, 1);
}

TEST(SchedulerTest, LeasesHeldPastTheTaskTimeoutAreTakenBackDespiteHeartbeats) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.backups = false;
  options.task_timeout = 30.0;
  Scheduler s(options);
  int generations = 0;
  s.AddProject(Small(1, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> hung = Take(s, w, 1);
  ASSERT_EQ(hung.size(), 1u);
  for (int i = 0; i < 3; ++i) {
    clock.now += 8.0;
    ASSERT_TRUE(s.Heartbeat(w, {hung[0].task_id}).ok());
    s.Tick();
  }
  EXPECT_EQ(s.counters().expired, 0);  // 24 s: heartbeats keep it
  clock.now += 8.0;
  ASSERT_TRUE(s.Heartbeat(w, {hung[0].task_id}).ok());
  s.Tick();
  EXPECT_EQ(s.counters().expired, 1);  // 32 s: taken back
  EXPECT_EQ(Take(s, w, 1).size(), 1u);
}

// Keeps each generation's record and the last checkpoint's state.
class RecordingSink : public ProjectSink {
 public:
  struct Log {
    std::vector<std::pair<int, std::string>> generations;  // generation, its best genome's
    std::optional<ProjectState> state;
    ProjectProgress progress;
  };
  explicit RecordingSink(Log* log) : log_(log) {}
  Status OnGeneration(const GenerationRecord& record, bool, double) override {
    log_->generations.emplace_back(
        record.generation, fmt::format("{:.17g} {}", record.best_fitness,
                                       record.population[record.best].id));
    return Status::Ok();
  }
  Status OnCheckpoint(const Project& project, const ProjectProgress& progress) override {
    log_->state = project.State();
    log_->progress = progress;
    return Status::Ok();
  }

 private:
  Log* log_;
};

void RunToEnd(Scheduler& s, std::uint64_t worker, std::uint64_t project, int generations) {
  for (int g = 0; g < generations && s.Get(project)->state() == v1::PROJECT_RUNNING; ++g) {
    s.Submit(worker, Evaluated(Take(s, worker, 1000)));
  }
}

TEST(SchedulerTest, ARestoredProjectGoesOnAsTheOriginalWould) {
  ProjectOptions options = Small(8, 6);
  options.evolution.initial = InitialPopulation::kRandom;
  options.search.novelty = true;
  FakeClock clock;
  RecordingSink::Log whole;
  Scheduler original(Opts(clock));
  const std::uint64_t w = original.RegisterWorker("w", 64);
  const std::uint64_t id = original.AddProject(options, std::make_unique<RecordingSink>(&whole));
  RunToEnd(original, w, id, 6);
  ASSERT_EQ(whole.generations.size(), 6u);

  // The same project stopped after three generations, and taken back from its checkpoint.
  RecordingSink::Log first;
  Scheduler before(Opts(clock));
  const std::uint64_t w1 = before.RegisterWorker("w", 64);
  const std::uint64_t id1 = before.AddProject(options, std::make_unique<RecordingSink>(&first));
  RunToEnd(before, w1, id1, 3);
  ASSERT_TRUE(first.state.has_value());
  EXPECT_EQ(first.state->evolution.generation, 3);
  RecordingSink::Log rest;
  Scheduler after(Opts(clock));
  RestoredProject restored;
  restored.id = 7;
  restored.options = options;
  restored.state = first.state;
  restored.progress = first.progress;
  restored.sink = std::make_unique<RecordingSink>(&rest);
  after.Restore(std::move(restored));
  EXPECT_EQ(after.Get(7)->generation(), 3u);
  EXPECT_EQ(after.Get(7)->tasks_finished(), 24u);
  const std::uint64_t w2 = after.RegisterWorker("w", 64);
  RunToEnd(after, w2, 7, 3);
  EXPECT_EQ(after.Get(7)->state(), v1::PROJECT_FINISHED);
  std::vector<std::pair<int, std::string>> joined = first.generations;
  joined.insert(joined.end(), rest.generations.begin(), rest.generations.end());
  EXPECT_EQ(joined, whole.generations);
  EXPECT_EQ(after.Statistics(7)->generations_size(), 6);
  // New projects are numbered after the restored one.
  int generations = 0;
  EXPECT_EQ(after.AddProject(Small(), std::make_unique<CountingSink>(&generations)), 8u);
}

// A project restored from the checkpoint between two generations does not evaluate again the
// elites of the generation it resumes: every count is the uninterrupted run's.
TEST(SchedulerTest, ARestoredProjectDoesNotEvaluateItsElitesAgain) {
  ProjectOptions options = Small(8, 5);
  options.evolution.initial = InitialPopulation::kRandom;
  options.carry_elites = true;
  FakeClock clock;
  auto counts = [](const v1::ProjectStatus& p) {
    return std::vector<std::uint64_t>{p.tasks_generated(), p.tasks_finished(), p.tasks_carried()};
  };
  RecordingSink::Log whole;
  Scheduler original(Opts(clock));
  const std::uint64_t w = original.RegisterWorker("w", 64);
  const std::uint64_t id = original.AddProject(options, std::make_unique<RecordingSink>(&whole));
  RunToEnd(original, w, id, 5);
  ASSERT_EQ(original.Get(id)->state(), v1::PROJECT_FINISHED);
  ASSERT_GT(original.Get(id)->tasks_carried(), 0u);

  RecordingSink::Log first;
  Scheduler before(Opts(clock));
  const std::uint64_t w1 = before.RegisterWorker("w", 64);
  const std::uint64_t id1 = before.AddProject(options, std::make_unique<RecordingSink>(&first));
  RunToEnd(before, w1, id1, 2);
  ASSERT_TRUE(first.state.has_value());
  ASSERT_FALSE(first.state->carried.empty()) << "generation 2 has elites";
  RecordingSink::Log rest;
  Scheduler after(Opts(clock));
  RestoredProject restored;
  restored.id = id;
  restored.options = options;
  restored.state = first.state;
  restored.progress = first.progress;
  restored.sink = std::make_unique<RecordingSink>(&rest);
  after.Restore(std::move(restored));
  EXPECT_EQ(counts(*after.Get(id)), counts(*before.Get(id1)));
  RunToEnd(after, after.RegisterWorker("w", 64), id, 3);
  EXPECT_EQ(after.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(counts(*after.Get(id)), counts(*original.Get(id)));
  std::vector<std::pair<int, std::string>> joined = first.generations;
  joined.insert(joined.end(), rest.generations.begin(), rest.generations.end());
  EXPECT_EQ(joined, whole.generations);
}

TEST(SchedulerTest, OneWorkerThreadAlternatesBetweenProjects) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t p1 = s.AddProject(Small(6, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t p2 = s.AddProject(Small(6, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  std::vector<std::uint64_t> served;
  for (int i = 0; i < 6; ++i) {
    const std::vector<LeasedTask> one = Take(s, w, 1);
    ASSERT_EQ(one.size(), 1u);
    served.push_back(one[0].project_id);
    s.Submit(w, Evaluated(one));  // nothing in flight at the next lease
  }
  EXPECT_EQ(served, (std::vector<std::uint64_t>{p1, p2, p1, p2, p1, p2}));
}

TEST(SchedulerTest, ABrokenProjectIsListedAsFailedWithItsError) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  s.AddBroken(4, "lost", "state database damaged: file is not a database", 0.0);
  const v1::ProjectStatus status = *s.Get(4);
  EXPECT_EQ(status.state(), v1::PROJECT_FAILED);
  EXPECT_THAT(status.error(), HasSubstr("damaged"));
  EXPECT_FALSE(s.Pause(4).ok());
  EXPECT_TRUE(s.Remove(4).ok());
  EXPECT_FALSE(s.Get(4).ok());
}

// Replay tasks (replay_jobs.h): first in line, not part of any generation, leased, kept and
// lost like evaluation tasks, and ended when their project or the scheduler goes.
TEST(SchedulerTest, ReplayTasksGoFirstAndReturnTheirRecording) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 2), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const Genome genome = Flapper();
  const EvaluationSeed seed(11, 12);
  auto ignore = [](StatusOr<v1::Replay>) {};
  // What cannot be replayed is named, and nothing is queued.
  EXPECT_EQ(s.RequestReplay(99, genome, 0, seed, 2, ignore).code(), StatusCode::kNotFound);
  EXPECT_THAT(std::string(s.RequestReplay(id, genome, 1, seed, 2, ignore).message()),
              HasSubstr("environment: project 1 has 1"));
  EXPECT_THAT(std::string(s.RequestReplay(id, genome, 0, seed, 0, ignore).message()),
              HasSubstr("steps per frame"));

  // A long poll waiting for work gets the replay task at once.
  std::optional<StatusOr<std::vector<LeasedTask>>> waited;
  Take(s, w, 4);  // the generation's tasks, so that nothing else is queued
  s.Lease(w, 2, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { waited = std::move(r); });
  ASSERT_FALSE(waited.has_value());
  std::optional<StatusOr<v1::Replay>> got;
  ASSERT_TRUE(s.RequestReplay(id, genome, 0, seed, 3, [&](StatusOr<v1::Replay> r) {
                 got = std::move(r);
               }).ok());
  ASSERT_TRUE(waited.has_value() && waited->ok());
  ASSERT_EQ((*waited)->size(), 1u);
  const LeasedTask task = (**waited)[0];
  EXPECT_EQ(task.replay_steps_per_frame, 3);
  EXPECT_EQ(task.project_id, id);
  EXPECT_EQ(task.task.seed.physics, TaskSeed(seed, 0).physics);
  EXPECT_EQ(task.task.seed.learning, TaskSeed(seed, 0).learning);
  // Heartbeats keep it; its holder counts it in flight.
  EXPECT_TRUE(s.Heartbeat(w, {task.task_id})->empty());
  EXPECT_EQ(s.Workers()[0].tasks_in_flight(), 5u);
  clock.now += 8.0;
  EXPECT_TRUE(s.Heartbeat(w, {task.task_id})->empty());
  clock.now += 8.0;
  s.Tick();  // 16 s after the lease, 8 after the last heartbeat: still held
  EXPECT_FALSE(got.has_value());

  TaskOutcome outcome{task.task_id, {}, 0.0, nullptr};
  outcome.replay = std::make_shared<const v1::Replay>(
      RecordTest(task.genome(), *task.options, task.task.seed, task.replay_steps_per_frame, "", &outcome.result));
  const long leased = s.counters().leased;
  EXPECT_EQ(s.Submit(w, {outcome}).accepted, 1);
  ASSERT_TRUE(got.has_value() && got->ok()) << got->status().message();
  EXPECT_EQ((*got)->steps_per_frame(), 3);
  EXPECT_EQ((*got)->result().fitness(), outcome.replay->result().fitness());
  // It was no task of the generation: nothing of the project changed.
  EXPECT_EQ(s.counters().leased, leased);
  EXPECT_EQ(s.Get(id)->tasks_finished(), 0u);
  EXPECT_EQ(s.Submit(w, {outcome}).ignored, 1);  // a second result is a late one
}

TEST(SchedulerTest, ReplayTasksAreLostAndGivenUpLikeOthersAndEndWithTheirProject) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.max_attempts = 2;
  Scheduler s(options);
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 2), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  std::vector<StatusOr<v1::Replay>> got;
  auto keep = [&](StatusOr<v1::Replay> r) { got.push_back(std::move(r)); };
  ASSERT_TRUE(s.RequestReplay(id, Flapper(), 0, EvaluationSeed(1, 2), 2, keep).ok());
  // A lease that runs out: queued again, first in line.
  std::vector<LeasedTask> first = Take(s, w, 1);
  ASSERT_EQ(first.size(), 1u);
  ASSERT_GT(first[0].replay_steps_per_frame, 0);
  clock.now += 11.0;
  s.Tick();
  EXPECT_TRUE(got.empty());
  // Given back by a stopping worker: first in line again, no attempt lost.
  std::vector<LeasedTask> second = Take(s, w, 1);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].task_id, first[0].task_id);
  EXPECT_EQ(s.Release(w, {second[0].task_id}), 1);
  // A result without a recording (a worker older than replays) is the second lost attempt.
  std::vector<LeasedTask> third = Take(s, w, 1);
  ASSERT_EQ(third.size(), 1u);
  EXPECT_EQ(third[0].task_id, first[0].task_id);
  EXPECT_EQ(s.Submit(w, Evaluated(third)).ignored, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_THAT(std::string(got[0].status().message()), HasSubstr("without a recording"));
  EXPECT_THAT(std::string(got[0].status().message()), HasSubstr("after 2 attempts"));
  // The generation's tasks were not touched.
  EXPECT_EQ(Take(s, w, 8).size(), 4u);

  // Removing the project ends its replays; stopping the scheduler ends every one.
  ASSERT_TRUE(s.RequestReplay(id, Flapper(), 0, EvaluationSeed(1, 2), 2, keep).ok());
  ASSERT_TRUE(s.Remove(id).ok());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_THAT(std::string(got[1].status().message()), HasSubstr("project 1 was removed"));
  const std::uint64_t other = s.AddProject(Small(4, 2), std::make_unique<CountingSink>(&generations));
  ASSERT_TRUE(s.RequestReplay(other, Flapper(), 0, EvaluationSeed(1, 2), 2, keep).ok());
  s.Shutdown();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[2].status().code(), StatusCode::kUnavailable);
  EXPECT_EQ(s.RequestReplay(other, Flapper(), 0, EvaluationSeed(1, 2), 2, keep).code(),
            StatusCode::kUnavailable);
}

// Issue 12's untrusted pools: with verify, every task is taken only when two different workers
// returned the same result; a plausible lie is caught by the disagreement and outvoted, and the
// run is the one honest workers give.
TEST(SchedulerTest, VerifiedTasksNeedTwoWorkersThatAgreeAndALiarIsOutvoted) {
  auto run = [](bool verify, bool liar, long* disagreements, std::vector<std::string>* said) {
    FakeClock clock;
    Scheduler::Options options = Opts(clock);
    options.verify = verify;
    Scheduler s(options);
    int generations = 0;
    const std::uint64_t id = s.AddProject(Small(6, 2), std::make_unique<CountingSink>(&generations));
    std::vector<std::uint64_t> workers = {s.RegisterWorker("a", 1), s.RegisterWorker("b", 1)};
    if (liar) workers.push_back(s.RegisterWorker("liar", 1));
    for (int round = 0; round < 1000 && s.Get(id)->state() == v1::PROJECT_RUNNING; ++round) {
      for (const std::uint64_t w : workers) {
        std::vector<LeasedTask> tasks = Take(s, w, 1);
        std::vector<TaskOutcome> results = Evaluated(tasks);
        for (TaskOutcome& r : results) {
          if (liar && w == workers.back()) r.result.fitness += 0.25;  // plausible, and false
        }
        const SubmitSummary summary = s.Submit(w, results);
        if (said) said->insert(said->end(), summary.disagreements.begin(), summary.disagreements.end());
      }
    }
    EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
    if (disagreements) *disagreements = s.counters().disagreements;
    std::vector<double> best;
    const StatusOr<v1::ProjectStatistics> statistics = s.Statistics(id);
    EXPECT_TRUE(statistics.ok());
    for (const v1::GenerationStats& g : statistics->generations()) {
      best.push_back(g.best_fitness());
      best.push_back(g.mean_fitness());
    }
    return best;
  };
  const std::vector<double> honest = run(false, false, nullptr, nullptr);
  long disagreements = -1;
  EXPECT_EQ(run(true, false, &disagreements, nullptr), honest);
  EXPECT_EQ(disagreements, 0);
  std::vector<std::string> said;
  EXPECT_EQ(run(true, true, &disagreements, &said), honest);
  EXPECT_GT(disagreements, 0);
  ASSERT_FALSE(said.empty());
  EXPECT_THAT(said[0], HasSubstr("returned different results"));
  EXPECT_THAT(said[0], HasSubstr("faulty or hostile"));
}

// Issue 12: a generation that cannot be saved (a full disk) pauses the server's project with
// the reason; once there is room, Resume saves it (only what was not saved: a checkpoint that
// failed after the rows were written does not write them twice) and the run ends as it would
// have without the fault. The rows and the checkpoint are written after the next generation is
// queued (but for the last generation's), the rows first.
class FlakySink : public ProjectSink {
 public:
  FlakySink(int fail_rows_at, int fail_checkpoint_at, std::map<int, int>* rows)
      : fail_rows_at_(fail_rows_at), fail_checkpoint_at_(fail_checkpoint_at), rows_(rows) {}
  Status OnGeneration(const GenerationRecord& record, bool, double) override {
    if (record.generation == fail_rows_at_ && !failed_rows_) {
      failed_rows_ = true;
      return DataLossError("generations.csv: writing failed (is the disk full?)");
    }
    ++(*rows_)[record.generation];
    return Status::Ok();
  }
  StatusOr<CheckpointWrite> PrepareCheckpoint(const Project& project,
                                              const ProjectProgress&) override {
    const int generation =
        project.finished() ? project.options().generations - 1 : project.generation() - 1;
    return CheckpointWrite([this, generation]() -> Status {
      EXPECT_EQ(rows_->count(generation), 1u) << "the rows are written before the checkpoint";
      if (generation == fail_checkpoint_at_ && !failed_checkpoint_) {
        failed_checkpoint_ = true;
        return DataLossError("state/1.db: database or disk is full");
      }
      return Status::Ok();
    });
  }

 private:
  int fail_rows_at_, fail_checkpoint_at_;
  std::map<int, int>* rows_;
  bool failed_rows_ = false, failed_checkpoint_ = false;
};

TEST(SchedulerTest, AGenerationThatCannotBeSavedPausesTheProjectAndResumeSavesIt) {
  auto run = [](int fail_rows_at, int fail_checkpoint_at, std::map<int, int>* rows,
                std::vector<std::string>* errors) {
    FakeClock clock;
    Scheduler::Options options = Opts(clock);
    options.pause_on_save_error = true;
    Scheduler s(options);
    const std::uint64_t id =
        s.AddProject(Small(6, 4), std::make_unique<FlakySink>(fail_rows_at, fail_checkpoint_at, rows));
    const std::uint64_t w = s.RegisterWorker("w", 8);
    for (int round = 0; round < 100 && s.Get(id)->state() != v1::PROJECT_FINISHED; ++round) {
      if (s.Get(id)->state() == v1::PROJECT_PAUSED) {
        errors->push_back(s.Get(id)->error());
        EXPECT_TRUE(Take(s, w, 8).empty()) << "a paused project leases nothing";
        const StatusOr<v1::ProjectStatus> resumed = s.Resume(id);
        EXPECT_TRUE(resumed.ok());
        continue;
      }
      s.Submit(w, Evaluated(Take(s, w, 8)));
    }
    EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
    EXPECT_EQ(s.Get(id)->error(), "");
    std::vector<double> stats;
    const StatusOr<v1::ProjectStatistics> statistics = s.Statistics(id);
    for (const v1::GenerationStats& g : statistics->generations()) {
      stats.push_back(g.generation());
      stats.push_back(g.best_fitness());
      stats.push_back(g.mean_fitness());
    }
    return stats;
  };
  std::map<int, int> rows;
  std::vector<std::string> errors;
  const std::vector<double> undisturbed = run(-1, -1, &rows, &errors);
  EXPECT_TRUE(errors.empty());
  // The rows of generation 1 cannot be written once.
  rows.clear();
  EXPECT_EQ(run(1, -1, &rows, &errors), undisturbed);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_THAT(errors[0], HasSubstr("generation 1 could not be saved: generations.csv"));
  EXPECT_THAT(errors[0], HasSubstr("`ero resume` saves it"));
  EXPECT_EQ(rows, (std::map<int, int>{{0, 1}, {1, 1}, {2, 1}, {3, 1}}));
  // Generation 2's checkpoint cannot be written once: its rows are written once all the same.
  rows.clear();
  errors.clear();
  EXPECT_EQ(run(-1, 2, &rows, &errors), undisturbed);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_THAT(errors[0], HasSubstr("generation 2 could not be saved: state/1.db: database"));
  EXPECT_EQ(rows, (std::map<int, int>{{0, 1}, {1, 1}, {2, 1}, {3, 1}}));
  // The last generation's rows, written before the project finishes, cannot be written once.
  rows.clear();
  errors.clear();
  EXPECT_EQ(run(3, -1, &rows, &errors), undisturbed);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_THAT(errors[0], HasSubstr("generation 3 could not be saved: generations.csv"));
  EXPECT_EQ(rows, (std::map<int, int>{{0, 1}, {1, 1}, {2, 1}, {3, 1}}));
}

// Issue 16, goal 3: a sink that makes its checkpoint when the generation is done and writes it
// when the scheduler says (PrepareCheckpoint), with `write` standing in for the disk.
class WritingSink : public ProjectSink {
 public:
  struct Log {
    std::mutex mutex;
    std::vector<std::pair<int, std::string>> generations;  // as RecordingSink's
    std::vector<int> written;                               // checkpoints written, in order
  };
  // `rows` stands in for the rows' writing.
  WritingSink(Log* log, std::function<Status(int)> write,
              std::function<void(int)> rows = [](int) {})
      : log_(log), write_(std::move(write)), rows_(std::move(rows)) {}
  Status OnGeneration(const GenerationRecord& record, bool, double) override {
    rows_(record.generation);
    std::lock_guard lock(log_->mutex);
    log_->generations.emplace_back(
        record.generation, fmt::format("{:.17g} {}", record.best_fitness,
                                       record.population[record.best].id));
    return Status::Ok();
  }
  StatusOr<CheckpointWrite> PrepareCheckpoint(const Project& project,
                                              const ProjectProgress&) override {
    EXPECT_FALSE(project.speciation_pending()) << "the checkpoint is of a speciated generation";
    const int generation =
        project.finished() ? project.options().generations - 1 : project.generation() - 1;
    return CheckpointWrite([this, generation]() -> Status {
      ERO_RETURN_IF_ERROR(write_(generation));
      std::lock_guard lock(log_->mutex);
      log_->written.push_back(generation);
      return Status::Ok();
    });
  }

 private:
  Log* log_;
  std::function<Status(int)> write_;
  std::function<void(int)> rows_;
};

std::vector<std::pair<int, std::string>> UndisturbedRun(int population, int generations,
                                                        bool streamed = true) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.stream_generations = streamed;
  Scheduler s(options);
  RecordingSink::Log log;
  const std::uint64_t id =
      s.AddProject(Small(population, generations), std::make_unique<RecordingSink>(&log));
  RunToEnd(s, s.RegisterWorker("w", 8), id, generations);
  return log.generations;
}

// Holds the thread that calls Hold() (a sink's writing) until WhileWriting has run `meanwhile`.
struct WritingHold {
  std::promise<void> holding, release;
  std::shared_future<void> released = release.get_future().share();
  void Hold() {
    holding.set_value();
    released.wait();
  }
};

// Runs `finish` (a Submit whose checkpoint's writing blocks in `hold`) on a thread, waits until
// the writing is held, runs `meanwhile`, then lets the writing end and joins.
void WhileWriting(std::function<void()> finish, WritingHold& hold,
                  const std::function<void()>& meanwhile) {
  std::thread finisher(std::move(finish));
  if (hold.holding.get_future().wait_for(std::chrono::seconds(60)) == std::future_status::ready) {
    meanwhile();
  } else {
    ADD_FAILURE() << "the checkpoint was not written after the generation's last result";
  }
  hold.release.set_value();
  finisher.join();
}

TEST(SchedulerTest, ACheckpointIsWrittenWhileTheNextGenerationIsEvaluated) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  WritingHold hold;
  WritingSink::Log log;
  const std::uint64_t id = s.AddProject(
      Small(6, 3), std::make_unique<WritingSink>(&log, [&](int generation) {
        if (generation == 0) hold.Hold();
        return Status::Ok();
      }));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  const std::vector<LeasedTask> first = Take(s, w, 8);
  ASSERT_EQ(first.size(), 6u);
  // The last result of generation 0 finishes it; its checkpoint's writing then holds that thread.
  WhileWriting([&] { s.Submit(w, Evaluated(first)); }, hold, [&] {
    // Meanwhile generation 1 is queued, goes out and its results are taken...
    const std::vector<LeasedTask> next = Take(s, w, 8);
    EXPECT_EQ(next.size(), 6u);
    EXPECT_TRUE(!next.empty() && next.front().task.generation == 1);
    EXPECT_EQ(s.Submit(w, Evaluated(next)).accepted, 6);
    // ...but it is not finished before generation 0's checkpoint is written.
    EXPECT_EQ(s.Get(id)->generation(), 1u);
    EXPECT_TRUE(Take(s, w, 8).empty());
    std::lock_guard lock(log.mutex);
    EXPECT_TRUE(log.written.empty());
    EXPECT_EQ(log.generations.size(), 1u);
  });
  // The writing thread finished generation 1 as well, and wrote its checkpoint.
  EXPECT_EQ(s.Get(id)->generation(), 2u);
  EXPECT_EQ(log.written, (std::vector<int>{0, 1}));
  RunToEnd(s, w, id, 1);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(log.written, (std::vector<int>{0, 1, 2}));
  // The run is the one whose checkpoints are written before the next generation goes out.
  EXPECT_EQ(log.generations, UndisturbedRun(6, 3));
}

// The generation's rows are written with its checkpoint, first, while the next generation is
// evaluated: the workers do not wait for the results folder either.
TEST(SchedulerTest, AGenerationsRowsAreWrittenWhileTheNextGenerationIsEvaluated) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  WritingHold hold;
  WritingSink::Log log;
  const std::uint64_t id = s.AddProject(
      Small(6, 3),
      std::make_unique<WritingSink>(
          &log,
          [&](int generation) {
            std::lock_guard lock(log.mutex);
            EXPECT_EQ(log.generations.size(), static_cast<std::size_t>(generation) + 1)
                << "the rows before the checkpoint";
            return Status::Ok();
          },
          [&](int generation) {
            if (generation == 0) hold.Hold();
          }));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  const std::vector<LeasedTask> first = Take(s, w, 8);
  ASSERT_EQ(first.size(), 6u);
  WhileWriting([&] { s.Submit(w, Evaluated(first)); }, hold, [&] {
    // Generation 0's rows are being written: generation 1 is out already.
    const std::vector<LeasedTask> next = Take(s, w, 8);
    ASSERT_EQ(next.size(), 6u);
    EXPECT_EQ(next.front().task.generation, 1);
    EXPECT_EQ(s.Submit(w, Evaluated(next)).accepted, 6);
    EXPECT_EQ(s.Get(id)->generation(), 1u);
    std::lock_guard lock(log.mutex);
    EXPECT_TRUE(log.generations.empty());
    EXPECT_TRUE(log.written.empty());
  });
  EXPECT_EQ(s.Get(id)->generation(), 2u);
  EXPECT_EQ(log.written, (std::vector<int>{0, 1}));
  RunToEnd(s, w, id, 1);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(log.written, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(log.generations, UndisturbedRun(6, 3));
}

// Issue 16: the next generation is split into species while it is evaluated, between the rows
// and the checkpoint of the generation before (only the generation after reads its species).
TEST(SchedulerTest, TheNextGenerationGoesOutBeforeItIsSplitIntoSpecies) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  WritingHold hold;
  WritingSink::Log log;
  const std::uint64_t id = s.AddProject(
      Small(6, 3), std::make_unique<WritingSink>(&log, [](int) { return Status::Ok(); },
                                                 [&](int generation) {
                                                   if (generation == 0) hold.Hold();
                                                 }));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  ASSERT_TRUE(s.Compatibility(id, 100, nullptr).ok());
  const std::vector<LeasedTask> first = Take(s, w, 8);
  ASSERT_EQ(first.size(), 6u);
  WhileWriting([&] { s.Submit(w, Evaluated(first)); }, hold, [&] {
    // Generation 1 is out, its species not yet assigned: the compatibility map waits for them.
    const std::vector<LeasedTask> next = Take(s, w, 8);
    ASSERT_EQ(next.size(), 6u);
    EXPECT_EQ(next.front().task.generation, 1);
    const StatusOr<CompatibilityMap> map = s.Compatibility(id, 100, nullptr);
    EXPECT_EQ(map.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_THAT(map.status().message(), HasSubstr("ask again"));
    EXPECT_EQ(s.Submit(w, Evaluated(next)).accepted, 6);
  });
  EXPECT_EQ(s.Get(id)->generation(), 2u);
  int generation = -1;
  EXPECT_TRUE(s.Compatibility(id, 100, &generation).ok());
  EXPECT_EQ(generation, 2);
  RunToEnd(s, w, id, 1);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(log.written, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(log.generations, UndisturbedRun(6, 3));
}

// Issue 16, goal 2: the next generation goes out child by child while the reproduction makes
// it. When generation 1's fourth child is queued, a second worker leases what there is — those
// four, while generation 0 is still being finished — and returns their results, which count
// once generation 1 is made. The run is the same as without streaming.
TEST(SchedulerTest, TheNextGenerationGoesOutChildByChildWhileItIsMade) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  Scheduler* scheduler = nullptr;
  std::uint64_t id = 0;
  std::uint64_t second = 0;
  int early = -1;  // generation 1's tasks the second worker evaluated while it was made
  options.on_child_queued = [&](int individual) {
    if (individual != 3 || early >= 0) return;
    Scheduler& s = *scheduler;
    const std::vector<LeasedTask> got = Take(s, second, 8);
    early = static_cast<int>(got.size());
    for (const LeasedTask& t : got) {
      EXPECT_EQ(t.task.generation, 1);
      EXPECT_LE(t.task.individual, 3);
    }
    EXPECT_EQ(s.Get(id)->generation(), 0u) << "generation 0 is still being finished";
    EXPECT_EQ(s.Submit(second, Evaluated(got)).accepted, early);
  };
  Scheduler s(options);
  scheduler = &s;
  RecordingSink::Log log;
  id = s.AddProject(Small(6, 3), std::make_unique<RecordingSink>(&log));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  second = s.RegisterWorker("second", 8);
  ASSERT_EQ(s.Submit(w, Evaluated(Take(s, w, 8))).accepted, 6);  // generation 1 made meanwhile
  EXPECT_EQ(early, 4);
  const v1::ProjectStatus status = *s.Get(id);
  EXPECT_EQ(status.generation(), 1u);
  EXPECT_EQ(status.tasks_finished(), 10u);
  EXPECT_EQ(status.tasks_queued(), 2u);
  EXPECT_EQ(status.tasks_generated(), 12u);
  RunToEnd(s, w, id, 2);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(s.Get(id)->tasks_finished(), 18u);
  EXPECT_EQ(s.counters().boundaries, 2);
  EXPECT_EQ(log.generations, UndisturbedRun(6, 3));
  EXPECT_EQ(log.generations, UndisturbedRun(6, 3, /*streamed=*/false));
}

// While a generation is streamed, a long poll is answered with all it has room for, not a task
// at a time as the children come (one thread and 2 ready: 3 tasks). (Without Options::idle_first,
// tested next: with it, this worker's idle thread would be answered at the first child.)
TEST(SchedulerTest, AStreamedGenerationAnswersALongPollInFull) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  // (Six tasks for nine threads would leave the one-thread worker no ready place: the taper,
  // tested on its own below.)
  options.taper_prefetch = false;
  options.idle_first = false;
  std::optional<StatusOr<std::vector<LeasedTask>>> poll;
  std::vector<bool> answered;  // whether the poll was answered when child k was queued
  options.on_child_queued = [&](int) {
    if (answered.size() < 6) answered.push_back(poll.has_value());
  };
  Scheduler s(options);
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(6, 3), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  const std::uint64_t second = s.RegisterWorker("second", 1);
  const std::vector<LeasedTask> first = Take(s, w, 8);
  ASSERT_EQ(first.size(), 6u);
  s.Lease(second, 8, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { poll = std::move(r); });
  EXPECT_FALSE(poll.has_value()) << "nothing queued: it waits";
  s.Submit(w, Evaluated(first));
  EXPECT_EQ(answered, (std::vector<bool>{false, false, true, true, true, true}));
  ASSERT_TRUE(poll.has_value() && poll->ok());
  std::set<int> individuals;
  for (const LeasedTask& t : **poll) {
    EXPECT_EQ(t.task.generation, 1);
    individuals.insert(t.task.individual);
  }
  EXPECT_EQ(individuals, (std::set<int>{0, 1, 2}));
  EXPECT_EQ(s.Get(id)->tasks_queued(), 3u);
}

// ... but a worker with idle threads is answered once there is a task for each of them, and
// fills its ready places in its next call: a one-thread worker holding nothing gets the first
// child, then the next two in full; a three-thread one the first three.
TEST(SchedulerTest, AWorkerWithIdleThreadsIsAnsweredOnceThereIsATaskForEachOfThem) {
  for (const int threads : {1, 3}) {
    FakeClock clock;
    Scheduler::Options options = Opts(clock);
    options.taper_prefetch = false;
    std::optional<StatusOr<std::vector<LeasedTask>>> poll;
    std::vector<bool> answered;  // whether the poll was answered when child k was queued
    Scheduler* scheduler = nullptr;
    std::uint64_t second = 0;
    std::vector<int> ready;  // what its next call, made on being answered, got
    bool asked = false;
    options.on_child_queued = [&](int) {
      answered.push_back(poll.has_value());
      if (poll.has_value() && !asked && threads == 1) {
        asked = true;
        scheduler->Lease(second, 8, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) {
          ASSERT_TRUE(r.ok()) << r.status().message();
          for (const LeasedTask& t : *r) ready.push_back(t.task.individual);
        });
      }
    };
    Scheduler s(options);
    scheduler = &s;
    int generations = 0;
    s.AddProject(Small(6, 3), std::make_unique<CountingSink>(&generations));
    const std::uint64_t w = s.RegisterWorker("w", 8);
    second = s.RegisterWorker("second", threads);
    const std::vector<LeasedTask> first = Take(s, w, 8);
    ASSERT_EQ(first.size(), 6u);
    s.Lease(second, 8, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { poll = std::move(r); });
    EXPECT_FALSE(poll.has_value()) << "nothing queued: it waits";
    s.Submit(w, Evaluated(first));
    ASSERT_TRUE(poll.has_value() && poll->ok());
    std::vector<int> individuals;
    for (const LeasedTask& t : **poll) individuals.push_back(t.task.individual);
    std::sort(individuals.begin(), individuals.end());
    if (threads == 1) {
      EXPECT_EQ(answered, (std::vector<bool>{true, true, true, true, true, true}));
      EXPECT_EQ(individuals, (std::vector<int>{0}));
      std::sort(ready.begin(), ready.end());
      EXPECT_EQ(ready, (std::vector<int>{1, 2})) << "its ready places: two, in full";
    } else {
      EXPECT_EQ(answered, (std::vector<bool>{false, false, true, true, true, true}))
          << "not at the fifth child, which would fill its ready places too";
      EXPECT_EQ(individuals, (std::vector<int>{0, 1, 2}));
    }
  }
}

// ... and that worker's ready places, filled in its next call while the generation is still
// made, come from the back of the queue (the smallest predicted so far), as they would have in
// an answer in full: the largest go to threads that start them.
TEST(SchedulerTest, AWorkerAnsweredForItsIdleThreadFillsItsReadyPlacesFromTheBack) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.taper_prefetch = false;
  ProjectOptions project = Small(16, 2);
  project.evolution.initial = InitialPopulation::kRandom;
  Scheduler* scheduler = nullptr;
  std::uint64_t a = 0, big = 0;
  int queued = 0;
  std::vector<double> ready, rest;  // a's ready tasks' predicted costs, and those left then
  options.on_child_queued = [&](int) {
    Scheduler& s = *scheduler;
    if (++queued == 1) {
      ASSERT_EQ(Take(s, a, 1).size(), 1u);  // its idle thread's
    }
    if (queued != 8) return;
    for (const LeasedTask& t : Take(s, a, 2)) ready.push_back(PredictedCost(t.genome(), 40));
    for (const LeasedTask& t : Take(s, big, 64)) rest.push_back(PredictedCost(t.genome(), 40));
  };
  Scheduler s(options);
  scheduler = &s;
  int generations = 0;
  s.AddProject(project, std::make_unique<CountingSink>(&generations));
  a = s.RegisterWorker("a", 1);
  big = s.RegisterWorker("big", 64);
  const std::vector<LeasedTask> first = Take(s, big, 64);
  ASSERT_EQ(first.size(), 16u);
  s.Submit(big, Evaluated(first));
  ASSERT_EQ(ready.size(), 2u);
  ASSERT_FALSE(rest.empty());
  EXPECT_LE(*std::max_element(ready.begin(), ready.end()),
            *std::min_element(rest.begin(), rest.end()));
  ASSERT_LT(*std::min_element(ready.begin(), ready.end()),
            *std::max_element(rest.begin(), rest.end()))
      << "children of different sizes, or the test shows nothing";
}

// A long poll whose caller has gone (a worker that died with it open: gRPC cancels the call) is
// given no tasks, which would be lost with it and charged an attempt when their leases ran out.
TEST(SchedulerTest, ALongPollWhoseCallerHasGoneIsGivenNoTasks) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  int generations = 0;
  const std::uint64_t id = s.AddProject(Small(4, 2), std::make_unique<CountingSink>(&generations));
  const std::uint64_t dead = s.RegisterWorker("dead", 8);
  const std::uint64_t live = s.RegisterWorker("live", 8);
  const std::vector<LeasedTask> first = Take(s, live, 8);
  ASSERT_EQ(first.size(), 4u);
  bool gone = false;
  std::optional<StatusOr<std::vector<LeasedTask>>> poll;
  s.Lease(
      dead, 8, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { poll = std::move(r); },
      [&] { return gone; });
  EXPECT_FALSE(poll.has_value());
  gone = true;
  s.Submit(live, Evaluated(first));  // generation 1 is queued: not for the poll of the dead
  ASSERT_TRUE(poll.has_value());
  EXPECT_EQ(poll->status().code(), StatusCode::kCancelled);
  EXPECT_EQ(s.Get(id)->tasks_in_flight(), 0u);
  EXPECT_EQ(Take(s, live, 8).size(), 4u);
  // One gone while nobody has tasks for it is answered at the next tick.
  std::optional<StatusOr<std::vector<LeasedTask>>> idle;
  bool idle_gone = false;
  s.Lease(
      dead, 8, 5.0, [&](StatusOr<std::vector<LeasedTask>> r) { idle = std::move(r); },
      [&] { return idle_gone; });
  idle_gone = true;
  s.Tick();
  ASSERT_TRUE(idle.has_value());
  EXPECT_EQ(idle->status().code(), StatusCode::kCancelled);
}

// A task of the generation being made whose lease runs out before it is made, with no attempt
// left: given up then, and recorded as failed once the generation is made.
TEST(SchedulerTest, ATaskGivenUpWhileItsGenerationIsMadeIsRecordedOnceItIsMade) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.max_attempts = 1;
  options.backups = false;
  Scheduler* scheduler = nullptr;
  std::uint64_t second = 0;
  int lost = -1;
  options.on_child_queued = [&](int individual) {
    if (individual != 3 || lost >= 0) return;
    const std::vector<LeasedTask> got = Take(*scheduler, second, 1);
    ASSERT_EQ(got.size(), 1u);
    lost = got[0].task.individual;
    clock.now += 11.0;  // its lease (10 s) runs out
    scheduler->Tick();
  };
  Scheduler s(options);
  scheduler = &s;
  std::vector<std::vector<double>> fitness;
  const std::uint64_t id = s.AddProject(Small(6, 2), std::make_unique<FitnessSink>(&fitness));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  second = s.RegisterWorker("second", 1);
  s.Submit(w, Evaluated(Take(s, w, 8)));
  ASSERT_GE(lost, 0);
  EXPECT_EQ(s.Get(id)->tasks_failed(), 1u);
  EXPECT_EQ(s.Get(id)->tasks_finished(), 7u);
  const std::vector<LeasedTask> rest = Take(s, w, 8);
  EXPECT_EQ(rest.size(), 5u);
  s.Submit(w, Evaluated(rest));
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  ASSERT_EQ(fitness.size(), 2u);
  EXPECT_EQ(fitness[1][static_cast<std::size_t>(lost)], 0.0);
}

// A project removed while its next generation is being made: the rest of it is not queued,
// and nothing else is disturbed.
TEST(SchedulerTest, AProjectRemovedWhileItsNextGenerationIsMadeQueuesNoMoreOfIt) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  Scheduler* scheduler = nullptr;
  std::uint64_t id = 0;
  bool removed = false;
  options.on_child_queued = [&](int individual) {
    if (individual != 2 || removed) return;
    removed = true;
    EXPECT_TRUE(scheduler->Remove(id).ok());
  };
  Scheduler s(options);
  scheduler = &s;
  int generations = 0;
  id = s.AddProject(Small(6, 3), std::make_unique<CountingSink>(&generations));
  const std::uint64_t other = s.AddProject(Small(6, 1), std::make_unique<CountingSink>(&generations));
  const std::uint64_t w = s.RegisterWorker("w", 64);
  std::vector<LeasedTask> first = Take(s, w, 64);
  ASSERT_EQ(first.size(), 12u);
  std::erase_if(first, [&](const LeasedTask& t) { return t.project_id != id; });
  EXPECT_EQ(s.Submit(w, Evaluated(first)).accepted, 6);
  EXPECT_TRUE(removed);
  EXPECT_EQ(s.Get(id).status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(Take(s, w, 64).empty()) << "the other project's tasks are all out";
  EXPECT_EQ(s.Get(other)->tasks_in_flight(), 6u);
}

// The next generation completes while the checkpoint's writing fails: paused, and finished
// once Resume has written the checkpoint.
TEST(SchedulerTest, AGenerationCompleteDuringAFailedCheckpointIsFinishedAfterResumeWritesIt) {
  FakeClock clock;
  Scheduler::Options options = Opts(clock);
  options.pause_on_save_error = true;
  Scheduler s(options);
  WritingHold hold;
  bool failed = false;
  WritingSink::Log log;
  const std::uint64_t id = s.AddProject(
      Small(6, 3), std::make_unique<WritingSink>(&log, [&](int generation) -> Status {
        if (generation == 0 && !failed) {
          failed = true;
          hold.Hold();
          return DataLossError("state/1.db: database or disk is full");
        }
        return Status::Ok();
      }));
  const std::uint64_t w = s.RegisterWorker("w", 8);
  const std::vector<LeasedTask> first = Take(s, w, 8);
  ASSERT_EQ(first.size(), 6u);
  WhileWriting([&] { s.Submit(w, Evaluated(first)); }, hold, [&] {
    EXPECT_EQ(s.Submit(w, Evaluated(Take(s, w, 8))).accepted, 6);  // all of generation 1
  });
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_PAUSED);
  EXPECT_THAT(s.Get(id)->error(), HasSubstr("generation 0 could not be saved"));
  EXPECT_THAT(s.Get(id)->error(), HasSubstr("database or disk is full"));
  EXPECT_EQ(s.Get(id)->generation(), 1u) << "generation 1 waits for generation 0's checkpoint";
  EXPECT_TRUE(log.written.empty());
  EXPECT_TRUE(Take(s, w, 8).empty()) << "a paused project leases nothing";
  ASSERT_TRUE(s.Resume(id).ok());
  EXPECT_EQ(s.Get(id)->error(), "");
  EXPECT_EQ(log.written, (std::vector<int>{0, 1}));
  EXPECT_EQ(s.Get(id)->generation(), 2u);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_RUNNING);
  RunToEnd(s, w, id, 1);
  EXPECT_EQ(s.Get(id)->state(), v1::PROJECT_FINISHED);
  EXPECT_EQ(log.generations, UndisturbedRun(6, 3));
}

// A lease copies no genome: an individual's tasks (here its two environments) share one copy,
// made when the generation is queued, and one still held (by a lease response being sent)
// outlives its generation unchanged.
TEST(SchedulerTest, AnIndividualsTasksShareOneCopyOfItsGenome) {
  FakeClock clock;
  Scheduler s(Opts(clock));
  ProjectOptions project = Small(4, 2);
  project.evolution.initial = InitialPopulation::kRandom;
  project.evaluation.environments = {Environment{}, Environment{}};
  int generations = 0;
  s.AddProject(project, std::make_unique<CountingSink>(&generations));
  const Project same(project);  // the same seed: the same generation 0
  const std::uint64_t w = s.RegisterWorker("w", 64);
  const std::vector<LeasedTask> first = Take(s, w, 64);
  ASSERT_EQ(first.size(), 8u);
  std::map<int, const Genome*> shared;
  for (const LeasedTask& t : first) {
    const auto [it, inserted] = shared.emplace(t.task.individual, t.shared_genome.get());
    EXPECT_EQ(it->second, t.shared_genome.get()) << "individual " << t.task.individual;
    EXPECT_EQ(t.genome(), same.GenomeOf(t.task)) << "individual " << t.task.individual;
  }
  EXPECT_EQ(shared.size(), 4u);

  s.Submit(w, Evaluated(first));
  ASSERT_EQ(generations, 1);
  const std::vector<LeasedTask> second = Take(s, w, 64);
  ASSERT_EQ(second.size(), 8u);
  for (const LeasedTask& t : second) {
    EXPECT_EQ(t.task.generation, 1);
    for (const auto& [individual, genome] : shared) EXPECT_NE(t.shared_genome.get(), genome);
  }
  for (const LeasedTask& t : first) EXPECT_EQ(t.genome(), same.GenomeOf(t.task));
}

}  // namespace
}  // namespace ero

// The lease protocol's event model that efficiency_bench replays generations on
// (bench/lease_model.h): its rules on generations small enough to follow by hand.
#include "bench/lease_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "bench/generation_file.h"

namespace ero::bench {
namespace {

constexpr double kTrip = 0.01;  // a lease call's round trip

TEST(LeaseModelTest, OneWorkerRunsEveryTaskAfterARoundTripPerCall) {
  const std::vector<QueuedTask> tasks = AtOnce({1.0, 2.0, 3.0});
  // One task per call: three round trips; with two ready, one.
  EXPECT_DOUBLE_EQ(Makespan(tasks, 1, kTrip, Policy{0}), 6.0 + 3 * kTrip);
  EXPECT_DOUBLE_EQ(Makespan(tasks, 1, kTrip, Policy{2}), 6.0 + kTrip);
}

TEST(LeaseModelTest, ThePrefetchsTaperLeavesTheLastTasksToIdleWorkers) {
  // Three tasks for two workers: the first to ask takes all three with full ready places, and
  // two with the taper (3 not leased / 2 workers: one ready place), the second the last.
  const std::vector<QueuedTask> tasks = AtOnce({1.0, 1.0, 1.0});
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, Policy{2}), 3.0 + kTrip);
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, Policy{2, false, true}), 2.0 + kTrip);
}

TEST(LeaseModelTest, AnIdleWorkerTakesOverATaskWaitingOnAnother) {
  Policy hand_over{2};
  hand_over.hand_over = true;
  // The second worker takes over the first's last task at once: the first hears of it when its
  // first task ends, before it reaches that task, and does not run it.
  EXPECT_DOUBLE_EQ(Makespan(AtOnce({1.0, 1.0, 1.0}), 2, kTrip, hand_over), 2.0 + kTrip);
  // Its only waiting task the first starts before it hears: both run it, the first result counts.
  EXPECT_DOUBLE_EQ(Makespan(AtOnce({1.0, 4.0}), 2, kTrip, Policy{2}), 5.0 + kTrip);
  EXPECT_DOUBLE_EQ(Makespan(AtOnce({1.0, 4.0}), 2, kTrip, hand_over), 4.0 + kTrip);
}

TEST(LeaseModelTest, TheIdleTimeIsSplitIntoTheStartTheTailAndTheWaitsBetween) {
  // Three tasks of 1 s on two workers, a task a call: the first runs two, from kTrip to
  // 1 + kTrip and from 1 + 2 kTrip (a round trip between them) to 2 + 2 kTrip; the second
  // runs one, from kTrip, and is idle after it until the end.
  Idle idle;
  const double makespan = Makespan(AtOnce({1.0, 1.0, 1.0}), 2, kTrip, Policy{0}, &idle);
  EXPECT_DOUBLE_EQ(makespan, 2.0 + 2 * kTrip);
  EXPECT_DOUBLE_EQ(idle.start, 2 * kTrip);
  EXPECT_DOUBLE_EQ(idle.tail, 1.0 + kTrip);
  EXPECT_NEAR(idle.between, kTrip, 1e-12);
  EXPECT_NEAR(idle.start + idle.tail + idle.between + 3.0, 2 * makespan, 1e-12);
  // A worker that runs nothing is idle from the start: one task, two workers.
  EXPECT_DOUBLE_EQ(Makespan(AtOnce({1.0}), 2, kTrip, Policy{0}, &idle), 1.0 + kTrip);
  EXPECT_DOUBLE_EQ(idle.start, kTrip + 1.0 + kTrip);
  EXPECT_DOUBLE_EQ(idle.tail, 0.0);
  // A task run twice after a worker's last result that counted is in its tail: the first
  // takes both and starts the second (4 s) at 1 + kTrip, before it hears that the other, idle,
  // took it over at 0 and started it at kTrip. The other's result counts, at 4 + kTrip; the
  // first's tail is all after its first task, its run of the second included.
  Policy hand_over{2};
  hand_over.hand_over = true;
  EXPECT_DOUBLE_EQ(Makespan(AtOnce({1.0, 4.0}), 2, kTrip, hand_over, &idle), 4.0 + kTrip);
  EXPECT_DOUBLE_EQ(idle.start, 2 * kTrip);
  EXPECT_DOUBLE_EQ(idle.tail, 3.0);
  EXPECT_NEAR(idle.between, 0.0, 1e-12);
}

TEST(LeaseModelTest, AStreamedTaskStartsOnceQueuedAndTheBoundSaysSo) {
  // Two at once and one queued at 5 s, on two workers: the last cannot end before 6 s.
  const std::vector<QueuedTask> tasks = {{1.0, 0.0}, {1.0, 0.0}, {1.0, 5.0}};
  EXPECT_DOUBLE_EQ(Bound(tasks, 2), 6.0);
  // While more is coming a call is answered in full: with 3 places, nobody starts before the
  // third task is queued, and one worker runs all three. Its long poll, waiting at the server
  // since 0, is answered at 5 s: half a round trip back.
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, Policy{2}), 8.0 + kTrip / 2);
  // With the taper (3 tasks not leased for 2 workers: 1 ready place) the first takes two at once.
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, Policy{2, false, true}), 6.0 + kTrip / 2);
  // Work alone: 4 s of tasks on 2 workers take 2 s at least.
  EXPECT_DOUBLE_EQ(Bound(AtOnce({1.0, 1.0, 1.0, 1.0}), 2), 2.0);
  // Tasks are not split: three equal tasks on two workers take two of them one after another
  // (1.5 s of work per worker would be the work's bound alone), and so do five on four.
  EXPECT_DOUBLE_EQ(Bound(AtOnce({1.0, 1.0, 1.0}), 2), 2.0);
  EXPECT_DOUBLE_EQ(Bound(AtOnce({1.0, 1.0, 1.0, 1.0, 0.1}), 4), 1.1);
  EXPECT_DOUBLE_EQ(Bound(AtOnce({1.0, 1.0, 1.0, 1.0, 1.0}), 4), 2.0);
}

TEST(LeaseModelTest, AWorkerWithAnIdleThreadIsAnsweredAsSoonAsATaskIsQueued) {
  // Three tasks queued at 0.1, 0.2 and 0.3 s for one worker with 2 ready places. Answered only
  // in full, it starts at 0.3 (its long poll, at the server since 0, answered then: half a round
  // trip back); with idle_first it starts the first at 0.1 and gets the other two in full.
  const std::vector<QueuedTask> tasks = {{1.0, 0.1}, {1.0, 0.2}, {1.0, 0.3}};
  Policy policy{.prefetch = 2};
  EXPECT_DOUBLE_EQ(Makespan(tasks, 1, kTrip, policy), 3.3 + kTrip / 2);
  policy.idle_first = true;
  EXPECT_DOUBLE_EQ(Makespan(tasks, 1, kTrip, policy), 3.1 + kTrip / 2);
}

TEST(LeaseModelTest, ALongPollThatCannotBeAnsweredYetHoldsUpThoseBehindIt) {
  // The first worker runs a 10 s task and waits for its 2 ready places; the second runs one of
  // 0.5 s, then waits behind it. The 1 s tasks queued at 1 and 2 s go both to the first (whose
  // long poll came first) once both are there, the second standing idle: 12 s and a round trip.
  const std::vector<QueuedTask> tasks = {{10.0, 0.0}, {0.5, 0.1}, {1.0, 1.0}, {1.0, 2.0}};
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, Policy{.prefetch = 2, .idle_first = true}),
                   12.0 + kTrip);
}

TEST(LeaseModelTest, AWorkerThatForeseesItsTasksEndCallsARoundTripBefore) {
  // Six tasks of 1 s on two workers under the taper: the first takes three, the second two
  // (one ready place for 3 left on 2 workers), and the last waits until the second's thread is
  // free, and a round trip more; foreseen, it is there when the thread is free. A task the
  // watchdog stops is not foreseen.
  std::vector<QueuedTask> tasks = AtOnce({1.0, 1.0, 1.0, 1.0, 1.0, 1.0});
  Policy policy{.prefetch = 2, .taper = true};
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, policy), 3.0 + 2 * kTrip);
  policy.ends_foreseen = true;
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, policy), 3.0 + kTrip);
  tasks[4].runs_to_end = false;
  EXPECT_DOUBLE_EQ(Makespan(tasks, 2, kTrip, policy), 3.0 + 2 * kTrip);
}

TEST(LeaseModelTest, AProjectsNextGenerationBeginsWithItsLastResult) {
  // One task of 1 s a generation, three generations, one worker: a round trip and the task each.
  Pool pool;
  EXPECT_DOUBLE_EQ(PoolMakespan({Project{AtOnce({1.0}), 3}}, 1, kTrip, Policy{0}, nullptr, &pool),
                   3.0 + 3 * kTrip);
  ASSERT_EQ(pool.ended.size(), 1u);
  EXPECT_DOUBLE_EQ(pool.ended[0], 3.0 + 3 * kTrip);
  EXPECT_DOUBLE_EQ(pool.work_before, 3.0);
  // One generation is Makespan's.
  const std::vector<QueuedTask> tasks = {{2.0, 0.0}, {1.0, 0.5}, {1.0, 0.7}};
  const Policy now{.prefetch = 2, .ready_from_back = true, .taper = true, .hand_over = true,
                   .idle_first = true};
  EXPECT_DOUBLE_EQ(PoolMakespan({Project{tasks, 1}}, 2, kTrip, now), Makespan(tasks, 2, kTrip, now));
}

TEST(LeaseModelTest, EachTaskComesFromTheProjectWithTheFewestInFlight) {
  // Two projects, of two 5 s tasks and of two 1 s ones, on two workers a task at a time: the
  // first worker takes a 5 s task, the second a 1 s one (its project has none in flight), then
  // the other 1 s one, then the last 5 s task: 7 s and three round trips, where one queue
  // longest first would take 6 s and two.
  const std::vector<Project> projects = {Project{AtOnce({5.0, 5.0}), 1},
                                         Project{AtOnce({1.0, 1.0}), 1}};
  Pool pool;
  EXPECT_DOUBLE_EQ(PoolMakespan(projects, 2, kTrip, Policy{0}, nullptr, &pool), 7.0 + 3 * kTrip);
  EXPECT_DOUBLE_EQ(Makespan(AtOnce({5.0, 5.0, 1.0, 1.0}), 2, kTrip, Policy{0}), 6.0 + 2 * kTrip);
  // The second project ended first, its two tasks run by then and 2 + 2 round trips of the
  // first's first task.
  ASSERT_EQ(pool.ended.size(), 2u);
  EXPECT_DOUBLE_EQ(pool.ended[1], 2.0 + 2 * kTrip);
  EXPECT_DOUBLE_EQ(pool.first_ended, 2.0 + 2 * kTrip);
  EXPECT_DOUBLE_EQ(pool.work_before, 2.0 + 2.0 + kTrip);
}

TEST(LeaseModelTest, AnotherProjectFillsTheWorkersThatOneProjectsBoundaryLeavesIdle) {
  // Generations of a 3 s and a 1 s task on two workers: alone, the second worker waits 2 s at
  // each boundary (6 s and 1.5 round trips for two generations). Two such projects keep both
  // busy: 16 s of work in 8 s and four round trips, not twice 6.
  const Project project{AtOnce({3.0, 1.0}), 2};
  EXPECT_DOUBLE_EQ(PoolMakespan({project}, 2, kTrip, Policy{0}), 6.0 + 1.5 * kTrip);
  Pool pool;
  EXPECT_DOUBLE_EQ(PoolMakespan({project, project}, 2, kTrip, Policy{0}, nullptr, &pool),
                   8.0 + 4 * kTrip);
  EXPECT_DOUBLE_EQ(pool.work_before, 16.0);
}

TEST(LeaseModelTest, AGenerationSavedForPoolBenchReadsBackAndABadLineIsNamed) {
  const std::filesystem::path dir = testing::TempDir();
  const std::string path = (dir / "lease_model_generation.txt").string();
  const std::vector<QueuedTask> tasks = {{0.0125, 0.0, true}, {0.25, 0.0031, false}};
  ASSERT_TRUE(WriteGeneration(path, tasks));
  std::string error;
  const auto read = ReadGeneration(path, &error);
  ASSERT_TRUE(read.has_value()) << error;
  ASSERT_EQ(read->size(), 2u);
  EXPECT_DOUBLE_EQ((*read)[1].seconds, 0.25);
  EXPECT_DOUBLE_EQ((*read)[1].queued, 0.0031);
  EXPECT_FALSE((*read)[1].runs_to_end);
  EXPECT_TRUE((*read)[0].runs_to_end);
  std::ofstream(path, std::ios::app) << "\n0.5 0 1\r\n";  // a blank line, a Windows line end
  ASSERT_TRUE(ReadGeneration(path, &error).has_value()) << error;
  EXPECT_EQ(ReadGeneration(path, &error)->size(), 3u);
  std::ofstream(path, std::ios::app) << "0.5 -1 1\n";
  EXPECT_FALSE(ReadGeneration(path, &error).has_value());
  EXPECT_EQ(error, "line 6 is not 'seconds queued runs_to_end'");
  std::ofstream(path) << "0.5 0 1\n";
  EXPECT_FALSE(ReadGeneration(path, &error).has_value());
  EXPECT_EQ(error, "is not a generation written by efficiency_bench --save-generation");
  EXPECT_FALSE(ReadGeneration((dir / "none.txt").string(), &error).has_value());
  EXPECT_EQ(error, "cannot be read");
  EXPECT_FALSE(ReadGeneration(dir.string(), &error).has_value());
  EXPECT_EQ(error, "is not a file");
  ASSERT_TRUE(WriteGeneration(path, {{0.0, 0.0, true}}));
  EXPECT_FALSE(ReadGeneration(path, &error).has_value());
  EXPECT_EQ(error, "has tasks that take no time");
}

}  // namespace
}  // namespace ero::bench

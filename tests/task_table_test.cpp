#include "server/scheduler/task_table.h"

#include <gtest/gtest.h>

#include <random>

#include "server/scheduler/worker_registry.h"

namespace ero {
namespace {

std::vector<Task> Tasks(int n) {
  std::vector<Task> tasks(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) tasks[static_cast<std::size_t>(i)].individual = i;
  return tasks;
}

TEST(TaskTableTest, AGenerationIsQueuedInOrderWithFreshIds) {
  TaskTable table;
  std::uint64_t next = 100;
  table.Reset(Tasks(3), next);
  EXPECT_EQ(next, 103u);
  ASSERT_EQ(table.slots().size(), 3u);
  EXPECT_EQ(table.slot(2).id, 102u);
  EXPECT_EQ(table.queue(), (std::deque<int>{0, 1, 2}));
  EXPECT_EQ(table.in_flight(), 0);
  EXPECT_LT(table.generation_start, 0.0);
}

TEST(TaskTableTest, LeasesRequeuesAndFinishesKeepTheCountsRight) {
  TaskTable table;
  std::uint64_t next = 1;
  table.Reset(Tasks(3), next);
  EXPECT_EQ(table.Lease(0, 7, 5.0), 0);
  EXPECT_EQ(table.Lease(0, 8, 6.0), 1);
  EXPECT_EQ(table.in_flight(), 2);
  EXPECT_EQ(table.generation_start, 5.0);  // the first lease
  EXPECT_EQ(table.Holders(), (std::set<std::uint64_t>{7, 8}));
  EXPECT_EQ(table.Requeue(0, /*front=*/true), 7u);  // back first in line, out of 7's hands
  EXPECT_EQ(table.queue(), (std::deque<int>{0, 2}));
  EXPECT_EQ(table.in_flight(), 1);
  EXPECT_EQ(table.Finish(1), 8u);
  EXPECT_EQ(table.slot(1).state, TaskSlot::State::kDone);
  EXPECT_EQ(table.Finish(2), 0u);  // a queued task done (a result saved at the last stop)
  EXPECT_EQ(table.queue(), (std::deque<int>{0}));
  EXPECT_EQ(table.in_flight(), 0);
  EXPECT_TRUE(table.slot(0).HeldBy(7));
  EXPECT_FALSE(table.slot(0).HeldBy(8));
}

// Add places a task after the last queued one of no lower cost. It bisects the part of the
// queue in order of cost and scans the ends that tasks requeued out of their place have put out
// of order: the queue must be the one a scan from the back of all of it gives, whatever the
// leases, requeues and finished tasks between.
TEST(TaskTableTest, AddQueuesAfterTheLastTaskOfNoLowerCostWhateverCameBefore) {
  std::mt19937 random(7);
  for (int round = 0; round < 40; ++round) {
    TaskTable table;
    std::deque<int> expected;  // the queue as a scan from the back builds it
    std::uint64_t next = 1;
    const int adds = 4 + round % 5;  // of 10: more or fewer requeues between the adds
    std::size_t requeues = 0;
    for (int step = 0; step < 400; ++step) {
      const int what = static_cast<int>(random() % 10);
      if (what < adds || expected.empty()) {
        const double cost = static_cast<double>(random() % 6);  // ties are common
        const int index = table.Add(Task{}, next, cost);
        auto at = expected.end();
        while (at != expected.begin() && table.slot(*std::prev(at)).cost < cost) --at;
        expected.insert(at, index);
      } else if (what < 8) {
        const int at = static_cast<int>(random() % expected.size());
        EXPECT_EQ(table.Lease(at, 3, 1.0), expected[static_cast<std::size_t>(at)]);
        expected.erase(expected.begin() + at);
      } else if (what < 9) {
        // A queued task finished (a result saved at the last stop, or a straggler's twin).
        const int at = static_cast<int>(random() % expected.size());
        table.Finish(expected[static_cast<std::size_t>(at)]);
        expected.erase(expected.begin() + at);
      } else {
        // Requeue a leased task, if there is one, at the front or the back.
        std::vector<int> leased;
        for (int i = 0; i < static_cast<int>(table.slots().size()); ++i) {
          if (table.slot(i).state == TaskSlot::State::kLeased) leased.push_back(i);
        }
        if (leased.empty()) continue;
        const int i = leased[random() % leased.size()];
        const bool front = random() % 2 == 0;
        table.Requeue(i, front);
        front ? expected.push_front(i) : expected.push_back(i);
        ++requeues;
      }
      ASSERT_EQ(table.queue(), expected) << "round " << round << ", step " << step;
      // Adds never begin a run: only requeues do, and emptied runs go.
      ASSERT_LE(table.runs(), std::min<std::size_t>(1 + requeues, std::max<std::size_t>(1, expected.size())));
    }
  }
}

// A task requeued out of its place begins a run of its own, at the back (a refused result's)
// or at the front (a lost lease's); the tasks added behind or before it join a run in order, so
// that Add bisects it instead of walking the queue, and the queue is still the walk's.
TEST(TaskTableTest, ATaskRequeuedOutOfPlaceBeginsOneRunAndTheAddsJoinOne) {
  for (const bool front : {false, true}) {  // requeued where it keeps the order: no new run
    TaskTable table;
    std::uint64_t next = 1;
    const int high = table.Add(Task{}, next, 9.0);
    const int low = table.Add(Task{}, next, 0.0);  // queue: 9, 0
    table.Lease(front ? 0 : 1, 3, 1.0);
    table.Requeue(front ? high : low, front);  // 9 before 0, or 0 after 9
    EXPECT_EQ(table.queue(), (std::deque<int>{high, low}));
    EXPECT_EQ(table.runs(), 1u);
  }
  std::mt19937 random(3);
  for (const bool front : {false, true}) {
    TaskTable table;
    std::uint64_t next = 1;
    const int low = table.Add(Task{}, next, 0.0);
    const int high = table.Add(Task{}, next, 9.0);  // queue: 9, 0
    table.Lease(front ? 1 : 0, 3, 1.0);
    table.Requeue(front ? low : high, front);  // 0 before 9, or 9 after 0: out of place
    EXPECT_EQ(table.runs(), 2u);
    std::deque<int> expected = table.queue();
    for (int k = 0; k < 1000; ++k) {
      // Behind the 9 at the back (costs 1..8); before everything at the front (10..19).
      const double cost = static_cast<double>(front ? 10 + random() % 10 : 1 + random() % 8);
      const int index = table.Add(Task{}, next, cost);
      auto at = expected.end();
      while (at != expected.begin() && table.slot(*std::prev(at)).cost < cost) --at;
      expected.insert(at, index);
    }
    EXPECT_EQ(table.queue(), expected);
    EXPECT_EQ(table.runs(), 2u) << (front ? "front" : "back");
    while (!table.queue().empty()) table.Lease(0, 3, 1.0);
    EXPECT_EQ(table.runs(), 1u);
  }
}

TEST(TaskTableTest, OneWorkersLossesCountOnce) {
  TaskTable table;
  std::uint64_t next = 1;
  table.Reset(Tasks(1), next);
  EXPECT_FALSE(table.LoseAttempt(0, 5, 2));
  EXPECT_FALSE(table.LoseAttempt(0, 5, 2));  // the same worker again: not counted
  EXPECT_EQ(table.slot(0).attempts, 1);
  EXPECT_TRUE(table.LoseAttempt(0, 6, 2));   // a second worker: given up
  EXPECT_FALSE(table.LoseAttempt(0, 7, 0));  // 0: never gives up
}

TEST(TaskTableTest, VerifyingFindsTheFirstTaskAWorkerHasNoOpinionOn) {
  TaskTable table;
  std::uint64_t next = 1;
  table.Reset(Tasks(2), next);
  table.slot(0).opinions.emplace_back(4, EvaluationResult{});
  EXPECT_EQ(table.QueuedFor(4), 1);
  EXPECT_EQ(table.QueuedFor(5), 0);
  table.slot(1).opinions.emplace_back(4, EvaluationResult{});
  EXPECT_EQ(table.QueuedFor(4), -1);
}

TEST(TaskTableTest, TheMeanWallTimeIgnoresNegativeClocks) {
  TaskTable table;
  EXPECT_EQ(table.MeanWallTime(), 0.0);
  table.AddWallTime(2.0);
  table.AddWallTime(-1.0);  // a worker's clock gone backwards counts as 0
  EXPECT_EQ(table.MeanWallTime(), 1.0);
}

// A worker's tasks as a std::set held them: once each, in order of id, whatever the order of
// the leases and results.
TEST(WorkerRegistryTest, AWorkersTasksAreHeldOnceEachInOrderOfId) {
  HeldTasks held;
  for (const std::uint64_t id : {7u, 3u, 9u, 3u, 5u}) held.insert(id);
  EXPECT_EQ(std::vector<std::uint64_t>(held.begin(), held.end()),
            (std::vector<std::uint64_t>{3, 5, 7, 9}));
  held.erase(4);  // not held: nothing
  held.erase(7);
  EXPECT_EQ(held.size(), 3u);
  EXPECT_EQ(std::vector<std::uint64_t>(held.begin(), held.end()),
            (std::vector<std::uint64_t>{3, 5, 9}));
  for (const std::uint64_t id : {3u, 5u, 9u}) held.erase(id);
  EXPECT_TRUE(held.empty());
}

TEST(WorkerRegistryTest, WorkersAreForgottenWhenSilentAndHoldTheirTasks) {
  WorkerRegistry workers(1000);
  const std::uint64_t a = workers.Register("a", 0, 0.0);       // threads clamped to 1
  const std::uint64_t b = workers.Register("b", 100000, 0.0);  // and to 4096
  EXPECT_EQ(a, 1000u);
  EXPECT_EQ(workers.Find(a)->threads, 1);
  EXPECT_EQ(workers.Find(b)->threads, 4096);
  EXPECT_EQ(workers.live_threads(), 4097);  // the pool's, for the prefetch's taper
  workers.Hold(a, 42);
  workers.Hold(99, 42);  // unknown: nothing
  EXPECT_EQ(workers.Find(a)->tasks.size(), 1u);
  EXPECT_TRUE(workers.Seen(b, 50.0));
  workers.ForgetSilent(60.0, 30.0);  // a last seen at 0, b at 50
  EXPECT_EQ(workers.Find(a), nullptr);
  ASSERT_NE(workers.Find(b), nullptr);
  workers.CountLive(60.0, 30.0);
  EXPECT_EQ(workers.live_threads(), 4096);
  workers.CountLive(81.0, 30.0);  // b silent for 31 s: known, but not counted
  ASSERT_NE(workers.Find(b), nullptr);
  EXPECT_EQ(workers.live_threads(), 0);
  EXPECT_FALSE(workers.Seen(a, 61.0));
  const auto infos = workers.Infos(60.0, [](std::uint64_t) { return 2; });
  ASSERT_EQ(infos.size(), 1u);
  EXPECT_EQ(infos[0].tasks_in_flight(), 2u);
  EXPECT_EQ(infos[0].idle_seconds(), 10.0);
  EXPECT_EQ(workers.Register("c", 3, 81.0), 1002u);
  EXPECT_EQ(workers.live_threads(), 3);  // a new one counts at once
}

}  // namespace
}  // namespace ero

// One generation's tasks of one project, as the scheduler leases them (thesis 2.3): a slot per
// (individual, environment) task with its lease, lost attempts, holders and (verifying) the
// opinions so far; the queue of slots waiting for a worker; and the generation's counts that
// statuses and the straggler policy read.
//
// Not thread-safe: the Scheduler holds its lock around every call. Workers are ids only; the
// worker registry (worker_registry.h) keeps which tasks each holds, so the calls that take a
// slot out of a worker's hands return that worker.
#pragma once

#include <cstdint>
#include <deque>
#include <set>
#include <utility>
#include <vector>

#include "common/evaluation/evaluation_result.h"
#include "server/project/project.h"

namespace ero {

struct TaskSlot {
  enum class State { kQueued, kLeased, kDone };
  std::uint64_t id = 0;
  Task task;
  State state = State::kQueued;
  std::uint64_t worker = 0;  // while leased
  double leased_at = 0.0;    // while leased
  int attempts = 0;          // lost so far
  std::uint64_t backup = 0;  // the worker running a copy of a straggler, if any
  std::vector<std::uint64_t> holders;  // every worker it was leased to (copies included)
  std::vector<std::uint64_t> losers;   // the workers that lost an attempt at it
  // Verifying: the results so far, each from another worker, none agreeing yet.
  std::vector<std::pair<std::uint64_t, EvaluationResult>> opinions;
  // Lost together with other tasks of one worker (it died holding several): not charged an
  // attempt then, and from then on leased only alone, to a worker holding nothing else, so that
  // losing it again is its own doing (docs/reliability.md, row 5).
  bool suspect = false;
  double first_leased = -1.0;
  double cost = 0.0;  // predicted (task_order.h), for a task added to a queue in progress (Add)
  double heard = 0.0;  // while leased: the lease or the holder's last heartbeat; the lease runs
                       // out lease_seconds after it
  std::uint64_t lease_order = 0;  // while leased: larger for a later lease (the scheduler's count)

  bool HeldBy(std::uint64_t w) const;
};

class TaskTable {
 public:
  // A new generation: one queued slot per task, in order, with ids next_id, next_id + 1, ...
  // (next_id is advanced). The queue holds them in `order` (slot indices, a permutation of
  // 0..n-1) when it is given, else in their own order.
  void Reset(const std::vector<Task>& tasks, std::uint64_t& next_id,
             const std::vector<int>& order = {});
  // One more queued slot (a generation queued as it is made), with id next_id (advanced),
  // queued after those of no lower `cost`; returns its index.
  int Add(const Task& task, std::uint64_t& next_id, double cost);
  // No tasks (the project finished or failed, or a generation to be added task by task).
  void Clear();

  std::vector<TaskSlot>& slots() { return slots_; }
  const std::vector<TaskSlot>& slots() const { return slots_; }
  TaskSlot& slot(int index) { return slots_[static_cast<std::size_t>(index)]; }
  const std::deque<int>& queue() const { return queue_; }
  // The runs the queue is in, each in order of cost (1 until a task is requeued out of place).
  std::size_t runs() const { return run_starts_.size() + 1; }
  int in_flight() const { return in_flight_; }

  // Leases the slot at queue position `at` to `worker`; returns the slot's index.
  int Lease(int at, std::uint64_t worker, double now);
  // A copy of leased slot `index` (a straggler) for `worker`.
  void LeaseBackup(int index, std::uint64_t worker);
  // Leased slot `index` taken out of its holder's hands into `worker`'s (a hand-over); returns
  // the holder it had.
  std::uint64_t HandOver(int index, std::uint64_t worker, double now);
  // Slot `index` off the queue, or out of its holder's hands (in flight no more); returns the
  // holder it had, or 0.
  std::uint64_t TakeOff(int index);
  // ... and queued again, first in line or last; returns the holder it had, or 0.
  std::uint64_t Requeue(int index, bool front);
  // ... and done; returns the holder it had, or 0.
  std::uint64_t Finish(int index);
  // An attempt at slot `index` lost by `worker`; one worker's losses count once. True when the
  // task has now been lost `max_attempts` times (0: never gives up).
  bool LoseAttempt(int index, std::uint64_t worker, int max_attempts);
  // Verifying: the queue position of the first slot `worker` has given no opinion on, or -1.
  int QueuedFor(std::uint64_t worker) const;
  // The workers holding a lease now.
  std::set<std::uint64_t> Holders() const;

  // A finished task's wall time, for the mean the straggler policy compares with.
  void AddWallTime(double seconds);
  double MeanWallTime() const { return wall_count_ > 0 ? wall_sum_ / wall_count_ : 0.0; }

  double generation_start = -1.0;  // first lease of the generation
  int failed = 0;                  // tasks given up

 private:
  std::vector<TaskSlot> slots_;
  // Slot `at` of the queue taken out; the runs kept.
  void EraseAt(std::size_t at);

  std::deque<int> queue_;  // queued slots, in order
  // queue_ is runs of slots each in order of cost, highest first: [0, run_starts_[0]),
  // [run_starts_[0], run_starts_[1]), ..., [run_starts_.back(), size). One run while no task is
  // requeued out of its place; each such requeue begins another (and Add bisects a run).
  std::vector<std::size_t> run_starts_;
  int in_flight_ = 0;
  double wall_sum_ = 0.0;
  int wall_count_ = 0;
};

}  // namespace ero

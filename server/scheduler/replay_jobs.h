// Replay tasks (docs/dashboard.md): a viewer asks to watch a creature, the scheduler queues a
// task that records its test, a worker returns the frames. And check tasks (docs/physics.md,
// "The integration check"): a generation's best tested again at a finer integration, the
// worker returning its result. They are not part of any generation — nothing of a project's
// evolution depends on them — and go first in line, since someone is waiting for each. Like
// evaluation tasks they are leased, kept by heartbeats, queued again when a lease runs out or a
// worker returns no recording (one older than the server) or an impossible result, and given
// up after max_attempts.
//
// The bookkeeping only: the Scheduler owns one and calls it under its lock. Callbacks are
// returned, not called, so that the scheduler can call them once its lock is released.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "common/evaluation/evaluation_result.h"
#include "common/status/status.h"
#include "ero/v1/replay.pb.h"
#include "server/scheduler/tasks.h"

namespace ero {

class ReplayJobs {
 public:
  using Callback = std::function<void(StatusOr<v1::Replay>)>;
  using CheckCallback = std::function<void(StatusOr<EvaluationResult>)>;
  // A callback made due, bound to what it is to be told.
  using Due = std::function<void()>;

  // Queues `task` (its replay_steps_per_frame > 0) after those already queued.
  void Add(LeasedTask task, Callback done);
  // Queues a check task (its replay_steps_per_frame 0): `done` is told its result.
  void AddCheck(LeasedTask task, CheckCallback done);
  // The next queued task, leased to `worker` now; none when none is queued.
  std::optional<LeasedTask> Take(std::uint64_t worker, double now);
  // Extends the lease when `worker` holds the task; false when the task is not a replay task
  // (any more).
  bool Heartbeat(std::uint64_t task_id, std::uint64_t worker, double now);
  // A result for a replay task from `worker`: with a recording, its callback is due and the job
  // is done; without one (a worker that cannot record), an attempt is lost; from a worker never
  // leased the task, refused. For a check task: a result a test can give (a finite fitness of
  // at least 0) is due; another is a lost attempt.
  // kIgnored: no recording from a worker that no longer holds it (counted, nothing changes).
  // kChecked: a check's result taken.
  enum class Taken { kNotReplay, kRecorded, kChecked, kLost, kRefused, kIgnored };
  Taken Submit(TaskOutcome& outcome, std::uint64_t worker, int max_attempts, std::vector<Due>& due);
  // `worker` gives the task back unevaluated: first in line again. False when it did not hold it.
  bool Release(std::uint64_t task_id, std::uint64_t worker);
  // Leases past their time are lost attempts (see Scheduler::Options for the times).
  void Expire(double now, double lease_seconds, double task_timeout, int max_attempts,
              std::vector<Due>& due);
  // Every job of `project` (all of them for 0) ends with `why`.
  void Cancel(std::uint64_t project, const Status& why, std::vector<Due>& due);
  // How many `worker` holds now.
  int HeldBy(std::uint64_t worker) const;

 private:
  struct Job {
    LeasedTask task;
    Callback done;          // a replay's
    CheckCallback checked;  // a check's
    bool check() const { return static_cast<bool>(checked); }
    // Its callback bound to why it ends without an answer.
    Due Fail(Status why);
    bool leased = false;
    std::uint64_t worker = 0;
    double leased_at = 0.0;
    double heard = 0.0;
    int attempts = 0;
    std::vector<std::uint64_t> holders;  // every worker it was leased to
  };
  // A job for `task`, queued after those queued already.
  Job& Enqueue(LeasedTask task);
  void Lose(std::map<std::uint64_t, Job>::iterator it, int max_attempts, const char* why,
            std::vector<Due>& due);

  std::map<std::uint64_t, Job> jobs_;
  std::deque<std::uint64_t> queue_;
};

}  // namespace ero

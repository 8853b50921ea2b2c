// The Scheduler's side that faces workers: registration, lease calls and long polls, heartbeats,
// results and their checks, releases. What a lease gives is in scheduler_take.cpp; time (expiry,
// silent workers, long polls' ends, activity) in scheduler_time.cpp.
#include "server/scheduler/scheduler.h"

#include <algorithm>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "server/scheduler/scheduler_entry.h"

namespace ero {

std::uint64_t Scheduler::RegisterWorker(const std::string& name, int threads) {
  std::lock_guard lock(mutex_);
  return workers_.Register(name, threads, Now());
}

std::vector<v1::WorkerInfo> Scheduler::Workers() const {
  std::lock_guard lock(mutex_);
  return workers_.Infos(Now(), [&](std::uint64_t id) { return replays_.HeldBy(id); });
}

// Leases ---------------------------------------------------------------------------------------

void Scheduler::ServeWaitersLocked(Deferred& deferred, std::optional<std::uint64_t> only) {
  // While a generation is streamed, a long poll is answered only with all it has room for (or
  // a task for each of its idle threads: WholeAnswerLocked), in the order they came: a worker is
  // not answered a task at a time as the children come.
  const bool whole = AnyStreamingLocked();
  for (auto it = waiters_.begin(); it != waiters_.end();) {
    if (only && it->worker != *only) {
      ++it;
      continue;
    }
    const WorkerRecord* w = workers_.Find(it->worker);
    if (!w) {
      deferred.leases.emplace_back(std::move(it->done), NoWorker(it->worker));
      it = waiters_.erase(it);
      continue;
    }
    if (it->cancelled && it->cancelled()) {  // (its worker died with the poll open)
      deferred.leases.emplace_back(std::move(it->done),
                                   LeaseCancelled());
      it = waiters_.erase(it);
      continue;
    }
    if (whole && !WholeAnswerLocked(it->worker, *w, it->max_tasks)) return;  // (more to come)
    std::vector<LeasedTask> tasks = TakeLocked(it->worker, it->max_tasks);
    if (tasks.empty()) {
      // Nothing for anyone, unless a worker holds tasks waiting that an idle one behind may
      // take over.
      if (!AnyQueuedLocked() && !MayHandOverLocked()) return;
      ++it;  // nothing for this one (no room, or only suspects it may not take): the next
      continue;
    }
    deferred.leases.emplace_back(std::move(it->done), std::move(tasks));
    it = waiters_.erase(it);
  }
}

bool Scheduler::WholeAnswerLocked(std::uint64_t worker, const WorkerRecord& w,
                                  int max_tasks) const {
  // (At most a few children's worth: a large worker first in line holds up the others no
  // longer than that.)
  constexpr int kMostAwaited = 32;
  int want = std::min({max_tasks, RoomLocked(worker, w), kMostAwaited});
  // A worker with idle threads is answered once there is a task for each of them: its ready
  // places it fills in its next call, rather than leave a thread idle while the children come.
  const int idle = IdleThreadsLocked(worker, w);
  if (options_.idle_first && idle > 0) want = std::min(want, idle);
  const Unleased u = UnleasedLocked();
  // (Not more than will ever be queued: the generation's last children answer it.)
  return u.queued >= std::min<long>(want, u.queued + u.coming);
}

Scheduler::Unleased Scheduler::UnleasedLocked() const {
  Unleased u;
  for (const auto& [id, e] : projects_) {
    if (!e->leasing()) continue;
    u.queued += static_cast<long>(e->tasks.queue().size());
    if (e->streaming) u.coming += e->coming;
  }
  return u;
}

bool Scheduler::MayHandOverLocked() const {
  return options_.hand_over && !options_.verify && workers_.MostWaiting(0).second > 0;
}

bool Scheduler::AnyStreamingLocked() const {
  return std::any_of(projects_.begin(), projects_.end(), [](const auto& p) {
    return p.second->streaming && p.second->state == v1::PROJECT_RUNNING;
  });
}

bool Scheduler::AnyQueuedLocked() const {
  for (const auto& [id, e] : projects_) {
    if (e->leasing() && !e->tasks.queue().empty()) return true;
  }
  return false;
}

void Scheduler::Lease(std::uint64_t worker, int max_tasks, double wait_seconds,
                      LeaseCallback done, std::function<bool()> cancelled) {
  Deferred deferred;
  {
    std::lock_guard lock(mutex_);
    if (shutdown_) {
      deferred.leases.emplace_back(std::move(done), UnavailableError("the server is shutting down"));
    } else if (cancelled && cancelled()) {
      deferred.leases.emplace_back(std::move(done), LeaseCancelled());
    } else if (!workers_.Seen(worker, Now())) {
      deferred.leases.emplace_back(std::move(done), NoWorker(worker));
    } else {
      ++counters_.lease_calls;
      const int max = std::clamp(max_tasks, 1, options_.max_tasks_per_lease);
      // While a generation is streamed, a call that would get less than it asked for waits
      // for the next children (as in ServeWaitersLocked).
      const bool wait_for_more = wait_seconds > 0.0 && AnyStreamingLocked() &&
                                 !WholeAnswerLocked(worker, *workers_.Find(worker), max);
      std::vector<LeasedTask> tasks;
      if (!wait_for_more) tasks = TakeLocked(worker, max);
      if (!tasks.empty() || !(wait_seconds > 0.0)) {
        deferred.leases.emplace_back(std::move(done), std::move(tasks));
      } else {
        waiters_.push_back(Waiter{worker, max,
                                  Now() + std::min(wait_seconds, options_.max_wait_seconds),
                                  std::move(done), std::move(cancelled)});
      }
    }
  }
  RunDeferred(deferred);
}

StatusOr<std::vector<std::uint64_t>> Scheduler::Heartbeat(
    std::uint64_t worker, const std::vector<std::uint64_t>& tasks) {
  std::lock_guard lock(mutex_);
  const double now = Now();
  if (!workers_.Seen(worker, now)) return NoWorker(worker);
  std::vector<std::uint64_t> cancelled;
  for (const std::uint64_t id : tasks) {
    if (replays_.Heartbeat(id, worker, now)) continue;
    const auto t = tasks_.find(id);
    if (t == tasks_.end()) {
      cancelled.push_back(id);  // removed project, or a generation already finished
      continue;
    }
    TaskSlot& slot = projects_.at(t->second.first)->tasks.slot(t->second.second);
    if (slot.state == TaskSlot::State::kDone) {
      cancelled.push_back(id);  // another worker's result came first
    } else if (slot.state == TaskSlot::State::kLeased && slot.worker == worker) {
      slot.heard = now;
    }
    // Leased to another worker after this one's lease ran out, or queued again: let it run;
    // the first result wins.
  }
  return cancelled;
}

int Scheduler::Release(std::uint64_t worker, const std::vector<std::uint64_t>& tasks) {
  Deferred deferred;
  int released = 0;
  {
    std::lock_guard lock(mutex_);
    for (auto it = waiters_.begin(); it != waiters_.end();) {
      if (it->worker == worker) {
        deferred.leases.emplace_back(std::move(it->done), std::vector<LeasedTask>{});
        it = waiters_.erase(it);
      } else {
        ++it;
      }
    }
    for (const std::uint64_t id : tasks) {
      if (replays_.Release(id, worker)) {
        ++released;
        continue;
      }
      const auto t = tasks_.find(id);
      if (t == tasks_.end()) continue;
      Entry& e = *projects_.at(t->second.first);
      const TaskSlot& slot = e.tasks.slot(t->second.second);
      if (slot.state != TaskSlot::State::kLeased || slot.worker != worker) continue;
      RequeueLocked(e, t->second.second, /*front=*/true);
      ++released;
    }
    if (released > 0) ServeWaitersLocked(deferred);
  }
  RunDeferred(deferred);
  return released;
}

// Results --------------------------------------------------------------------------------------

SubmitSummary Scheduler::Submit(std::uint64_t worker, std::vector<TaskOutcome> results) {
  SubmitSummary summary;
  std::vector<std::shared_ptr<Entry>> complete;
  Deferred deferred;
  {
    std::lock_guard lock(mutex_);
    workers_.Seen(worker, Now());
    ++counters_.submit_calls;
    bool requeued = false;
    for (TaskOutcome& outcome : results) {
      const ReplayJobs::Taken replay =
          replays_.Submit(outcome, worker, options_.max_attempts, deferred.replays);
      if (replay == ReplayJobs::Taken::kRecorded || replay == ReplayJobs::Taken::kChecked) {
        ++summary.accepted;
        counters_.checks += replay == ReplayJobs::Taken::kChecked ? 1 : 0;
      } else if (replay == ReplayJobs::Taken::kLost || replay == ReplayJobs::Taken::kIgnored) {
        ++summary.ignored;
        requeued |= replay == ReplayJobs::Taken::kLost;
      } else if (replay == ReplayJobs::Taken::kRefused) {
        ++summary.refused;
        summary.refusals.push_back(
            fmt::format("task {}: a replay never leased to worker {}", outcome.task_id, worker));
      } else {
        requeued |= AcceptLocked(worker, outcome, summary, complete);
      }
    }
    counters_.accepted += summary.accepted;
    counters_.ignored += summary.ignored;
    counters_.refused += summary.refused;
    // Tasks queued again (refused, or waiting for a second opinion) go to waiting workers now.
    // Otherwise the worker's own long poll, if it has one: a worker asks for more as soon as a
    // task ends and sends the result meanwhile, so its lease call often comes first and finds
    // no room; it is answered here, now that the result has made room, not at the next tick
    // (up to 0.1 s later, while the worker's threads run out of work).
    if (requeued) {
      ServeWaitersLocked(deferred);
    } else {
      ServeWaitersLocked(deferred, worker);
    }
    // (And the tasks taken over from it since its last results, which it is not to start,
    // but those leased to it again since.)
    if (WorkerRecord* w = workers_.Find(worker)) {
      for (const std::uint64_t id : std::exchange(w->handed_over, {})) {
        const auto t = tasks_.find(id);
        const TaskSlot* slot = nullptr;
        if (t != tasks_.end()) slot = &projects_.at(t->second.first)->tasks.slot(t->second.second);
        const bool back = slot && slot->state == TaskSlot::State::kLeased && slot->worker == worker;
        if (!back) summary.handed_over.push_back(id);
      }
    }
  }
  RunDeferred(deferred);
  FinishGenerations(std::move(complete));
  return summary;
}

bool Scheduler::AcceptLocked(std::uint64_t worker, TaskOutcome& outcome, SubmitSummary& summary,
                             std::vector<std::shared_ptr<Entry>>& complete) {
  const auto t = tasks_.find(outcome.task_id);
  if (t == tasks_.end()) {
    ++summary.ignored;
    return false;
  }
  const std::shared_ptr<Entry>& e = projects_.at(t->second.first);
  const int index = t->second.second;
  TaskSlot& slot = e->tasks.slot(index);
  if (slot.state == TaskSlot::State::kDone) {
    ++summary.ignored;
    return false;
  }
  if (!slot.HeldBy(worker)) {
    ++summary.refused;
    summary.refusals.push_back(
        fmt::format("task {}: never leased to worker {}", outcome.task_id, worker));
    return false;
  }
  const std::string problem = ResultProblem(
      outcome, *e->genomes[static_cast<std::size_t>(slot.task.individual)],
      *e->environment_options[static_cast<std::size_t>(slot.task.environment)],
      Now() - slot.first_leased + 5.0);
  if (problem.empty() && options_.verify &&
      !SecondOpinionLocked(*e, index, worker, outcome.result, summary, complete)) {
    ++summary.accepted;  // taken as an opinion; the task waits for another worker's
    return true;
  }
  if (!problem.empty() || !RecordLocked(*e, index, std::move(outcome.result), outcome.wall_seconds)) {
    // Not a result an evaluation gives: evaluated again, up to the attempts allowed.
    const std::string why = problem.empty() ? "unusable" : problem;
    ++summary.refused;
    summary.refusals.push_back(fmt::format("task {}: {}", outcome.task_id, why));
    if (slot.state == TaskSlot::State::kLeased && slot.worker == worker) {
      RequeueLocked(*e, index, /*front=*/false);
    }
    if (LoseAttemptLocked(*e, index, "its results were refused: " + why, worker)) {
      MarkFinishingLocked(e, complete);
    }
    return true;
  }
  FinishLocked(*e, index);
  ++summary.accepted;
  e->tasks.AddWallTime(outcome.wall_seconds);
  if (WorkerRecord* w = workers_.Find(worker)) ++w->done;
  if (CompleteLocked(*e)) MarkFinishingLocked(e, complete);
  return false;
}

bool Scheduler::RecordLocked(Entry& e, int index, EvaluationResult result, double wall_seconds) {
  const Task& task = e.tasks.slot(index).task;
  if (e.streaming) {
    e.early.push_back(Entry::Early{task, std::move(result), wall_seconds, index});
    return true;
  }
  if (!e.project->Record(task, std::move(result))) return false;
  ++e.progress.tasks_finished;
  e.progress.simulating += std::max(0.0, wall_seconds);
  return true;
}

bool Scheduler::CompleteLocked(const Entry& e) {
  return !e.finishing && e.project->GenerationComplete();
}

void Scheduler::DropHoldersLocked(const TaskSlot& slot) {
  if (slot.state == TaskSlot::State::kLeased) workers_.Drop(slot.worker, slot.id);
  if (slot.backup != 0) workers_.Drop(slot.backup, slot.id);  // its copy is no longer wanted
}

void Scheduler::ForgetTasksLocked(const Entry& e, Deferred& deferred) {
  for (const TaskSlot& slot : e.tasks.slots()) {
    tasks_.erase(slot.id);
    DropHoldersLocked(slot);
  }
  ServeWaitersLocked(deferred);
}

void Scheduler::RequeueLocked(Entry& e, int index, bool front) {
  DropHoldersLocked(e.tasks.slot(index));
  e.tasks.Requeue(index, front);
}

void Scheduler::FinishLocked(Entry& e, int index) {
  DropHoldersLocked(e.tasks.slot(index));
  e.tasks.Finish(index);
}

bool Scheduler::SecondOpinionLocked(Entry& e, int index, std::uint64_t worker,
                                    const EvaluationResult& mine, SubmitSummary& summary,
                                    std::vector<std::shared_ptr<Entry>>& complete) {
  TaskSlot& slot = e.tasks.slot(index);
  for (const auto& [other, theirs] : slot.opinions) {
    if (other == worker) return false;  // (its own second word is no second opinion)
    if (SameResult(theirs, mine)) return true;
  }
  if (!slot.opinions.empty()) {
    ++counters_.disagreements;
    summary.disagreements.push_back(fmt::format(
        "task {}: worker {} and worker {} returned different results (fitness {} and {}): one "
        "of them is faulty or hostile; another worker is asked",
        slot.id, slot.opinions.back().first, worker, slot.opinions.back().second.fitness,
        mine.fitness));
  }
  slot.opinions.emplace_back(worker, mine);
  if (slot.state == TaskSlot::State::kLeased && slot.worker == worker) {
    RequeueLocked(e, index, /*front=*/true);
  }
  // One more opinion than the attempts allowed, no two alike: given up.
  if (options_.max_attempts > 0 &&
      static_cast<int>(slot.opinions.size()) > options_.max_attempts &&
      GiveUpLocked(e, index, fmt::format("given up: {} workers returned as many different results",
                                         slot.opinions.size()))) {
    MarkFinishingLocked(projects_.at(e.id), complete);
  }
  return false;
}

bool Scheduler::LoseAttemptLocked(Entry& e, int index, const std::string& why,
                                  std::uint64_t worker) {
  if (!e.tasks.LoseAttempt(index, worker, options_.max_attempts)) return false;
  return GiveUpLocked(
      e, index, fmt::format("given up after {} attempts: {}", e.tasks.slot(index).attempts, why));
}

bool Scheduler::GiveUpLocked(Entry& e, int index, const std::string& why) {
  // A poison task: recorded as failed, with zero fitness, and the project goes on.
  FinishLocked(e, index);
  EvaluationResult failed;
  failed.fitness = 0.0;
  failed.stop_reason = StopReason::kFailed;
  failed.stop_detail = why;
  RecordLocked(e, index, std::move(failed), 0.0);
  ++e.tasks.failed;
  ++counters_.failed;
  return CompleteLocked(e);
}

}  // namespace ero

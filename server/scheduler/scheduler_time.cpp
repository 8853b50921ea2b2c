// The Scheduler's clock: what each Tick does — leases that ran out (and which are charged),
// silent workers forgotten, long polls answered when their wait ends, activity sampled.
#include "server/scheduler/scheduler.h"

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "server/scheduler/scheduler_entry.h"

namespace ero {

// Time -----------------------------------------------------------------------------------------

void Scheduler::Tick() {
  Deferred deferred;
  std::vector<std::shared_ptr<Entry>> complete;
  {
    std::lock_guard lock(mutex_);
    const double now = Now();
    ExpireLeasesLocked(now, complete);
    replays_.Expire(now, options_.lease_seconds, options_.task_timeout, options_.max_attempts,
                    deferred.replays);
    // Silent workers are forgotten (their leases run out on their own); the prefetch's taper
    // shares what is left among the threads of the workers whose leases would not have run
    // out (a dead worker's no longer count once they would).
    workers_.ForgetSilent(now, options_.worker_timeout);
    workers_.CountLive(now, options_.lease_seconds);
    ServeWaitersLocked(deferred);
    // Long polls past their wait answer with nothing; those whose caller has gone, Cancelled.
    for (auto it = waiters_.begin(); it != waiters_.end();) {
      if (it->cancelled && it->cancelled()) {
        deferred.leases.emplace_back(std::move(it->done),
                                     LeaseCancelled());
        it = waiters_.erase(it);
      } else if (it->deadline <= now) {
        deferred.leases.emplace_back(std::move(it->done), std::vector<LeasedTask>{});
        it = waiters_.erase(it);
      } else {
        ++it;
      }
    }
    SampleActivityLocked(now);
  }
  RunDeferred(deferred);
  FinishGenerations(std::move(complete));
}

void Scheduler::ExpireLeasesLocked(double now, std::vector<std::shared_ptr<Entry>>& complete) {
  // The leases that ran out now, and how many each holder lost.
  struct Lost {
    std::shared_ptr<Entry> e;
    int index;
    std::uint64_t holder;
    bool timed_out;
  };
  std::vector<Lost> lost;
  std::map<std::uint64_t, int> lost_by;
  // A worker one of whose leases ran out is gone, or does not hold that task. A live worker's
  // heartbeats name every task it holds, so its leases' due times lie within one heartbeat
  // period of each other: those of the worker due within that period run out with it, in this
  // pass, so that a task leased after its last heartbeat (heard later, due later) is counted
  // with the others and not charged alone. (A live worker's other leases are due a lease
  // period later, not within one heartbeat period.)
  std::set<std::uint64_t> gone;
  for (auto& [id, e] : projects_) {
    for (const TaskSlot& slot : e->tasks.slots()) {
      if (slot.state == TaskSlot::State::kLeased && slot.heard + options_.lease_seconds <= now) {
        gone.insert(slot.worker);
      }
    }
  }
  for (auto& [id, e] : projects_) {
    for (int i = static_cast<int>(e->tasks.slots().size()) - 1; i >= 0; --i) {
      const TaskSlot& slot = e->tasks.slot(i);
      if (slot.state != TaskSlot::State::kLeased) continue;
      const bool timed_out =
          options_.task_timeout > 0.0 && now - slot.leased_at > options_.task_timeout;
      const double due = slot.heard + options_.lease_seconds;
      const bool lost_with_its_worker =
          gone.contains(slot.worker) && due <= now + options_.heartbeat_seconds;
      if (!lost_with_its_worker && !timed_out) continue;
      lost.push_back(Lost{e, i, slot.worker, timed_out});
      if (!timed_out) ++lost_by[slot.worker];
    }
  }
  // Tasks taken over from a gone worker before it heard (Scheduler::TakeOverLocked) were in
  // its hands with these: lost in company too.
  for (auto& [holder, count] : lost_by) {
    const WorkerRecord* w = workers_.Find(holder);
    if (w) count += static_cast<int>(w->handed_over.size());
  }
  for (const Lost& l : lost) {
    RequeueLocked(*l.e, l.index, /*front=*/true);
    ++counters_.expired;
    if (!l.timed_out && lost_by[l.holder] > 1) {
      // A worker gone with several tasks in hand, some perhaps never started: none is
      // charged; each is evaluated alone from now on, where losing it is its own doing.
      l.e->tasks.slot(l.index).suspect = true;
      ++counters_.suspects;
      continue;
    }
    const std::string why = l.timed_out
                                ? fmt::format("evaluation took over {:g} s", options_.task_timeout)
                                : "its lease ran out (the worker crashed, hung or was cut off)";
    if (LoseAttemptLocked(*l.e, l.index, why, l.holder)) MarkFinishingLocked(l.e, complete);
  }
}

void Scheduler::SampleActivityLocked(double now) {
  // Halved when it grows past 100 000 samples.
  if (last_sample_ >= 0.0 && now - last_sample_ < 1.0) return;
  last_sample_ = now;
  for (auto& [id, e] : projects_) {
    if (e->state != v1::PROJECT_RUNNING && e->state != v1::PROJECT_PAUSED) continue;
    v1::ActivitySample sample;
    sample.set_seconds(now - e->submitted);
    sample.set_in_flight(static_cast<std::uint32_t>(e->tasks.in_flight()));
    sample.set_queued(static_cast<std::uint32_t>(e->tasks.queue().size()));
    std::vector<v1::ActivitySample>& activity = e->progress.activity;
    activity.push_back(sample);
    if (activity.size() > 100000) {
      std::vector<v1::ActivitySample> half;
      for (std::size_t i = 0; i < activity.size(); i += 2) half.push_back(activity[i]);
      activity = std::move(half);
    }
  }
}

}  // namespace ero

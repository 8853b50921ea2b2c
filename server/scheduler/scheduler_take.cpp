// What a lease call gives a worker (thesis 2.3.1): its room (its threads and the prefetch, with
// the prefetch's taper), replays first, then queued tasks by the lease policy (fair share between
// projects, longest first, ready tasks from the back, suspects alone), else a task waiting on
// another worker taken over (a hand-over), else a straggler's copy. The calls themselves, long
// polls and results are in scheduler_leases.cpp.
#include <algorithm>
#include <optional>
#include <utility>
#include <vector>

#include "server/scheduler/lease_policy.h"
#include "server/scheduler/scheduler.h"
#include "server/scheduler/scheduler_entry.h"

namespace ero {

std::vector<LeasedTask> Scheduler::TakeLocked(std::uint64_t worker, int max_tasks) {
  std::vector<LeasedTask> leased;
  const double now = Now();
  const WorkerRecord& w = *workers_.Find(worker);
  const int room = RoomLocked(worker, w);
  max_tasks = std::min(max_tasks, room);
  // A worker evaluating a suspect (task_table.h) gets nothing more until it is done with it:
  // losing the suspect must be its own doing, not lost in company again.
  if (HoldsSuspectLocked(w)) max_tasks = 0;
  // Replays first: someone is waiting for each.
  while (static_cast<int>(leased.size()) < max_tasks) {
    std::optional<LeasedTask> replay = replays_.Take(worker, now);
    if (!replay) break;
    leased.push_back(*std::move(replay));
  }
  const bool holds_nothing = w.tasks.empty() && replays_.HeldBy(worker) == 0;
  // (Its idle threads when it called: the replays just taken are among its tasks now.)
  const int idle_before = IdleThreadsLocked(worker, w) + static_cast<int>(leased.size());
  while (static_cast<int>(leased.size()) < max_tasks) {
    const bool alone = leased.empty() && holds_nothing;
    // The tasks beyond one per idle thread are for its ready places (ReadyFromBackLocked).
    const bool ready_place = static_cast<int>(leased.size()) >= std::max(0, idle_before);
    bool suspect = false;
    std::optional<LeasedTask> task =
        TakeQueuedLocked(worker, now, alone, ready_place, holds_nothing, &suspect);
    if (!task) break;
    leased.push_back(*std::move(task));
    if (suspect) break;  // a suspect goes alone
  }
  if (leased.empty() && options_.hand_over && !options_.verify && !AnyQueuedLocked()) {
    // Nothing queued anywhere: a task waiting on another worker for each idle thread.
    const int idle = std::min(max_tasks, IdleThreadsLocked(worker, w));
    while (static_cast<int>(leased.size()) < idle) {
      std::optional<LeasedTask> task = TakeOverLocked(worker, now);
      if (!task) break;
      leased.push_back(*std::move(task));
    }
  }
  if (leased.empty() && room > 0 && options_.backups && !options_.verify) {
    // Nothing queued anywhere: a copy of the straggler that has run longest past its due.
    std::optional<LeasedTask> copy = TakeBackupLocked(worker, now);
    if (copy) leased.push_back(*std::move(copy));
  }
  return leased;
}

int Scheduler::IdleThreadsLocked(std::uint64_t worker, const WorkerRecord& w) const {
  return w.threads - static_cast<int>(w.tasks.size()) - replays_.HeldBy(worker);
}

int Scheduler::RoomLocked(std::uint64_t worker, const WorkerRecord& w) const {
  // No more than its threads and a little prefetch in its hands at once.
  return std::max(0, IdleThreadsLocked(worker, w) + PrefetchLocked(w));
}

int Scheduler::PrefetchLocked(const WorkerRecord& w) const {
  if (!options_.taper_prefetch) return options_.prefetch;
  const Unleased u = UnleasedLocked();
  // Its share of them, by its threads against the live pool's.
  const long share =
      (u.queued + u.coming) * w.threads / std::max<long>(w.threads, workers_.live_threads());
  return static_cast<int>(std::min<long>(options_.prefetch, share));
}

bool Scheduler::HoldsSuspectLocked(const WorkerRecord& w) const {
  for (const std::uint64_t id : w.tasks) {
    const auto t = tasks_.find(id);
    if (t == tasks_.end()) continue;
    if (projects_.at(t->second.first)->tasks.slot(t->second.second).suspect) return true;
  }
  return false;
}

int Scheduler::QueuedIndexLocked(const Entry& e, std::uint64_t worker, bool alone,
                                 bool from_back) const {
  const std::deque<int>& queue = e.tasks.queue();
  for (std::size_t k = 0; k < queue.size(); ++k) {
    const std::size_t i = from_back ? queue.size() - 1 - k : k;
    const TaskSlot& s = e.tasks.slots()[static_cast<std::size_t>(queue[i])];
    if (s.suspect && !alone) continue;
    if (options_.verify && std::any_of(s.opinions.begin(), s.opinions.end(),
                                       [&](const auto& o) { return o.first == worker; })) {
      continue;
    }
    return static_cast<int>(i);
  }
  return -1;
}

bool Scheduler::ReadyFromBackLocked(const Entry& e, bool held_nothing) const {
  // A worker that holds nothing (at a generation's start) runs one task per thread now and the
  // rest later: those it holds ready come from the back of the queue, the shortest predicted
  // (task_order.h), so that the longest start at once on as many workers as there are
  // (docs/performance.md, "Generation boundaries"). While `e`'s generation is streamed, a
  // worker answered for its idle threads alone (Options::idle_first) fills its ready places in
  // its next call: from the back too.
  return held_nothing || (options_.idle_first && e.streaming && e.coming > 0);
}

std::optional<LeasedTask> Scheduler::TakeQueuedLocked(std::uint64_t worker, double now, bool alone,
                                                      bool ready_place, bool held_nothing,
                                                      bool* suspect) {
  std::vector<Entry*> candidates;
  std::vector<int> positions;
  std::vector<ProjectLoad> loads;
  for (const auto& [id, e] : projects_) {
    // (A generation being finished has tasks to lease only while it is streamed.)
    if (!e->leasing() || e->tasks.queue().empty()) continue;
    const int at =
        QueuedIndexLocked(*e, worker, alone, ready_place && ReadyFromBackLocked(*e, held_nothing));
    if (at < 0) continue;
    candidates.push_back(e.get());
    positions.push_back(at);
    loads.push_back(ProjectLoad{e->tasks.in_flight(), e->last_served});
  }
  const int pick = FairPick(loads);
  if (pick < 0) return std::nullopt;
  Entry& e = *candidates[static_cast<std::size_t>(pick)];
  e.last_served = ++lease_sequence_;
  TaskSlot& slot =
      e.tasks.slot(e.tasks.Lease(positions[static_cast<std::size_t>(pick)], worker, now));
  slot.lease_order = lease_sequence_;
  *suspect = slot.suspect;
  workers_.Hold(worker, slot.id);
  ++counters_.leased;
  return LeasedTaskLocked(e, slot);
}

std::optional<LeasedTask> Scheduler::TakeBackupLocked(std::uint64_t worker, double now) {
  std::vector<std::pair<Entry*, int>> slots;
  std::vector<LeasedTaskView> views;
  for (const auto& [id, e] : projects_) {
    if (e->state != v1::PROJECT_RUNNING || e->finishing || !e->tasks.queue().empty()) continue;
    const double mean = e->tasks.MeanWallTime();
    const double due = std::max(options_.backup_min_seconds, options_.backup_factor * mean);
    for (int i = 0; i < static_cast<int>(e->tasks.slots().size()); ++i) {
      const TaskSlot& s = e->tasks.slot(i);
      // Only tasks StragglerPick could choose (the rest would be passed over there): at a
      // generation's end every lease call scans the whole generation.
      if (s.state != TaskSlot::State::kLeased || s.backup != 0 || s.attempts > 0 ||
          now - s.leased_at <= due) {
        continue;
      }
      slots.emplace_back(e.get(), i);
      views.push_back(LeasedTaskView{s.leased_at, s.heard, s.worker, s.backup != 0, s.attempts, mean});
    }
  }
  const int pick = StragglerPick(
      views, worker, now,
      BackupPolicy{options_.backup_factor, options_.backup_min_seconds, options_.heartbeat_seconds});
  if (pick < 0) return std::nullopt;
  auto [owner, index] = slots[static_cast<std::size_t>(pick)];
  owner->tasks.LeaseBackup(index, worker);
  workers_.Hold(worker, owner->tasks.slot(index).id);  // a copy counts against its room
  ++counters_.backups;
  return LeasedTaskLocked(*owner, owner->tasks.slot(index));
}

std::optional<LeasedTask> Scheduler::TakeOverLocked(std::uint64_t worker, double now) {
  const auto [from, waiting] = workers_.MostWaiting(worker);
  if (waiting <= 0) return std::nullopt;
  // Its tasks leased last, as many as wait behind its threads (it starts them in the order they
  // came): the last of them that is still its own and may go to another worker.
  struct Held {
    std::uint64_t order = 0;
    Entry* entry = nullptr;
    int index = 0;
  };
  std::vector<Held> held;
  for (const std::uint64_t id : workers_.Find(from)->tasks) {
    const auto t = tasks_.find(id);
    if (t == tasks_.end()) continue;
    Entry& e = *projects_.at(t->second.first);
    held.push_back({e.tasks.slot(t->second.second).lease_order, &e, t->second.second});
  }
  std::sort(held.begin(), held.end(),
            [](const Held& a, const Held& b) { return a.order > b.order; });
  held.resize(std::min(held.size(), static_cast<std::size_t>(waiting)));
  for (const Held& h : held) {
    TaskSlot& s = h.entry->tasks.slot(h.index);
    if (!h.entry->leasing() || s.state != TaskSlot::State::kLeased || s.worker != from || s.suspect ||
        s.backup != 0) {
      continue;
    }
    h.entry->tasks.HandOver(h.index, worker, now);
    s.lease_order = ++lease_sequence_;
    workers_.Drop(from, s.id);
    workers_.Hold(worker, s.id);
    workers_.Find(from)->handed_over.push_back(s.id);  // told in the answer to its next results
    ++counters_.handed_over;
    return LeasedTaskLocked(*h.entry, s);
  }
  return std::nullopt;
}

LeasedTask Scheduler::LeasedTaskLocked(const Entry& e, const TaskSlot& slot) const {
  LeasedTask t;
  t.task_id = slot.id;
  t.project_id = e.id;
  t.task = slot.task;
  t.shared_genome = e.genomes[static_cast<std::size_t>(slot.task.individual)];
  t.options = e.environment_options[static_cast<std::size_t>(slot.task.environment)];
  t.evaluation = e.environment_wire[static_cast<std::size_t>(slot.task.environment)];
  return t;
}

}  // namespace ero

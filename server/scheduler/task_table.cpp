#include "server/scheduler/task_table.h"

#include <algorithm>

namespace ero {

bool TaskSlot::HeldBy(std::uint64_t w) const {
  return std::find(holders.begin(), holders.end(), w) != holders.end();
}

void TaskTable::Reset(const std::vector<Task>& tasks, std::uint64_t& next_id,
                      const std::vector<int>& order) {
  Clear();
  for (const Task& task : tasks) {
    TaskSlot slot;
    slot.id = next_id++;
    slot.task = task;
    if (order.size() != tasks.size()) queue_.push_back(static_cast<int>(slots_.size()));
    slots_.push_back(std::move(slot));
  }
  if (order.size() == tasks.size()) queue_.assign(order.begin(), order.end());
  // (Every slot's cost is 0 here, so the queue is in order of cost.)
}

int TaskTable::Add(const Task& task, std::uint64_t& next_id, double cost) {
  TaskSlot slot;
  slot.id = next_id++;
  slot.task = task;
  slot.cost = cost;
  const int index = static_cast<int>(slots_.size());
  slots_.push_back(std::move(slot));
  // After the last slot of no lower cost, so that ties keep their order: the place a walk from
  // the back finds (a linear walk made a generation of 10 000 an O(n²) insert under the
  // scheduler's lock). The queue is a few runs, each in order of cost: a run whose first (its
  // costliest) slot is of lower cost is passed whole, as the walk would, and the place is found
  // in the first that is not by bisection.
  const auto lower = [&](int i) { return slots_[static_cast<std::size_t>(i)].cost < cost; };
  std::size_t end = queue_.size();
  std::size_t at = 0;  // before everything when every slot is of lower cost
  for (std::size_t r = run_starts_.size() + 1; r-- > 0;) {
    const std::size_t start = r == 0 ? 0 : run_starts_[r - 1];
    if (start == end) continue;
    if (lower(queue_[start])) {
      end = start;
      continue;
    }
    const auto first = queue_.begin() + static_cast<std::ptrdiff_t>(start);
    const auto last = queue_.begin() + static_cast<std::ptrdiff_t>(end);
    at = static_cast<std::size_t>(
        std::partition_point(first, last, [&](int i) { return !lower(i); }) - queue_.begin());
    break;
  }
  // It joins the run before `at` (or the first): the runs from `at` on start one later.
  queue_.insert(queue_.begin() + static_cast<std::ptrdiff_t>(at), index);
  for (std::size_t& start : run_starts_) start += start >= at ? 1 : 0;
  return index;
}

void TaskTable::Clear() {
  slots_.clear();
  queue_.clear();
  run_starts_.clear();
  in_flight_ = 0;
  generation_start = -1.0;
  wall_sum_ = 0.0;
  wall_count_ = 0;
  failed = 0;
}

int TaskTable::Lease(int at, std::uint64_t worker, double now) {
  const int index = queue_[static_cast<std::size_t>(at)];
  EraseAt(static_cast<std::size_t>(at));
  TaskSlot& s = slot(index);
  s.state = TaskSlot::State::kLeased;
  s.worker = worker;
  s.leased_at = now;
  s.heard = now;
  s.backup = 0;
  if (s.first_leased < 0.0) s.first_leased = now;
  if (!s.HeldBy(worker)) s.holders.push_back(worker);
  ++in_flight_;
  if (generation_start < 0.0) generation_start = now;
  return index;
}

std::uint64_t TaskTable::HandOver(int index, std::uint64_t worker, double now) {
  TaskSlot& s = slot(index);
  const std::uint64_t holder = s.worker;
  s.worker = worker;
  s.leased_at = now;
  s.heard = now;
  if (!s.HeldBy(worker)) s.holders.push_back(worker);
  return holder;
}

void TaskTable::LeaseBackup(int index, std::uint64_t worker) {
  TaskSlot& s = slot(index);
  s.backup = worker;
  if (!s.HeldBy(worker)) s.holders.push_back(worker);
}

std::uint64_t TaskTable::TakeOff(int index) {
  TaskSlot& s = slot(index);
  if (s.state == TaskSlot::State::kLeased) {
    --in_flight_;
    return s.worker;
  }
  if (s.state == TaskSlot::State::kQueued) {
    const auto at = std::find(queue_.begin(), queue_.end(), index);
    if (at != queue_.end()) EraseAt(static_cast<std::size_t>(at - queue_.begin()));
  }
  return 0;
}

void TaskTable::EraseAt(std::size_t at) {
  queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(at));
  // The runs after it start one earlier; a run left empty is no more.
  std::size_t previous = 0;
  std::size_t kept = 0;
  for (std::size_t start : run_starts_) {
    if (start > at) --start;
    if (start == previous || start >= queue_.size()) continue;
    run_starts_[kept++] = previous = start;
  }
  run_starts_.resize(kept);
}

std::uint64_t TaskTable::Requeue(int index, bool front) {
  const std::uint64_t holder = TakeOff(index);
  TaskSlot& s = slot(index);
  s.state = TaskSlot::State::kQueued;
  s.backup = 0;
  // First or last in line: a run of its own unless it keeps the order of the run it joins.
  if (front) {
    const bool own = !queue_.empty() && s.cost < slot(queue_.front()).cost;
    for (std::size_t& start : run_starts_) ++start;
    if (own) run_starts_.insert(run_starts_.begin(), 1);
    queue_.push_front(index);
  } else {
    if (!queue_.empty() && s.cost > slot(queue_.back()).cost) run_starts_.push_back(queue_.size());
    queue_.push_back(index);
  }
  return holder;
}

std::uint64_t TaskTable::Finish(int index) {
  const std::uint64_t holder = TakeOff(index);
  slot(index).state = TaskSlot::State::kDone;
  return holder;
}

bool TaskTable::LoseAttempt(int index, std::uint64_t worker, int max_attempts) {
  TaskSlot& s = slot(index);
  if (std::find(s.losers.begin(), s.losers.end(), worker) != s.losers.end()) return false;
  s.losers.push_back(worker);
  ++s.attempts;
  return max_attempts > 0 && s.attempts >= max_attempts;
}

int TaskTable::QueuedFor(std::uint64_t worker) const {
  for (std::size_t i = 0; i < queue_.size(); ++i) {
    const TaskSlot& s = slots_[static_cast<std::size_t>(queue_[i])];
    const bool gave = std::any_of(s.opinions.begin(), s.opinions.end(),
                                  [&](const auto& o) { return o.first == worker; });
    if (!gave) return static_cast<int>(i);
  }
  return -1;
}

std::set<std::uint64_t> TaskTable::Holders() const {
  std::set<std::uint64_t> workers;
  for (const TaskSlot& s : slots_) {
    if (s.state == TaskSlot::State::kLeased) workers.insert(s.worker);
  }
  return workers;
}

void TaskTable::AddWallTime(double seconds) {
  wall_sum_ += std::max(0.0, seconds);
  ++wall_count_;
}

}  // namespace ero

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
  // After the last slot of no lower cost, so that ties keep their order: the place a scan
  // from the back finds (a linear scan made a generation of 10 000 an O(n²) insert under the
  // scheduler's lock). Only the out-of-order ends are scanned; the middle, in order of cost, is
  // bisected.
  const auto lower = [&](int i) { return slots_[static_cast<std::size_t>(i)].cost < cost; };
  const auto middle = queue_.begin() + static_cast<std::ptrdiff_t>(unordered_front_);
  const auto back = queue_.end() - static_cast<std::ptrdiff_t>(unordered_back_);
  auto at = queue_.end();
  while (at != back && lower(*std::prev(at))) --at;
  if (at == back) {
    at = std::partition_point(middle, back, [&](int i) { return !lower(i); });
    if (at == middle) {
      while (at != queue_.begin() && lower(*std::prev(at))) --at;
    }
  }
  // Into an end, one more slot out of order there; into the middle, in its order.
  if (at > back) ++unordered_back_;
  if (at < middle) ++unordered_front_;
  queue_.insert(at, index);
  return index;
}

void TaskTable::Clear() {
  slots_.clear();
  queue_.clear();
  unordered_front_ = 0;
  unordered_back_ = 0;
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
  if (at < unordered_front_) {
    --unordered_front_;
  } else if (at >= queue_.size() - unordered_back_) {
    --unordered_back_;
  }
  queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(at));
}

std::uint64_t TaskTable::Requeue(int index, bool front) {
  const std::uint64_t holder = TakeOff(index);
  TaskSlot& s = slot(index);
  s.state = TaskSlot::State::kQueued;
  s.backup = 0;
  // Out of its place unless the ordered middle reaches that end and it keeps the order there.
  if (front) {
    const bool ordered = unordered_front_ == 0 &&
                         (queue_.size() == unordered_back_ || s.cost >= slot(queue_.front()).cost);
    if (!ordered) ++unordered_front_;
    queue_.push_front(index);
  } else {
    const bool ordered = unordered_back_ == 0 &&
                         (queue_.size() == unordered_front_ || s.cost <= slot(queue_.back()).cost);
    if (!ordered) ++unordered_back_;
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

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
  // After the last slot of no lower cost, so that ties keep their order. While the queue is in
  // order of cost (as a streamed generation's is, but after a task requeued out of its place)
  // that is the first slot of lower cost, found by bisection: a linear scan made a generation of
  // 10 000 an O(n²) insert under the scheduler's lock.
  const auto lower = [&](int i) { return slots_[static_cast<std::size_t>(i)].cost < cost; };
  auto at = queue_.end();
  if (queue_.empty()) in_cost_order_ = true;
  if (in_cost_order_) {
    at = std::partition_point(queue_.begin(), queue_.end(), [&](int i) { return !lower(i); });
  } else {
    while (at != queue_.begin() && lower(*std::prev(at))) --at;
  }
  queue_.insert(at, index);
  return index;
}

void TaskTable::Clear() {
  slots_.clear();
  queue_.clear();
  in_cost_order_ = true;
  in_flight_ = 0;
  generation_start = -1.0;
  wall_sum_ = 0.0;
  wall_count_ = 0;
  failed = 0;
}

int TaskTable::Lease(int at, std::uint64_t worker, double now) {
  const int index = queue_[static_cast<std::size_t>(at)];
  queue_.erase(queue_.begin() + at);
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
    queue_.erase(std::remove(queue_.begin(), queue_.end(), index), queue_.end());
  }
  return 0;
}

std::uint64_t TaskTable::Requeue(int index, bool front) {
  const std::uint64_t holder = TakeOff(index);
  TaskSlot& s = slot(index);
  s.state = TaskSlot::State::kQueued;
  s.backup = 0;
  if (queue_.empty()) {
    in_cost_order_ = true;
  } else {
    const double next = slot(front ? queue_.front() : queue_.back()).cost;
    in_cost_order_ = in_cost_order_ && (front ? s.cost >= next : s.cost <= next);
  }
  if (front) {
    queue_.push_front(index);
  } else {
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

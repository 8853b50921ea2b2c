#include "server/scheduler/worker_registry.h"

#include <algorithm>

namespace ero {

std::uint64_t WorkerRegistry::Register(const std::string& name, int threads, double now) {
  const std::uint64_t id = next_++;
  WorkerRecord& w = workers_[id];
  w.name = name;
  w.threads = std::clamp(threads, 1, 4096);
  live_threads_ += w.threads;
  w.registered = w.last_seen = now;
  return id;
}

WorkerRecord* WorkerRegistry::Find(std::uint64_t worker) {
  const auto it = workers_.find(worker);
  return it == workers_.end() ? nullptr : &it->second;
}

const WorkerRecord* WorkerRegistry::Find(std::uint64_t worker) const {
  const auto it = workers_.find(worker);
  return it == workers_.end() ? nullptr : &it->second;
}

bool WorkerRegistry::Seen(std::uint64_t worker, double now) {
  WorkerRecord* w = Find(worker);
  if (w) w->last_seen = now;
  return w != nullptr;
}

void WorkerRegistry::Hold(std::uint64_t worker, std::uint64_t task) {
  if (WorkerRecord* w = Find(worker)) w->tasks.insert(task);
}

void WorkerRegistry::Drop(std::uint64_t worker, std::uint64_t task) {
  if (WorkerRecord* w = Find(worker)) w->tasks.erase(task);
}

std::pair<std::uint64_t, int> WorkerRegistry::MostWaiting(std::uint64_t except) const {
  std::pair<std::uint64_t, int> most{0, 0};
  for (const auto& [id, w] : workers_) {
    const int waiting = static_cast<int>(w.tasks.size()) - w.threads;
    if (id != except && waiting > most.second) most = {id, waiting};
  }
  return most;
}

void WorkerRegistry::ForgetSilent(double now, double timeout) {
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (now - it->second.last_seen <= timeout) {
      ++it;
      continue;
    }
    it = workers_.erase(it);
  }
}

void WorkerRegistry::CountLive(double now, double window) {
  live_threads_ = 0;
  for (const auto& [id, w] : workers_) {
    if (now - w.last_seen <= window) live_threads_ += w.threads;
  }
}

std::vector<v1::WorkerInfo> WorkerRegistry::Infos(
    double now, const std::function<int(std::uint64_t)>& replays_held) const {
  std::vector<v1::WorkerInfo> list;
  for (const auto& [id, w] : workers_) {
    v1::WorkerInfo info;
    info.set_id(id);
    info.set_name(w.name);
    info.set_threads(static_cast<std::uint32_t>(w.threads));
    info.set_tasks_in_flight(static_cast<std::uint32_t>(w.tasks.size()) +
                             static_cast<std::uint32_t>(replays_held(id)));
    info.set_tasks_done(static_cast<std::uint64_t>(w.done));
    info.set_connected_seconds(now - w.registered);
    info.set_idle_seconds(now - w.last_seen);
    list.push_back(std::move(info));
  }
  return list;
}

}  // namespace ero

// The workers a scheduler knows (thesis 2.3): each one's name, declared threads, when it was last
// heard of, how many tasks it finished, and the tasks it holds now. Workers that stay silent past
// a timeout are forgotten (their leases run out on their own, in the task tables).
//
// Not thread-safe: the Scheduler holds its lock around every call.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "ero/v1/service.pb.h"

namespace ero {

// The tasks a worker holds, in order of id: a handful (its threads and 2 ready), kept in one
// sorted vector rather than a std::set's node per task (an allocation per lease and a free per
// result, under the scheduler's lock).
class HeldTasks {
 public:
  void insert(std::uint64_t id) {
    const auto at = std::lower_bound(ids_.begin(), ids_.end(), id);
    if (at == ids_.end() || *at != id) ids_.insert(at, id);
  }
  void erase(std::uint64_t id) {
    const auto at = std::lower_bound(ids_.begin(), ids_.end(), id);
    if (at != ids_.end() && *at == id) ids_.erase(at);
  }
  std::size_t size() const { return ids_.size(); }
  bool empty() const { return ids_.empty(); }
  std::vector<std::uint64_t>::const_iterator begin() const { return ids_.begin(); }
  std::vector<std::uint64_t>::const_iterator end() const { return ids_.end(); }

 private:
  std::vector<std::uint64_t> ids_;
};

struct WorkerRecord {
  std::string name;
  int threads = 1;
  double registered = 0.0;
  double last_seen = 0.0;
  long done = 0;
  HeldTasks tasks;  // leased now
  std::vector<std::uint64_t> handed_over;  // taken over from it, not yet told
};

class WorkerRegistry {
 public:
  // Ids from `first_id` on.
  explicit WorkerRegistry(std::uint64_t first_id = 1) : next_(first_id) {}

  // A new worker; `threads` is clamped to [1, 4096]. Returns its id (first_id, first_id + 1, ...).
  std::uint64_t Register(const std::string& name, int threads, double now);
  // The worker, or nullptr when unknown (never registered, or forgotten).
  WorkerRecord* Find(std::uint64_t worker);
  const WorkerRecord* Find(std::uint64_t worker) const;
  // Heard from `worker` now; false when it is unknown.
  bool Seen(std::uint64_t worker, double now);
  // `task` is in (out of) `worker`'s hands; nothing for an unknown worker.
  void Hold(std::uint64_t worker, std::uint64_t task);
  void Drop(std::uint64_t worker, std::uint64_t task);
  // The threads of the workers alive as of the last CountLive (heard within its window), and of
  // those registered since.
  long live_threads() const { return live_threads_; }
  // The worker other than `except` holding the most tasks beyond its threads (waiting: the
  // last it was leased), and how many; 0 when none holds more than its threads.
  std::pair<std::uint64_t, int> MostWaiting(std::uint64_t except) const;
  // Forgets every worker not heard of for more than `timeout` seconds.
  void ForgetSilent(double now, double timeout);
  // Counts the threads of the workers heard of within the last `window` seconds.
  void CountLive(double now, double window);
  // Every worker, for `ero workers`; `replays_held(id)` adds the replay tasks each holds.
  std::vector<v1::WorkerInfo> Infos(double now,
                                    const std::function<int(std::uint64_t)>& replays_held) const;

 private:
  std::map<std::uint64_t, WorkerRecord> workers_;
  std::uint64_t next_;
  long live_threads_ = 0;
};

}  // namespace ero

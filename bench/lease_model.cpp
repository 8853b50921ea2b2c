#include "bench/lease_model.h"

#include <algorithm>
#include <cstddef>
#include <deque>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <tuple>

namespace ero::bench {
namespace {

class Model {
 public:
  Model(const std::vector<QueuedTask>& tasks, int workers, double latency, Policy policy)
      : tasks_(tasks), latency_(latency), policy_(policy),
        pool_(static_cast<std::size_t>(workers)), arriving_(pool_.size()),
        done_(tasks.size(), -1.0) {
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      if (tasks[i].queued <= 0.0) {
        queue_.insert(i);
      } else {
        events_.emplace(tasks[i].queued, static_cast<int>(i), kQueued);
        ++coming_;
      }
    }
  }

  double Run(Idle* idle) {
    for (int w = 0; w < Workers(); ++w) Call(w, 0.0);
    while (!events_.empty()) {
      const auto [now, w, kind] = events_.top();
      events_.pop();
      if (kind == kQueued) {
        queue_.insert(static_cast<std::size_t>(w));
        --coming_;
        // The long polls waiting at the server are answered in the order they came
        // (ServeWaitersLocked): one that would get less than its room while more is coming
        // holds up those behind it.
        std::vector<int> waiting;
        for (int v = 0; v < Workers(); ++v) {
          if (pool_[static_cast<std::size_t>(v)].polled >= 0.0) waiting.push_back(v);
        }
        std::stable_sort(waiting.begin(), waiting.end(), [this](int a, int b) {
          return pool_[static_cast<std::size_t>(a)].polled <
                 pool_[static_cast<std::size_t>(b)].polled;
        });
        for (int v : waiting) {
          if (queue_.empty()) break;
          if (Call(v, now, /*at_server=*/true) == Answer::kMoreToCome) break;
        }
        continue;
      }
      Worker& k = pool_[static_cast<std::size_t>(w)];
      if (kind == kEnding) {
        // (Of its running task, if that is the one it foresees: not an earlier one's.)
        if (k.busy_until >= 0.0 && k.busy_until - latency_ <= now + 1e-12 &&
            tasks_[k.running].runs_to_end) {
          k.ending = true;
        }
        Call(w, now);
        continue;
      }
      if (kind == kLeased) {
        k.calling = false;
        for (std::size_t t : arriving_[static_cast<std::size_t>(w)]) k.ready.push_back(t);
        arriving_[static_cast<std::size_t>(w)].clear();
      } else {
        k.busy_until = -1.0;
        k.ending = false;
        if (done_[k.running] < 0.0) {
          done_[k.running] = now;
          k.last_counted = now;
        }
        // The answer to this result tells it of the tasks taken over from it so far.
        for (auto& [task, taken] : k.taken) {
          if (taken.at <= now) taken.heard = std::min(taken.heard, now + latency_);
        }
      }
      StartNext(w, now);
      Call(w, now);
      // Idle workers whose calls found the queue empty wait for the next task queued; with
      // hand-overs they ask again whenever a task ends.
      if (policy_.hand_over && kind == kEnded && queue_.empty() && coming_ == 0) {
        for (int v = 0; v < Workers(); ++v) Call(v, now);
      }
    }
    const double end = done_.empty() ? 0.0 : *std::max_element(done_.begin(), done_.end());
    if (idle != nullptr) {
      *idle = Idle{};
      double work = 0.0;
      for (const QueuedTask& t : tasks_) work += t.seconds;
      for (const Worker& k : pool_) {
        idle->start += k.first_start < 0.0 ? end : k.first_start;
        idle->tail += k.last_counted < 0.0 ? 0.0 : end - k.last_counted;
      }
      idle->between = static_cast<double>(pool_.size()) * end - work - idle->start - idle->tail;
    }
    return end;
  }

 private:
  enum Kind { kEnded = 0, kLeased = 1, kQueued = 2, kEnding = 3 };
  struct Worker {
    std::deque<std::size_t> ready;  // positions in tasks_, leased and not started
    double busy_until = -1.0;       // < 0: idle
    double first_start = -1.0;      // < 0: nothing started yet
    double last_counted = -1.0;     // the end of its last task whose result counted; < 0: none
    std::size_t running = 0;
    bool calling = false;
    double polled = -1.0;  // when its long poll left it, while one waits at the server; or < 0
    bool ending = false;  // its running task ends within a round trip (Policy::ends_foreseen)
    struct Taken {
      double at = 0.0;
      double heard = std::numeric_limits<double>::infinity();
    };
    std::map<std::size_t, Taken> taken;  // taken over from it: when, and when it hears of it
  };

  int Workers() const { return static_cast<int>(pool_.size()); }

  // The ready places `k` may fill now.
  int Prefetch() const {
    if (!policy_.taper) return policy_.prefetch;
    return std::min(policy_.prefetch, static_cast<int>((queue_.size() + coming_) / pool_.size()));
  }

  // 1 when worker `w`'s thread is idle, or ends within a round trip (Policy::ends_foreseen),
  // with no task in hand for it; else 0.
  int IdleThreads(int w) const {
    const Worker& k = pool_[static_cast<std::size_t>(w)];
    return (k.busy_until < 0.0 || k.ending) && k.ready.empty() ? 1 : 0;
  }

  enum class Answer { kTasks, kNoRoom, kNothingQueued, kMoreToCome };

  // A worker with room and no call under way calls; the server takes the tasks when the call
  // arrives, modelled at its start. `at_server`: the server, at `now`, answers the call that
  // the worker left waiting there (its long poll), which then takes half a round trip back.
  Answer Call(int w, double now, bool at_server = false) {
    Worker& k = pool_[static_cast<std::size_t>(w)];
    const int held =
        static_cast<int>(k.ready.size()) + (k.busy_until >= 0.0 && !k.ending ? 1 : 0);
    const int room = 1 + Prefetch() - held;
    if (k.calling || room <= 0) return Answer::kNoRoom;
    // (Its long poll: sent now, unless one is waiting at the server already.)
    if (!at_server && k.polled < 0.0) k.polled = now;
    if (queue_.empty()) {
      if (policy_.hand_over && coming_ == 0 && held == 0) TakeOver(w, now);
      return Answer::kNothingQueued;
    }
    // While more is coming, a call is answered only in full, or with 32 at least, or, with
    // idle_first, with a task for its idle thread (Scheduler::WholeAnswerLocked).
    const int idle = IdleThreads(w);
    if (coming_ > 0 && static_cast<int>(queue_.size()) < std::min(room, 32) &&
        !(policy_.idle_first && idle > 0)) {
      return Answer::kMoreToCome;
    }
    std::vector<std::size_t>& got = arriving_[static_cast<std::size_t>(w)];
    // Its ready places from the back when it holds nothing, or, with idle_first, while more is
    // coming (Scheduler::TakeLocked).
    const bool ready_back =
        policy_.ready_from_back && (held == 0 || (policy_.idle_first && coming_ > 0));
    for (int i = 0; i < room && !queue_.empty(); ++i) {
      const bool back = ready_back && i >= idle;
      const auto it = back ? std::prev(queue_.end()) : queue_.begin();
      got.push_back(*it);
      queue_.erase(it);
    }
    k.calling = true;
    const double answered =
        at_server && k.polled >= 0.0 ? std::max(now, k.polled + latency_ / 2) + latency_ / 2
                                     : now + latency_;
    k.polled = -1.0;
    events_.emplace(answered, w, kLeased);
    return Answer::kTasks;
  }

  // The tasks worker `v` holds waiting (those still on their way to it included) that were not
  // taken over, the last leased first.
  std::vector<std::size_t> Waiting(int v) const {
    const Worker& k = pool_[static_cast<std::size_t>(v)];
    std::vector<std::size_t> waiting;
    const std::vector<std::size_t>& coming = arriving_[static_cast<std::size_t>(v)];
    for (auto t = coming.rbegin(); t != coming.rend(); ++t) {
      if (!k.taken.count(*t)) waiting.push_back(*t);
    }
    for (auto t = k.ready.rbegin(); t != k.ready.rend(); ++t) {
      if (!k.taken.count(*t)) waiting.push_back(*t);
    }
    return waiting;
  }

  // Idle `w` takes over the last task of the worker holding the most waiting, if any. The
  // holder hears of it in the answer to its next result; a task it reaches before then it runs
  // as well (StartNext).
  void TakeOver(int w, double now) {
    int from = -1;
    std::size_t most = 0;
    for (int v = 0; v < Workers(); ++v) {
      const std::size_t waiting = Waiting(v).size();
      if (v != w && waiting > most) {
        from = v;
        most = waiting;
      }
    }
    if (from < 0) return;
    const std::size_t task = Waiting(from).front();
    arriving_[static_cast<std::size_t>(w)].push_back(task);
    pool_[static_cast<std::size_t>(from)].taken[task].at = now;
    pool_[static_cast<std::size_t>(w)].calling = true;
    pool_[static_cast<std::size_t>(w)].polled = -1.0;
    events_.emplace(now + latency_, w, kLeased);
  }

  void StartNext(int w, double now) {
    Worker& k = pool_[static_cast<std::size_t>(w)];
    while (k.busy_until < 0.0 && !k.ready.empty()) {
      const std::size_t t = k.ready.front();
      k.ready.pop_front();
      // One whose result is in, or that it has heard was taken over, it does not start.
      const auto taken = k.taken.find(t);
      if (done_[t] >= 0.0 || (taken != k.taken.end() && taken->second.heard <= now)) continue;
      k.running = t;
      if (k.first_start < 0.0) k.first_start = now;
      k.busy_until = now + tasks_[t].seconds;
      events_.emplace(k.busy_until, w, kEnded);
      if (policy_.ends_foreseen && tasks_[t].runs_to_end) {
        events_.emplace(std::max(now, k.busy_until - latency_), w, kEnding);
      }
    }
  }

  const std::vector<QueuedTask>& tasks_;
  const double latency_;
  const Policy policy_;
  std::vector<Worker> pool_;
  std::vector<std::vector<std::size_t>> arriving_;  // each worker's call under way
  std::vector<double> done_;                          // each task's first result, or < 0
  std::set<std::size_t> queue_;                       // positions queued and not leased
  std::size_t coming_ = 0;                            // not queued yet
  // (time, worker or, for kQueued, the task's position, kind), earliest first.
  using Event = std::tuple<double, int, int>;
  std::priority_queue<Event, std::vector<Event>, std::greater<>> events_;
};

}  // namespace

std::vector<QueuedTask> AtOnce(const std::vector<double>& tasks) {
  std::vector<QueuedTask> queued;
  for (double t : tasks) queued.push_back({t, 0.0});
  return queued;
}

double Makespan(const std::vector<QueuedTask>& tasks, int workers, double latency, Policy policy,
                Idle* idle) {
  return Model(tasks, workers, latency, policy).Run(idle);
}

double Bound(const std::vector<QueuedTask>& tasks, int workers) {
  std::vector<QueuedTask> late = tasks;
  std::sort(late.begin(), late.end(),
            [](const QueuedTask& a, const QueuedTask& b) { return a.queued > b.queued; });
  double bound = 0.0, after = 0.0;
  for (const QueuedTask& t : late) {
    after += t.seconds;
    bound = std::max({bound, t.queued + t.seconds, t.queued + after / workers});
  }
  // Tasks are not divided: of the k·W + 1 longest some worker runs k + 1, one after another,
  // which take no less than the k + 1 shortest of them (whenever they are queued).
  std::vector<double> longest;
  for (const QueuedTask& t : tasks) longest.push_back(t.seconds);
  std::sort(longest.begin(), longest.end(), std::greater<>());
  const auto w = static_cast<std::size_t>(workers);
  for (std::size_t k = 1; k * w < longest.size(); ++k) {
    double shortest = 0.0;
    for (std::size_t j = k * w - k; j <= k * w; ++j) shortest += longest[j];
    bound = std::max(bound, shortest);
  }
  return bound;
}

}  // namespace ero::bench

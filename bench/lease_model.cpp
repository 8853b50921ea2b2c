#include "bench/lease_model.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <tuple>
#include <utility>

#include "server/scheduler/lease_policy.h"

namespace ero::bench {
namespace {

class Model {
 public:
  // Every generation of every project has its tasks here, one after another: project p's
  // generation g is [first_[p] + g·n, first_[p] + (g + 1)·n), n its generation's size.
  Model(const std::vector<Project>& projects, int workers, double latency, Policy policy)
      : projects_(projects), latency_(latency), policy_(policy),
        pool_(static_cast<std::size_t>(workers)), arriving_(pool_.size()),
        queues_(projects.size()), state_(projects.size()) {
    for (std::size_t p = 0; p < projects.size(); ++p) {
      first_.push_back(tasks_.size());
      for (int g = 0; g < projects[p].generations; ++g) {
        for (const QueuedTask& t : projects[p].generation) {
          tasks_.push_back(t);
          project_of_.push_back(p);
        }
      }
      if (projects[p].generations > 0) Release(p, 0.0, /*serve=*/false);
    }
    done_.assign(tasks_.size(), -1.0);
  }

  double Run(Idle* idle, Pool* pool) {
    for (int w = 0; w < Workers(); ++w) Call(w, 0.0);
    while (!events_.empty()) {
      const auto [now, w, kind] = events_.top();
      events_.pop();
      if (kind == kQueued) {
        const std::size_t p = project_of_[static_cast<std::size_t>(w)];
        queues_[p].insert(static_cast<std::size_t>(w));
        --coming_;
        --state_[p].coming;
        ServeWaiting(now);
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
      bool counted = false;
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
          counted_.emplace_back(now - tasks_[k.running].seconds, now);
          counted = true;
        }
        // The answer to this result tells it of the tasks taken over from it so far.
        for (auto& [task, taken] : k.taken) {
          if (taken.at <= now) taken.heard = std::min(taken.heard, now + latency_);
        }
      }
      const std::size_t ended = k.running;
      StartNext(w, now);
      // (Its project's next generation, if this was the last result, begins once the worker
      // has gone on to what it holds: the long polls waiting are answered before its call.)
      if (counted) Counted(ended, now);
      Call(w, now);
      // Idle workers whose calls found the queue empty wait for the next task queued; with
      // hand-overs they ask again whenever a task ends.
      if (policy_.hand_over && kind == kEnded && Queued() == 0 && coming_ == 0) {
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
    if (pool != nullptr) {
      *pool = Pool{};
      for (const ProjectState& s : state_) pool->ended.push_back(s.ended);
      pool->first_ended =
          pool->ended.empty() ? 0.0 : *std::min_element(pool->ended.begin(), pool->ended.end());
      for (const auto& [from, to] : counted_) {
        pool->work_before += std::max(0.0, std::min(to, pool->first_ended) - from);
      }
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

  // A project's generation now: its tasks still to come, its leased ones without a result, its
  // results still due, and when it was last served (Scheduler::TakeQueuedLocked's FairPick).
  struct ProjectState {
    int generation = 0;
    std::size_t coming = 0;
    int in_flight = 0;
    std::size_t left = 0;
    std::uint64_t last_served = 0;
    double ended = 0.0;  // its last result
  };

  // Project p's generation state_[p].generation begins at `now`: its tasks queued at once, or
  // each at its time after `now` (streamed); `serve`: the long polls waiting are answered.
  void Release(std::size_t p, double now, bool serve) {
    const std::size_t n = projects_[p].generation.size();
    const std::size_t from = first_[p] + static_cast<std::size_t>(state_[p].generation) * n;
    state_[p].left = n;
    bool queued = false;
    for (std::size_t t = from; t < from + n; ++t) {
      if (tasks_[t].queued <= 0.0) {
        queues_[p].insert(t);
        queued = true;
      } else {
        events_.emplace(now + tasks_[t].queued, static_cast<int>(t), kQueued);
        ++coming_;
        ++state_[p].coming;
      }
    }
    if (queued && serve) ServeWaiting(now);
  }

  // Task t's first result is in: its project's next generation begins with its last.
  void Counted(std::size_t t, double now) {
    const std::size_t p = project_of_[t];
    ProjectState& s = state_[p];
    --s.in_flight;
    if (--s.left > 0) return;
    s.ended = now;
    if (s.generation + 1 < projects_[p].generations) {
      ++s.generation;
      Release(p, now, /*serve=*/true);
    }
  }

  std::size_t Queued() const {
    std::size_t queued = 0;
    for (const auto& q : queues_) queued += q.size();
    return queued;
  }

  // The long polls waiting at the server are answered in the order they came
  // (ServeWaitersLocked): one that would get less than its room while more is coming holds up
  // those behind it.
  void ServeWaiting(double now) {
    std::vector<int> waiting;
    for (int v = 0; v < Workers(); ++v) {
      if (pool_[static_cast<std::size_t>(v)].polled >= 0.0) waiting.push_back(v);
    }
    std::stable_sort(waiting.begin(), waiting.end(), [this](int a, int b) {
      return pool_[static_cast<std::size_t>(a)].polled <
             pool_[static_cast<std::size_t>(b)].polled;
    });
    for (int v : waiting) {
      if (Queued() == 0) break;
      if (Call(v, now, /*at_server=*/true) == Answer::kMoreToCome) break;
    }
  }

  // The project a task is leased from: of those with tasks queued, the server's choice
  // (ero::FairPick: the fewest in flight, then the one served longest ago); or -1.
  int FairPick() const {
    std::vector<int> candidates;
    std::vector<ProjectLoad> loads;
    for (std::size_t p = 0; p < queues_.size(); ++p) {
      if (queues_[p].empty()) continue;
      candidates.push_back(static_cast<int>(p));
      loads.push_back(ProjectLoad{state_[p].in_flight, state_[p].last_served});
    }
    const int pick = ero::FairPick(loads);
    return pick < 0 ? -1 : candidates[static_cast<std::size_t>(pick)];
  }

  // The ready places `k` may fill now.
  int Prefetch() const {
    if (!policy_.taper) return policy_.prefetch;
    return std::min(policy_.prefetch, static_cast<int>((Queued() + coming_) / pool_.size()));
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
    if (Queued() == 0) {
      if (policy_.hand_over && coming_ == 0 && held == 0) TakeOver(w, now);
      return Answer::kNothingQueued;
    }
    // While more is coming, a call is answered only in full, or with 32 at least, or, with
    // idle_first, with a task for its idle thread (Scheduler::WholeAnswerLocked).
    const int idle = IdleThreads(w);
    if (coming_ > 0 && static_cast<int>(Queued()) < std::min(room, 32) &&
        !(policy_.idle_first && idle > 0)) {
      return Answer::kMoreToCome;
    }
    std::vector<std::size_t>& got = arriving_[static_cast<std::size_t>(w)];
    // Its ready places from the back when it holds nothing, or, with idle_first, while more of
    // that project is coming (Scheduler::ReadyFromBackLocked).
    for (int i = 0; i < room; ++i) {
      const int pick = FairPick();
      if (pick < 0) break;
      const auto p = static_cast<std::size_t>(pick);
      const bool ready_back = policy_.ready_from_back &&
                              (held == 0 || (policy_.idle_first && state_[p].coming > 0));
      std::set<std::size_t>& queue = queues_[p];
      const auto it = ready_back && i >= idle ? std::prev(queue.end()) : queue.begin();
      got.push_back(*it);
      queue.erase(it);
      ++state_[p].in_flight;
      state_[p].last_served = ++served_;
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

  const std::vector<Project>& projects_;
  std::vector<QueuedTask> tasks_;      // every generation's of every project
  std::vector<std::size_t> project_of_;  // each task's
  std::vector<std::size_t> first_;       // each project's first task
  const double latency_;
  const Policy policy_;
  std::vector<Worker> pool_;
  std::vector<std::vector<std::size_t>> arriving_;  // each worker's call under way
  std::vector<double> done_;                          // each task's first result, or < 0
  std::vector<std::set<std::size_t>> queues_;         // each project's tasks queued, not leased
  std::vector<ProjectState> state_;
  std::size_t coming_ = 0;                            // not queued yet, every project's
  std::uint64_t served_ = 0;                          // tasks leased so far
  std::vector<std::pair<double, double>> counted_;    // the runs whose results counted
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
  return PoolMakespan({Project{tasks, 1}}, workers, latency, policy, idle);
}

double PoolMakespan(const std::vector<Project>& projects, int workers, double latency,
                    Policy policy, Idle* idle, Pool* pool) {
  return Model(projects, workers, latency, policy).Run(idle, pool);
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

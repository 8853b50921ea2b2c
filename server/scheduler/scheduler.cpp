#include "server/scheduler/scheduler.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <limits>
#include <random>
#include <set>
#include <utility>

#include <fmt/format.h>
#include "common/rpc/project_state.h"

namespace ero {

struct Scheduler::Slot {
  enum class State { kQueued, kLeased, kDone };
  std::uint64_t id = 0;
  Task task;
  State state = State::kQueued;
  std::uint64_t worker = 0;  // while leased
  double leased_at = 0.0;    // while leased
  int attempts = 0;          // lost so far
  std::uint64_t backup = 0;  // the worker running a copy of a straggler, if any
  std::vector<std::uint64_t> holders;  // every worker it was leased to (copies included)
  std::vector<std::uint64_t> losers;   // the workers that lost an attempt at it
  // With Options::verify: the results so far, each from another worker, none agreeing yet.
  std::vector<std::pair<std::uint64_t, EvaluationResult>> opinions;
  double first_leased = -1.0;
  double heard = 0.0;        // while leased: the lease or the holder's last heartbeat; the
                             // lease runs out lease_seconds after it
};

// A finished generation not yet (all) in its sink's hands.
struct Scheduler::Unsaved {
  GenerationRecord record;
  bool last = false;
  double seconds = 0.0;
  v1::GenerationStats stats;
  bool written = false;  // OnGeneration succeeded; only the checkpoint is left
};

struct Scheduler::Entry {
  std::uint64_t id = 0;
  std::unique_ptr<Project> project;
  std::unique_ptr<ProjectSink> sink;
  std::vector<EvaluationOptions> environment_options;  // per environment
  v1::ProjectState state = v1::PROJECT_RUNNING;
  std::string error;
  std::string error_name;  // a broken project's name
  bool finishing = false;  // a generation is being finished outside the lock
  std::atomic<bool> removed{false};
  int generation = 0;        // the project's, kept here so that status never reads the
                             // Project while a generation is being finished outside the lock
  std::mutex sink_state;     // orders the sink's state changes (taken before mutex_, never after)
  // The current generation's tasks.
  std::vector<Slot> slots;
  std::deque<int> queue;   // queued slots, in order
  int in_flight = 0;
  double generation_start = -1.0;  // first lease of the current generation
  std::uint64_t last_served = 0;   // lease_sequence_ when it last had a task leased
  double wall_sum = 0.0;           // the current generation's finished tasks' wall times
  int wall_count = 0;
  int failed = 0;                  // the current generation's tasks given up
  // A generation its sink could not save (Options::pause_on_save_error): Resume saves it.
  std::unique_ptr<Unsaved> unsaved;
  // Statistics (2.3.1).
  double submitted = 0.0;       // on the scheduler's clock
  double submitted_unix = 0.0;
  double ended = -1.0;          // when it finished or failed
  ProjectProgress progress;     // its runtime is computed from `submitted` and `ended`
};

struct Scheduler::Waiter {
  std::uint64_t worker = 0;
  int max_tasks = 1;
  double deadline = 0.0;
  LeaseCallback done;
};

struct Scheduler::WorkerState {
  std::string name;
  int threads = 1;
  double registered = 0.0;
  double last_seen = 0.0;
  long done = 0;
  std::set<std::uint64_t> tasks;  // leased now
};

struct Scheduler::Pending {
  std::vector<std::pair<LeaseCallback, StatusOr<std::vector<LeasedTask>>>> leases;
  std::vector<std::pair<WatchCallback, v1::WatchEvent>> events;
  std::vector<std::function<void()>> calls;  // sinks' state changes
  std::vector<ReplayJobs::Due> replays;
};

namespace {


Status NoProject(std::uint64_t project) {
  return NotFoundError(fmt::format("no project {}", project));
}

Status NoWorker(std::uint64_t worker) {
  return NotFoundError(fmt::format("unknown worker {}: register again", worker));
}

v1::GenerationStats StatsOf(const GenerationRecord& record, double seconds) {
  v1::GenerationStats s;
  s.set_generation(static_cast<std::uint32_t>(record.generation));
  s.set_best_fitness(record.best_fitness);
  s.set_best_so_far(record.best_so_far);
  s.set_mean_fitness(record.mean_fitness);
  s.set_species(static_cast<std::uint32_t>(record.species.size()));
  s.set_threshold(record.threshold);
  s.set_evaluations(static_cast<std::uint32_t>(record.evaluations));
  s.set_invalid(static_cast<std::uint32_t>(record.invalid));
  s.set_watchdog_stops(static_cast<std::uint32_t>(record.watchdog_stops));
  s.set_failed(static_cast<std::uint32_t>(record.failed));
  s.set_coverage(static_cast<std::uint32_t>(record.coverage));
  s.set_novelty(record.novelty);
  s.set_archive(static_cast<std::uint32_t>(record.archive_size));
  s.set_seconds(seconds);
  s.set_evaluations_per_second(seconds > 0.0 ? record.evaluations / seconds : 0.0);
  return s;
}

}  // namespace

Scheduler::Scheduler(Options options)
    : options_(std::move(options)), next_project_(std::max<std::uint64_t>(1, options_.first_project_id)) {
  // Task and worker ids differ from one start to the next, so that a result or a heartbeat
  // meant for a server before its restart can never be taken for one of today's tasks.
  std::random_device entropy;
  const std::uint64_t base = (entropy() % 900000 + 100000) * 1000000ull;
  next_task_ = base + 1;
  next_worker_ = base + 1;
  if (!options_.clock) {
    options_.clock = [] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
          .count();
    };
  }
}

Scheduler::~Scheduler() { Shutdown(); }

double Scheduler::Now() const { return options_.clock(); }

Scheduler::Entry* Scheduler::Find(std::uint64_t project) const {
  const auto it = projects_.find(project);
  return it == projects_.end() ? nullptr : it->second.get();
}

void Scheduler::Run(Pending& pending) {
  for (auto& [done, result] : pending.leases) done(std::move(result));
  for (auto& [callback, event] : pending.events) callback(event);
  for (auto& call : pending.calls) call();
  for (auto& [done, replay] : pending.replays) done(std::move(replay));
}

// Projects -------------------------------------------------------------------------------------

std::uint64_t Scheduler::ReserveProjectId() {
  std::lock_guard lock(mutex_);
  return next_project_++;
}

std::uint64_t Scheduler::AddProject(ProjectOptions options, std::unique_ptr<ProjectSink> sink,
                                    double unix_now, std::uint64_t id) {
  // The initial population is made outside the lock.
  auto entry = std::make_shared<Entry>();
  for (std::size_t e = 0; e < options.evaluation.environments.size(); ++e) {
    entry->environment_options.push_back(options.evaluation.For(e));
  }
  entry->project = std::make_unique<Project>(std::move(options));
  entry->sink = std::move(sink);
  entry->submitted_unix = unix_now;
  Pending pending;
  {
    std::lock_guard lock(mutex_);
    if (id == 0) id = next_project_++;
    entry->id = id;
    entry->submitted = Now();
    projects_[id] = entry;
    QueueGeneration(*entry);
    ServeWaitersLocked(pending);
  }
  Run(pending);
  return id;
}

void Scheduler::Restore(RestoredProject restored) {
  auto entry = std::make_shared<Entry>();
  for (std::size_t e = 0; e < restored.options.evaluation.environments.size(); ++e) {
    entry->environment_options.push_back(restored.options.evaluation.For(e));
  }
  entry->project = restored.state
                       ? std::make_unique<Project>(std::move(restored.options), *std::move(restored.state))
                       : std::make_unique<Project>(std::move(restored.options));
  entry->sink = std::move(restored.sink);
  entry->submitted_unix = restored.submitted_unix;
  entry->state = restored.project_state;
  entry->error = restored.error;
  entry->generation = entry->project->generation();
  const double runtime = restored.progress.runtime;
  entry->progress = std::move(restored.progress);
  Pending pending;
  std::vector<std::shared_ptr<Entry>> complete;
  {
    std::lock_guard lock(mutex_);
    entry->id = restored.id;
    entry->submitted = Now() - runtime;
    next_project_ = std::max(next_project_, restored.id + 1);
    const bool done = entry->project->finished() || entry->state == v1::PROJECT_FINISHED ||
                      entry->state == v1::PROJECT_FAILED;
    if (done) {
      entry->ended = Now();
      if (entry->state != v1::PROJECT_FAILED) entry->state = v1::PROJECT_FINISHED;
    }
    projects_[entry->id] = entry;
    if (!done) {
      QueueGeneration(*entry);
      // The results saved at the last stop count as if they had just come in.
      if (restored.partial_generation == entry->project->generation()) {
        for (Project::Recorded& r : restored.partial) {
          const std::size_t index =
              static_cast<std::size_t>(r.individual) * entry->environment_options.size() +
              static_cast<std::size_t>(r.environment);
          if (index >= entry->slots.size()) continue;
          Slot& slot = entry->slots[index];
          if (slot.state != Slot::State::kQueued ||
              !entry->project->Record(slot.task, std::move(r.result))) {
            continue;
          }
          TakeOffLocked(*entry, static_cast<int>(index));
          slot.state = Slot::State::kDone;
          ++entry->progress.tasks_finished;
        }
      }
      if (entry->project->GenerationComplete()) CompleteLocked(entry, complete);
    }
    ServeWaitersLocked(pending);
  }
  Run(pending);
  FinishGenerations(std::move(complete));
}

void Scheduler::SaveProgress() {
  std::vector<std::pair<std::shared_ptr<Entry>, int>> entries;
  std::vector<std::vector<Project::Recorded>> results;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, e] : projects_) {
      if (!e->project || !e->sink || e->finishing || e->project->finished() ||
          (e->state != v1::PROJECT_RUNNING && e->state != v1::PROJECT_PAUSED)) {
        continue;
      }
      entries.emplace_back(e, e->project->generation());
      results.push_back(e->project->RecordedResults());
    }
  }
  for (std::size_t i = 0; i < entries.size(); ++i) {
    entries[i].first->sink->OnStop(entries[i].second, results[i]);
  }
}

void Scheduler::AddBroken(std::uint64_t id, const std::string& name, const std::string& error,
                          double submitted_unix) {
  auto entry = std::make_shared<Entry>();
  entry->id = id;
  entry->state = v1::PROJECT_FAILED;
  entry->error = error;
  entry->error_name = name;
  entry->submitted_unix = submitted_unix;
  std::lock_guard lock(mutex_);
  entry->submitted = entry->ended = Now();
  next_project_ = std::max(next_project_, id + 1);
  projects_[id] = entry;
}

void Scheduler::StateChangedLocked(const std::shared_ptr<Entry>& e, Pending& pending) {
  if (!e->sink) return;
  // The sink is told the state as it is when its turn comes, one change at a time, so that
  // two changes made at once on two threads never reach it out of order.
  pending.calls.push_back([this, e] {
    std::lock_guard order(e->sink_state);
    v1::ProjectState state;
    std::string error;
    {
      std::lock_guard lock(mutex_);
      if (e->removed) return;
      state = e->state;
      error = e->error;
    }
    e->sink->OnStateChange(state, error);
  });
}

void Scheduler::QueueGeneration(Entry& e) {
  e.slots.clear();
  e.queue.clear();
  e.in_flight = 0;
  e.generation_start = -1.0;
  e.wall_sum = 0.0;
  e.wall_count = 0;
  e.failed = 0;
  e.generation = e.project->generation();
  for (const Task& task : e.project->Tasks()) {
    Slot slot;
    slot.id = next_task_++;
    slot.task = task;
    tasks_[slot.id] = {e.id, static_cast<int>(e.slots.size())};
    e.queue.push_back(static_cast<int>(e.slots.size()));
    e.slots.push_back(slot);
  }
  e.progress.tasks_generated += static_cast<long>(e.slots.size());
}

v1::ProjectStatus Scheduler::StatusLocked(const Entry& e) const {
  v1::ProjectStatus s;
  s.set_id(e.id);
  if (!e.project) {  // broken: its state could not be read
    s.set_name(e.error_name);
    s.set_state(e.state);
    s.set_error(e.error);
    s.set_submitted_unix(e.submitted_unix);
    return s;
  }
  const ProjectOptions& o = e.project->options();
  s.set_name(o.name);
  s.set_state(e.state);
  s.set_error(e.error);
  s.set_generation(static_cast<std::uint32_t>(
      e.state == v1::PROJECT_FINISHED ? o.generations : e.generation));
  s.set_generations(static_cast<std::uint32_t>(o.generations));
  s.set_population_size(static_cast<std::uint32_t>(o.evolution.population_size));
  if (!e.progress.history.empty()) *s.mutable_last() = e.progress.history.back();
  s.set_tasks_generated(static_cast<std::uint64_t>(e.progress.tasks_generated));
  s.set_tasks_finished(static_cast<std::uint64_t>(e.progress.tasks_finished));
  s.set_tasks_in_flight(static_cast<std::uint32_t>(e.in_flight));
  s.set_tasks_queued(static_cast<std::uint32_t>(e.queue.size()));
  std::set<std::uint64_t> workers;
  for (const Slot& slot : e.slots) {
    if (slot.state == Slot::State::kLeased) workers.insert(slot.worker);
  }
  s.set_workers(static_cast<std::uint32_t>(workers.size()));
  std::uint64_t failed = static_cast<std::uint64_t>(e.failed);
  for (const v1::GenerationStats& g : e.progress.history) failed += g.failed();
  s.set_tasks_failed(failed);
  s.set_runtime_seconds((e.ended >= 0.0 ? e.ended : Now()) - e.submitted);
  s.set_submitted_unix(e.submitted_unix);
  return s;
}

StatusOr<v1::ProjectStatus> Scheduler::Get(std::uint64_t project) const {
  std::lock_guard lock(mutex_);
  const Entry* e = Find(project);
  if (!e) return NoProject(project);
  return StatusLocked(*e);
}

std::vector<v1::ProjectStatus> Scheduler::List() const {
  std::lock_guard lock(mutex_);
  std::vector<v1::ProjectStatus> list;
  for (const auto& [id, e] : projects_) list.push_back(StatusLocked(*e));
  return list;
}

StatusOr<v1::ProjectStatistics> Scheduler::Statistics(std::uint64_t project) const {
  std::lock_guard lock(mutex_);
  const Entry* e = Find(project);
  if (!e) return NoProject(project);
  v1::ProjectStatistics s;
  *s.mutable_status() = StatusLocked(*e);
  for (const v1::GenerationStats& g : e->progress.history) *s.add_generations() = g;
  for (const v1::ActivitySample& a : e->progress.activity) *s.add_activity() = a;
  s.set_simulating_seconds(e->progress.simulating);
  return s;
}

StatusOr<CompatibilityMap> Scheduler::Compatibility(std::uint64_t project, int max_individuals,
                                                    int* generation) const {
  std::vector<Genome> genomes;
  std::vector<int> species;
  NeatParameters neat;
  {
    std::lock_guard lock(mutex_);
    const Entry* e = Find(project);
    if (!e) return NoProject(project);
    if (!e->project) return FailedPreconditionError(fmt::format("project {} could not be read", project));
    if (e->finishing) {
      return FailedPreconditionError(
          fmt::format("project {} is finishing a generation: ask again", project));
    }
    for (const Individual& i : e->project->evolution().population()) {
      genomes.push_back(i.genome);
      species.push_back(i.species);
    }
    neat = e->project->options().evolution.neat;
    if (generation) *generation = e->generation;
  }
  return MapCompatibility(genomes, species, neat.distance, neat.limits, max_individuals);
}

StatusOr<v1::ProjectStatus> Scheduler::Pause(std::uint64_t project) {
  return SetPaused(project, true);
}

StatusOr<v1::ProjectStatus> Scheduler::Resume(std::uint64_t project) {
  return SetPaused(project, false);
}

StatusOr<v1::ProjectStatus> Scheduler::SetPaused(std::uint64_t project, bool paused) {
  const v1::ProjectState from = paused ? v1::PROJECT_RUNNING : v1::PROJECT_PAUSED;
  const v1::ProjectState to = paused ? v1::PROJECT_PAUSED : v1::PROJECT_RUNNING;
  Pending pending;
  v1::ProjectStatus status;
  std::unique_ptr<Unsaved> retry;
  std::shared_ptr<Entry> retried;
  {
    std::lock_guard lock(mutex_);
    Entry* e = Find(project);
    if (!e) return NoProject(project);
    if (!paused && e->state == v1::PROJECT_PAUSED && e->unsaved && !e->finishing) {
      // Paused because its last generation could not be saved: running again once it is
      // saved (below, outside the lock; a second failure pauses it again).
      retried = projects_.at(project);
      retry = std::move(e->unsaved);
      e->state = v1::PROJECT_RUNNING;
      e->finishing = true;
      NotifyLocked(*e, pending, {});
      StateChangedLocked(retried, pending);
    } else if (e->state == v1::PROJECT_FINISHED || e->state == v1::PROJECT_FAILED) {
      return FailedPreconditionError(
          fmt::format("project {} is {}: only a {} project can be {}", project,
                      ProjectStateName(e->state), ProjectStateName(from),
                      paused ? "paused" : "resumed"));
    } else if (e->state == from) {  // (already `to`: nothing changes)
      e->state = to;
      NotifyLocked(*e, pending, {});
      StateChangedLocked(projects_.at(project), pending);
      if (!paused) ServeWaitersLocked(pending);
    }
    status = StatusLocked(*e);
  }
  Run(pending);
  if (!retry) return status;
  SaveGeneration(retried, std::move(*retry));
  StatusOr<v1::ProjectStatus> after = Get(project);
  return after.ok() ? after : status;  // (removed meanwhile: as it was)
}

StatusOr<v1::ProjectStatus> Scheduler::Remove(std::uint64_t project) {
  Pending pending;
  v1::ProjectStatus status;
  {
    std::lock_guard lock(mutex_);
    Entry* e = Find(project);
    if (!e) return NoProject(project);
    for (const Slot& slot : e->slots) {
      tasks_.erase(slot.id);
      if (slot.state == Slot::State::kLeased) {
        const auto w = workers_.find(slot.worker);
        if (w != workers_.end()) w->second.tasks.erase(slot.id);
      }
    }
    status = StatusLocked(*e);
    status.set_state(v1::PROJECT_REMOVED);
    status.set_tasks_in_flight(0);
    status.set_tasks_queued(0);
    e->removed = true;
    for (auto it = watchers_.begin(); it != watchers_.end();) {
      if (it->second.first == project) {
        v1::WatchEvent event;
        *event.mutable_status() = status;
        pending.events.emplace_back(std::move(it->second.second), std::move(event));
        it = watchers_.erase(it);
      } else {
        ++it;
      }
    }
    replays_.Cancel(project, NotFoundError(fmt::format("project {} was removed", project)),
                    pending.replays);
    projects_.erase(project);  // a generation being finished holds its own reference
  }
  Run(pending);
  return status;
}

StatusOr<std::uint64_t> Scheduler::Watch(std::uint64_t project, WatchCallback callback) {
  Pending pending;
  std::uint64_t id = 0;
  {
    std::lock_guard lock(mutex_);
    Entry* e = Find(project);
    if (!e) return NoProject(project);
    id = next_watch_++;
    v1::WatchEvent event;
    *event.mutable_status() = StatusLocked(*e);
    watchers_[id] = {project, callback};
    pending.events.emplace_back(std::move(callback), std::move(event));
  }
  Run(pending);
  return id;
}

void Scheduler::Unwatch(std::uint64_t watch_id) {
  std::lock_guard lock(mutex_);
  watchers_.erase(watch_id);
}

void Scheduler::NotifyLocked(Entry& e, Pending& pending,
                             std::vector<v1::GenerationStats> generations) {
  v1::WatchEvent event;
  *event.mutable_status() = StatusLocked(e);
  for (v1::GenerationStats& g : generations) *event.add_generations() = std::move(g);
  for (const auto& [id, watcher] : watchers_) {
    if (watcher.first == e.id) pending.events.emplace_back(watcher.second, event);
  }
}

// Workers --------------------------------------------------------------------------------------

std::uint64_t Scheduler::RegisterWorker(const std::string& name, int threads) {
  std::lock_guard lock(mutex_);
  const std::uint64_t id = next_worker_++;
  WorkerState& w = workers_[id];
  w.name = name;
  w.threads = std::clamp(threads, 1, 4096);
  w.registered = w.last_seen = Now();
  return id;
}

std::vector<LeasedTask> Scheduler::TakeLocked(std::uint64_t worker, int max_tasks) {
  std::vector<LeasedTask> leased;
  const double now = Now();
  WorkerState& w = workers_.at(worker);
  // No more than its threads and a little prefetch in its hands at once.
  const int room = w.threads + options_.prefetch - static_cast<int>(w.tasks.size()) -
                   replays_.HeldBy(worker);
  max_tasks = std::min(max_tasks, std::max(0, room));
  // Replays first: someone is waiting for each.
  while (static_cast<int>(leased.size()) < max_tasks) {
    std::optional<LeasedTask> replay = replays_.Take(worker, now);
    if (!replay) break;
    leased.push_back(*std::move(replay));
  }
  while (static_cast<int>(leased.size()) < max_tasks) {
    // The running project with the fewest tasks in flight; among equals, the one served
    // least recently (so that one worker thread alternates between projects).
    Entry* pick = nullptr;
    for (const auto& [id, e] : projects_) {
      if (e->state != v1::PROJECT_RUNNING || e->finishing || e->queue.empty()) continue;
      if (options_.verify && QueuedForLocked(*e, worker) < 0) continue;
      if (!pick || e->in_flight < pick->in_flight ||
          (e->in_flight == pick->in_flight && e->last_served < pick->last_served)) {
        pick = e.get();
      }
    }
    if (!pick) break;
    pick->last_served = ++lease_sequence_;
    const int at = options_.verify ? QueuedForLocked(*pick, worker) : 0;
    const int index = pick->queue[static_cast<std::size_t>(at)];
    pick->queue.erase(pick->queue.begin() + at);
    Slot& slot = pick->slots[static_cast<std::size_t>(index)];
    slot.state = Slot::State::kLeased;
    slot.worker = worker;
    slot.leased_at = now;
    slot.heard = now;
    slot.backup = 0;
    if (slot.first_leased < 0.0) slot.first_leased = now;
    if (std::find(slot.holders.begin(), slot.holders.end(), worker) == slot.holders.end()) {
      slot.holders.push_back(worker);
    }
    ++pick->in_flight;
    if (pick->generation_start < 0.0) pick->generation_start = now;
    w.tasks.insert(slot.id);
    ++counters_.leased;
    leased.push_back(LeasedTaskLocked(*pick, slot));
  }
  if (leased.empty() && options_.backups && !options_.verify) {
    // Nothing queued anywhere: a copy of the straggler that has run longest past its due.
    Entry* owner = nullptr;
    Slot* straggler = nullptr;
    for (const auto& [id, e] : projects_) {
      if (e->state != v1::PROJECT_RUNNING || e->finishing || !e->queue.empty()) continue;
      const double mean = e->wall_count > 0 ? e->wall_sum / e->wall_count : 0.0;
      const double due = std::max(options_.backup_min_seconds, options_.backup_factor * mean);
      for (Slot& slot : e->slots) {
        // Only a task whose holder is alive (it heartbeats) and that never failed: a copy of
        // a task that crashes its worker would crash another.
        const bool alive = now - slot.heard <= 2.0 * options_.heartbeat_seconds + 1.0;
        if (slot.state != Slot::State::kLeased || slot.backup != 0 || slot.worker == worker ||
            slot.attempts > 0 || !alive || now - slot.leased_at <= due) {
          continue;
        }
        if (!straggler || slot.leased_at < straggler->leased_at) {
          straggler = &slot;
          owner = e.get();
        }
      }
    }
    if (straggler && room > 0) {
      straggler->backup = worker;
      if (std::find(straggler->holders.begin(), straggler->holders.end(), worker) ==
          straggler->holders.end()) {
        straggler->holders.push_back(worker);
      }
      ++counters_.backups;
      leased.push_back(LeasedTaskLocked(*owner, *straggler));
    }
  }
  return leased;
}

void Scheduler::ServeWaitersLocked(Pending& pending) {
  while (!waiters_.empty()) {
    Waiter& w = waiters_.front();
    if (!workers_.count(w.worker)) {
      pending.leases.emplace_back(std::move(w.done), NoWorker(w.worker));
      waiters_.pop_front();
      continue;
    }
    std::vector<LeasedTask> tasks = TakeLocked(w.worker, w.max_tasks);
    if (tasks.empty()) return;  // nothing queued anywhere
    pending.leases.emplace_back(std::move(w.done), std::move(tasks));
    waiters_.pop_front();
  }
}

void Scheduler::Lease(std::uint64_t worker, int max_tasks, double wait_seconds,
                      LeaseCallback done) {
  Pending pending;
  {
    std::lock_guard lock(mutex_);
    const auto w = workers_.find(worker);
    if (shutdown_) {
      pending.leases.emplace_back(std::move(done), UnavailableError("the server is shutting down"));
    } else if (w == workers_.end()) {
      pending.leases.emplace_back(std::move(done), NoWorker(worker));
    } else {
      w->second.last_seen = Now();
      const int max = std::clamp(max_tasks, 1, options_.max_tasks_per_lease);
      std::vector<LeasedTask> tasks = TakeLocked(worker, max);
      if (!tasks.empty() || !(wait_seconds > 0.0)) {
        pending.leases.emplace_back(std::move(done), std::move(tasks));
      } else {
        waiters_.push_back(Waiter{worker, max,
                                  Now() + std::min(wait_seconds, options_.max_wait_seconds),
                                  std::move(done)});
      }
    }
  }
  Run(pending);
}

StatusOr<std::vector<std::uint64_t>> Scheduler::Heartbeat(
    std::uint64_t worker, const std::vector<std::uint64_t>& tasks) {
  std::lock_guard lock(mutex_);
  const auto w = workers_.find(worker);
  if (w == workers_.end()) return NoWorker(worker);
  const double now = Now();
  w->second.last_seen = now;
  std::vector<std::uint64_t> cancelled;
  for (const std::uint64_t id : tasks) {
    if (replays_.Heartbeat(id, worker, now)) continue;
    const auto t = tasks_.find(id);
    if (t == tasks_.end()) {
      cancelled.push_back(id);  // removed project, or a generation already finished
      continue;
    }
    Entry& e = *projects_.at(t->second.first);
    Slot& slot = e.slots[static_cast<std::size_t>(t->second.second)];
    if (slot.state == Slot::State::kDone) {
      cancelled.push_back(id);  // another worker's result came first
    } else if (slot.state == Slot::State::kLeased && slot.worker == worker) {
      slot.heard = now;
    }
    // Leased to another worker after this one's lease ran out, or queued again: let it run;
    // the first result wins.
  }
  return cancelled;
}

SubmitSummary Scheduler::Submit(std::uint64_t worker, std::vector<TaskOutcome> results) {
  SubmitSummary summary;
  std::vector<std::shared_ptr<Entry>> complete;
  Pending pending;
  {
    std::lock_guard lock(mutex_);
    const auto w = workers_.find(worker);
    if (w != workers_.end()) w->second.last_seen = Now();
    for (TaskOutcome& outcome : results) {
      const ReplayJobs::Taken replay =
          replays_.Submit(outcome, worker, options_.max_attempts, pending.replays);
      if (replay == ReplayJobs::Taken::kRecorded) {
        ++summary.accepted;
        continue;
      }
      if (replay == ReplayJobs::Taken::kLost) {
        ++summary.ignored;
        ServeWaitersLocked(pending);
        continue;
      }
      if (replay == ReplayJobs::Taken::kRefused) {
        ++summary.refused;
        summary.refusals.push_back(
            fmt::format("task {}: a replay never leased to worker {}", outcome.task_id, worker));
        continue;
      }
      const auto t = tasks_.find(outcome.task_id);
      if (t == tasks_.end()) {
        ++summary.ignored;
        continue;
      }
      const std::shared_ptr<Entry>& e = projects_.at(t->second.first);
      Slot& slot = e->slots[static_cast<std::size_t>(t->second.second)];
      if (slot.state == Slot::State::kDone) {
        ++summary.ignored;
        continue;
      }
      const int index = t->second.second;
      if (std::find(slot.holders.begin(), slot.holders.end(), worker) == slot.holders.end()) {
        ++summary.refused;
        summary.refusals.push_back(fmt::format("task {}: never leased to worker {}",
                                               outcome.task_id, worker));
        continue;
      }
      const std::string problem = ResultProblem(
          outcome, e->project->GenomeOf(slot.task),
          e->environment_options[static_cast<std::size_t>(slot.task.environment)],
          Now() - slot.first_leased + 5.0);
      if (problem.empty() && options_.verify &&
          !SecondOpinionLocked(*e, index, worker, outcome.result, summary, complete)) {
        ++summary.accepted;  // taken as an opinion; the task waits for another worker's
        continue;
      }
      if (!problem.empty() || !e->project->Record(slot.task, std::move(outcome.result))) {
        // Not a result an evaluation gives: evaluated again, up to the attempts allowed.
        ++summary.refused;
        summary.refusals.push_back(fmt::format("task {}: {}", outcome.task_id,
                                               problem.empty() ? "unusable" : problem));
        if (slot.state == Slot::State::kLeased && slot.worker == worker) {
          RequeueLocked(*e, index, /*front=*/false);
        }
        if (LoseAttemptLocked(*e, index, "its results were refused: " + problem, worker)) {
          CompleteLocked(e, complete);
        }
        continue;
      }
      TakeOffLocked(*e, index);
      slot.state = Slot::State::kDone;
      ++summary.accepted;
      ++e->progress.tasks_finished;
      e->progress.simulating += std::max(0.0, outcome.wall_seconds);
      e->wall_sum += std::max(0.0, outcome.wall_seconds);
      ++e->wall_count;
      if (w != workers_.end()) ++w->second.done;
      if (e->project->GenerationComplete()) CompleteLocked(e, complete);
    }
    counters_.ignored += summary.ignored;
    counters_.refused += summary.refused;
    if (summary.refused > 0) ServeWaitersLocked(pending);
  }
  Run(pending);
  FinishGenerations(std::move(complete));
  return summary;
}

void Scheduler::TakeOffLocked(Entry& e, int index) {
  Slot& slot = e.slots[static_cast<std::size_t>(index)];
  if (slot.state == Slot::State::kLeased) {
    --e.in_flight;
    const auto holder = workers_.find(slot.worker);
    if (holder != workers_.end()) holder->second.tasks.erase(slot.id);
  } else if (slot.state == Slot::State::kQueued) {
    e.queue.erase(std::remove(e.queue.begin(), e.queue.end(), index), e.queue.end());
  }
}

void Scheduler::RequeueLocked(Entry& e, int index, bool front) {
  TakeOffLocked(e, index);
  Slot& slot = e.slots[static_cast<std::size_t>(index)];
  slot.state = Slot::State::kQueued;
  slot.backup = 0;
  if (front) {
    e.queue.push_front(index);
  } else {
    e.queue.push_back(index);
  }
}

void Scheduler::CompleteLocked(const std::shared_ptr<Entry>& e,
                               std::vector<std::shared_ptr<Entry>>& complete) {
  if (e->finishing) return;
  e->finishing = true;
  complete.push_back(e);
}

LeasedTask Scheduler::LeasedTaskLocked(const Entry& e, const Slot& slot) const {
  LeasedTask t;
  t.task_id = slot.id;
  t.project_id = e.id;
  t.task = slot.task;
  t.genome = e.project->GenomeOf(slot.task);
  t.options = e.environment_options[static_cast<std::size_t>(slot.task.environment)];
  return t;
}

int Scheduler::QueuedForLocked(const Entry& e, std::uint64_t worker) const {
  for (std::size_t i = 0; i < e.queue.size(); ++i) {
    const Slot& slot = e.slots[static_cast<std::size_t>(e.queue[i])];
    const bool gave = std::any_of(slot.opinions.begin(), slot.opinions.end(),
                                  [&](const auto& o) { return o.first == worker; });
    if (!gave) return static_cast<int>(i);
  }
  return -1;
}

bool Scheduler::SecondOpinionLocked(Entry& e, int index, std::uint64_t worker,
                                    const EvaluationResult& mine, SubmitSummary& summary,
                                    std::vector<std::shared_ptr<Entry>>& complete) {
  Slot& slot = e.slots[static_cast<std::size_t>(index)];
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
  if (slot.state == Slot::State::kLeased && slot.worker == worker) {
    RequeueLocked(e, index, /*front=*/true);
  }
  // One more opinion than the attempts allowed, no two alike: given up.
  if (options_.max_attempts > 0 &&
      static_cast<int>(slot.opinions.size()) > options_.max_attempts &&
      GiveUpLocked(e, index, fmt::format("given up: {} workers returned as many different results",
                                         slot.opinions.size()))) {
    CompleteLocked(projects_.at(e.id), complete);
  }
  return false;
}

bool Scheduler::LoseAttemptLocked(Entry& e, int index, const std::string& why,
                                  std::uint64_t worker) {
  Slot& slot = e.slots[static_cast<std::size_t>(index)];
  if (std::find(slot.losers.begin(), slot.losers.end(), worker) != slot.losers.end()) {
    return false;  // this worker lost it before: its losses count once
  }
  slot.losers.push_back(worker);
  ++slot.attempts;
  if (options_.max_attempts <= 0 || slot.attempts < options_.max_attempts) return false;
  return GiveUpLocked(e, index, fmt::format("given up after {} attempts: {}", slot.attempts, why));
}

bool Scheduler::GiveUpLocked(Entry& e, int index, const std::string& why) {
  // A poison task: recorded as failed, with zero fitness, and the project goes on.
  Slot& slot = e.slots[static_cast<std::size_t>(index)];
  TakeOffLocked(e, index);
  EvaluationResult failed;
  failed.fitness = 0.0;
  failed.stop_reason = StopReason::kFailed;
  failed.stop_detail = why;
  e.project->Record(slot.task, std::move(failed));
  slot.state = Slot::State::kDone;
  ++e.progress.tasks_finished;
  ++e.failed;
  ++counters_.failed;
  return e.project->GenerationComplete();
}

int Scheduler::Release(std::uint64_t worker, const std::vector<std::uint64_t>& tasks) {
  Pending pending;
  int released = 0;
  {
    std::lock_guard lock(mutex_);
    for (const std::uint64_t id : tasks) {
      if (replays_.Release(id, worker)) {
        ++released;
        continue;
      }
      const auto t = tasks_.find(id);
      if (t == tasks_.end()) continue;
      Entry& e = *projects_.at(t->second.first);
      Slot& slot = e.slots[static_cast<std::size_t>(t->second.second)];
      if (slot.state != Slot::State::kLeased || slot.worker != worker) continue;
      RequeueLocked(e, t->second.second, /*front=*/true);
      ++released;
    }
    if (released > 0) ServeWaitersLocked(pending);
  }
  Run(pending);
  return released;
}

void Scheduler::FinishGenerations(std::vector<std::shared_ptr<Entry>> entries) {
  for (const std::shared_ptr<Entry>& e : entries) {
    double start = 0.0;
    {
      std::lock_guard lock(mutex_);
      start = e->generation_start;
    }
    // Speciation, reproduction and the results folder, outside the lock: nothing else touches
    // this project's Project while `finishing` is set.
    Unsaved unsaved;
    unsaved.record = e->project->FinishGeneration();
    unsaved.last = e->project->finished();
    unsaved.seconds = start >= 0.0 ? Now() - start : 0.0;
    unsaved.stats = StatsOf(unsaved.record, unsaved.seconds);
    SaveGeneration(e, std::move(unsaved));
  }
}

void Scheduler::SaveGeneration(const std::shared_ptr<Entry>& e, Unsaved unsaved) {
  {
    ero::Status written = Status::Ok();
    if (e->sink && !unsaved.written) {
      written = e->sink->OnGeneration(unsaved.record, unsaved.last, unsaved.seconds);
      unsaved.written = written.ok();
    }
    const v1::GenerationStats stats = unsaved.stats;
    const bool last = unsaved.last;
    if (written.ok() && e->sink) {
      ProjectProgress progress;
      {
        std::lock_guard lock(mutex_);
        progress = e->progress;
        progress.runtime = Now() - e->submitted;
        progress.history.push_back(stats);
      }
      written = e->sink->OnCheckpoint(*e->project, progress);
    }
    Pending pending;
    {
      std::lock_guard lock(mutex_);
      e->finishing = false;
      if (e->removed) return;
      if (!written.ok() && options_.pause_on_save_error) {
        // Paused, not failed: nothing is lost but the writing, which Resume does again.
        e->state = v1::PROJECT_PAUSED;
        e->error = fmt::format(
            "generation {} could not be saved: {}; paused: `ero resume` saves it and goes on "
            "once the cause is fixed",
            unsaved.record.generation, written.message());
        e->unsaved = std::make_unique<Unsaved>(std::move(unsaved));
        StateChangedLocked(e, pending);
        NotifyLocked(*e, pending, {});
      }
    }
    if (!written.ok() && options_.pause_on_save_error) {
      Run(pending);
      return;
    }
    {
      std::lock_guard lock(mutex_);
      e->unsaved.reset();
      e->error.clear();
      for (const Slot& slot : e->slots) tasks_.erase(slot.id);
      e->progress.history.push_back(stats);
      e->failed = 0;  // counted in the history now
      if (!written.ok() || last) e->ended = Now();
      if (!written.ok()) {
        e->state = v1::PROJECT_FAILED;
        e->error = std::string(written.message());
        e->slots.clear();
        e->queue.clear();
      } else if (last) {
        e->state = v1::PROJECT_FINISHED;
        e->slots.clear();
        e->queue.clear();
      } else {
        QueueGeneration(*e);
      }
      if (e->state != v1::PROJECT_RUNNING && e->state != v1::PROJECT_PAUSED) {
        StateChangedLocked(e, pending);
      }
      NotifyLocked(*e, pending, {stats});
      ServeWaitersLocked(pending);
    }
    Run(pending);
  }
}

std::vector<v1::WorkerInfo> Scheduler::Workers() const {
  std::lock_guard lock(mutex_);
  const double now = Now();
  std::vector<v1::WorkerInfo> list;
  for (const auto& [id, w] : workers_) {
    v1::WorkerInfo info;
    info.set_id(id);
    info.set_name(w.name);
    info.set_threads(static_cast<std::uint32_t>(w.threads));
    info.set_tasks_in_flight(static_cast<std::uint32_t>(w.tasks.size()) +
                             static_cast<std::uint32_t>(replays_.HeldBy(id)));
    info.set_tasks_done(static_cast<std::uint64_t>(w.done));
    info.set_connected_seconds(now - w.registered);
    info.set_idle_seconds(now - w.last_seen);
    list.push_back(std::move(info));
  }
  return list;
}

// Replays ---------------------------------------------------------------------------------------

Status Scheduler::RequestReplay(std::uint64_t project, const Genome& genome, int environment,
                                const EvaluationSeed& seed, int steps_per_frame,
                                ReplayCallback done) {
  if (steps_per_frame < 1 || steps_per_frame > 60) {
    return InvalidArgumentError(
        fmt::format("steps per frame: must be in [1, 60], got {}", steps_per_frame));
  }
  Pending pending;
  {
    std::lock_guard lock(mutex_);
    if (shutdown_) return UnavailableError("the server is shutting down");
    const Entry* e = Find(project);
    if (!e) return NoProject(project);
    if (!e->project) {
      return FailedPreconditionError(
          fmt::format("project {} could not be read: {}", project, e->error));
    }
    const int environments = static_cast<int>(e->environment_options.size());
    if (environment < 0 || environment >= environments) {
      return InvalidArgumentError(fmt::format(
          "environment: project {} has {} (0..{}), got {}", project, environments,
          environments - 1, environment));
    }
    LeasedTask task;
    task.task_id = next_task_++;
    task.project_id = project;
    task.task.environment = environment;
    task.task.seed = TaskSeed(seed, static_cast<std::size_t>(environment));
    task.genome = genome;
    task.options = e->environment_options[static_cast<std::size_t>(environment)];
    task.replay_steps_per_frame = steps_per_frame;
    replays_.Add(std::move(task), std::move(done));
    ServeWaitersLocked(pending);
  }
  Run(pending);
  return Status::Ok();
}

// Time -----------------------------------------------------------------------------------------

void Scheduler::Tick() {
  Pending pending;
  std::vector<std::shared_ptr<Entry>> complete;
  {
    std::lock_guard lock(mutex_);
    const double now = Now();
    // Expired leases, and leases held past the task timeout: queued again, first in line, or
    // given up after max_attempts.
    for (auto& [id, e] : projects_) {
      for (int i = static_cast<int>(e->slots.size()) - 1; i >= 0; --i) {
        Slot& slot = e->slots[static_cast<std::size_t>(i)];
        if (slot.state != Slot::State::kLeased) continue;
        const bool timed_out =
            options_.task_timeout > 0.0 && now - slot.leased_at > options_.task_timeout;
        if (slot.heard + options_.lease_seconds > now && !timed_out) continue;
        const std::uint64_t holder = slot.worker;
        RequeueLocked(*e, i, /*front=*/true);
        ++counters_.expired;
        const std::string why =
            timed_out ? fmt::format("evaluation took over {:g} s", options_.task_timeout)
                      : "its lease ran out (the worker crashed, hung or was cut off)";
        if (LoseAttemptLocked(*e, i, why, holder)) CompleteLocked(e, complete);
      }
    }
    replays_.Expire(now, options_.lease_seconds, options_.task_timeout, options_.max_attempts,
                    pending.replays);
    // Silent workers are forgotten (their leases run out on their own).
    for (auto it = workers_.begin(); it != workers_.end();) {
      it = now - it->second.last_seen > options_.worker_timeout ? workers_.erase(it) : ++it;
    }
    ServeWaitersLocked(pending);
    // Long polls past their wait answer with nothing.
    for (auto it = waiters_.begin(); it != waiters_.end();) {
      if (it->deadline <= now) {
        pending.leases.emplace_back(std::move(it->done), std::vector<LeasedTask>{});
        it = waiters_.erase(it);
      } else {
        ++it;
      }
    }
    // Activity, once a second (Fig. 2.15); halved when it grows past 100 000 samples.
    if (last_sample_ < 0.0 || now - last_sample_ >= 1.0) {
      last_sample_ = now;
      for (auto& [id, e] : projects_) {
        if (e->state != v1::PROJECT_RUNNING && e->state != v1::PROJECT_PAUSED) continue;
        v1::ActivitySample sample;
        sample.set_seconds(now - e->submitted);
        sample.set_in_flight(static_cast<std::uint32_t>(e->in_flight));
        sample.set_queued(static_cast<std::uint32_t>(e->queue.size()));
        std::vector<v1::ActivitySample>& activity = e->progress.activity;
        activity.push_back(sample);
        if (activity.size() > 100000) {
          std::vector<v1::ActivitySample> half;
          for (std::size_t i = 0; i < activity.size(); i += 2) half.push_back(activity[i]);
          activity = std::move(half);
        }
      }
    }
  }
  Run(pending);
  FinishGenerations(std::move(complete));
}

void Scheduler::Shutdown() {
  Pending pending;
  {
    std::lock_guard lock(mutex_);
    shutdown_ = true;
    for (Waiter& w : waiters_) {
      pending.leases.emplace_back(std::move(w.done), UnavailableError("the server is shutting down"));
    }
    waiters_.clear();
    replays_.Cancel(0, UnavailableError("the server is shutting down"), pending.replays);
  }
  Run(pending);
}

Scheduler::Counters Scheduler::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

}  // namespace ero

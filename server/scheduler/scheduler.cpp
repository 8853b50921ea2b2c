// The Scheduler's projects: added, restored, paused, resumed, removed, watched and described;
// the lock and the deferred callbacks. Leases are in scheduler_leases.cpp and
// scheduler_take.cpp, generations in scheduler_generations.cpp.
#include "server/scheduler/scheduler.h"

#include <algorithm>
#include <chrono>
#include <random>
#include <utility>

#include <fmt/format.h>

#include "common/evaluation/evaluation_spec.h"
#include "common/rpc/project_state.h"
#include "common/rpc/task_codec.h"
#include "server/scheduler/scheduler_entry.h"

namespace ero {

Status NoProject(std::uint64_t project) {
  return NotFoundError(fmt::format("no project {}", project));
}

Status NoWorker(std::uint64_t worker) {
  return NotFoundError(fmt::format("unknown worker {}: register again", worker));
}

Status LeaseCancelled() { return CancelledError("the lease call was cancelled"); }

void Scheduler::Entry::SetEvaluation(const EvaluationPlan& plan) {
  check = plan.check;
  for (std::size_t e = 0; e < plan.environments.size(); ++e) {
    auto options = std::make_shared<const EvaluationOptions>(plan.For(e));
    environment_wire.push_back(
        std::make_shared<const v1::EvaluationSpec>(EncodeEvaluation(*options)));
    if (check.substeps > 0) {
      EvaluationOptions finer = *options;
      finer.physics.substeps = check.substeps;
      auto checking = std::make_shared<const EvaluationOptions>(std::move(finer));
      check_wire.push_back(std::make_shared<const v1::EvaluationSpec>(EncodeEvaluation(*checking)));
      check_options.push_back(std::move(checking));
    }
    environment_options.push_back(std::move(options));
  }
}

Scheduler::Scheduler(Options options)
    : options_(std::move(options)), next_project_(std::max<std::uint64_t>(1, options_.first_project_id)) {
  // Task and worker ids differ from one start to the next, so that a result or a heartbeat
  // meant for a server before its restart can never be taken for one of today's tasks.
  std::random_device entropy;
  const std::uint64_t base = (entropy() % 900000 + 100000) * 1000000ull;
  next_task_ = base + 1;
  workers_ = WorkerRegistry(base + 1);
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

void Scheduler::RunDeferred(Deferred& deferred) {
  for (auto& [done, result] : deferred.leases) done(std::move(result));
  for (auto& [callback, event] : deferred.events) callback(event);
  for (auto& call : deferred.calls) call();
  for (auto& due : deferred.replays) due();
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
  entry->SetEvaluation(options.evaluation);
  entry->project = std::make_unique<Project>(std::move(options));
  entry->next = PrepareGeneration(*entry->project);
  entry->sink = std::move(sink);
  entry->submitted_unix = unix_now;
  Deferred deferred;
  {
    std::lock_guard lock(mutex_);
    if (id == 0) id = next_project_++;
    entry->id = id;
    entry->submitted = Now();
    projects_[id] = entry;
    QueueGenerationLocked(*entry);
    ServeWaitersLocked(deferred);
  }
  RunDeferred(deferred);
  return id;
}

void Scheduler::Restore(RestoredProject restored) {
  auto entry = std::make_shared<Entry>();
  entry->SetEvaluation(restored.options.evaluation);
  entry->project = restored.state
                       ? std::make_unique<Project>(std::move(restored.options), *std::move(restored.state))
                       : std::make_unique<Project>(std::move(restored.options));
  if (!entry->project->finished()) entry->next = PrepareGeneration(*entry->project);
  entry->sink = std::move(restored.sink);
  entry->submitted_unix = restored.submitted_unix;
  entry->state = restored.project_state;
  entry->error = restored.error;
  entry->generation = entry->project->generation();
  const double runtime = restored.progress.runtime;
  entry->progress = std::move(restored.progress);
  // The bests whose checks a stop cut off (none for a failed project: nothing goes on).
  std::vector<CheckRequest> unchecked;
  if (entry->sink && !entry->check_options.empty() && entry->state != v1::PROJECT_FAILED) {
    unchecked = entry->sink->UncheckedGenerations();
  }
  Deferred deferred;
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
    for (CheckRequest& request : unchecked) RequestCheckLocked(entry, std::move(request), deferred);
    if (done && entry->state == v1::PROJECT_FINISHED && !ChecksDoneLocked(*entry)) {
      entry->state = v1::PROJECT_RUNNING;  // finished once its checks are in
      entry->finish_when_checked = true;
      entry->ended = -1.0;
    }
    if (!done) {
      QueueGenerationLocked(*entry);
      // The results saved at the last stop count as if they had just come in.
      if (restored.partial_generation == entry->project->generation()) {
        std::map<std::pair<int, int>, int> slot_of;  // (individual, environment) -> slot
        for (int i = 0; i < static_cast<int>(entry->tasks.slots().size()); ++i) {
          const Task& task = entry->tasks.slot(i).task;
          slot_of[{task.individual, task.environment}] = i;
        }
        for (Project::Recorded& r : restored.partial) {
          const auto found = slot_of.find({r.individual, r.environment});
          if (found == slot_of.end()) continue;  // (no such task)
          const int index = found->second;
          TaskSlot& slot = entry->tasks.slot(index);
          if (slot.state != TaskSlot::State::kQueued ||
              !entry->project->Record(slot.task, std::move(r.result))) {
            continue;
          }
          FinishLocked(*entry, index);
          ++entry->progress.tasks_finished;
        }
      }
      if (entry->project->GenerationComplete()) MarkFinishingLocked(entry, complete);
    }
    ServeWaitersLocked(deferred);
  }
  RunDeferred(deferred);
  FinishGenerations(std::move(complete));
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

void Scheduler::StateChangedLocked(const std::shared_ptr<Entry>& e, Deferred& deferred) {
  if (!e->sink) return;
  // The sink is told the state as it is when its turn comes, one change at a time, so that
  // two changes made at once on two threads never reach it out of order.
  deferred.calls.push_back([this, e] {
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
  s.set_tasks_carried(static_cast<std::uint64_t>(e.progress.tasks_carried));
  s.set_tasks_in_flight(static_cast<std::uint32_t>(e.tasks.in_flight()));
  s.set_tasks_queued(static_cast<std::uint32_t>(e.tasks.queue().size()));
  s.set_workers(static_cast<std::uint32_t>(e.tasks.Holders().size()));
  std::uint64_t failed = static_cast<std::uint64_t>(e.tasks.failed + e.failed_unrecorded);
  for (const v1::GenerationStats& g : e.progress.history) failed += g.failed();
  s.set_tasks_failed(failed);
  s.set_runtime_seconds((e.ended >= 0.0 ? e.ended : Now()) - e.submitted);
  s.set_submitted_unix(e.submitted_unix);
  s.set_alarms(static_cast<std::uint32_t>(e.alarms));
  s.set_last_alarm(e.last_alarm);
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

StatusOr<v1::ProjectStatistics> Scheduler::Statistics(std::uint64_t project, bool activity) const {
  std::lock_guard lock(mutex_);
  const Entry* e = Find(project);
  if (!e) return NoProject(project);
  v1::ProjectStatistics s;
  *s.mutable_status() = StatusLocked(*e);
  for (const v1::GenerationStats& g : e->progress.history) *s.add_generations() = g;
  if (activity) {
    for (const v1::ActivitySample& a : e->progress.activity) *s.add_activity() = a;
  }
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
    if (e->finishing || e->speciating) {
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
  Deferred deferred;
  v1::ProjectStatus status;
  std::unique_ptr<Unsaved> retry;
  std::unique_ptr<FailedWrite> rewrite;
  std::shared_ptr<Entry> retried;
  {
    std::lock_guard lock(mutex_);
    Entry* e = Find(project);
    if (!e) return NoProject(project);
    if (!paused && e->state == v1::PROJECT_PAUSED && e->failed_write && !e->writing) {
      // Paused because its last checkpoint could not be written, with the next generation
      // queued: running again once it is written (below; a second failure pauses it again).
      retried = projects_.at(project);
      rewrite = std::move(e->failed_write);
      e->state = v1::PROJECT_RUNNING;
      e->error.clear();
      e->writing = true;
      NotifyLocked(*e, deferred, {});
      StateChangedLocked(retried, deferred);
      ServeWaitersLocked(deferred);
    } else if (!paused && e->state == v1::PROJECT_PAUSED && e->unsaved && !e->finishing) {
      // Paused because its last generation could not be saved: running again once it is
      // saved (below, outside the lock; a second failure pauses it again).
      retried = projects_.at(project);
      retry = std::move(e->unsaved);
      e->state = v1::PROJECT_RUNNING;
      e->finishing = true;
      NotifyLocked(*e, deferred, {});
      StateChangedLocked(retried, deferred);
    } else if (e->state == v1::PROJECT_FINISHED || e->state == v1::PROJECT_FAILED) {
      return FailedPreconditionError(
          fmt::format("project {} is {}: only a {} project can be {}", project,
                      ProjectStateName(e->state), ProjectStateName(from),
                      paused ? "paused" : "resumed"));
    } else if (e->state == from) {  // (already `to`: nothing changes)
      e->state = to;
      NotifyLocked(*e, deferred, {});
      StateChangedLocked(projects_.at(project), deferred);
      if (!paused) ServeWaitersLocked(deferred);
    }
    status = StatusLocked(*e);
  }
  RunDeferred(deferred);
  if (rewrite) {
    FinishGenerations(WriteCheckpoint(retried, std::move(rewrite->write), rewrite->generation));
  } else if (retry) {
    FinishGenerations(SaveGeneration(retried, std::move(*retry)));
  } else {
    return status;
  }
  StatusOr<v1::ProjectStatus> after = Get(project);
  return after.ok() ? after : status;  // (removed meanwhile: as it was)
}

StatusOr<v1::ProjectStatus> Scheduler::Remove(std::uint64_t project) {
  Deferred deferred;
  v1::ProjectStatus status;
  {
    std::lock_guard lock(mutex_);
    Entry* e = Find(project);
    if (!e) return NoProject(project);
    status = StatusLocked(*e);
    status.set_state(v1::PROJECT_REMOVED);
    status.set_tasks_in_flight(0);
    status.set_tasks_queued(0);
    e->removed = true;
    for (auto it = watchers_.begin(); it != watchers_.end();) {
      if (it->second.first == project) {
        v1::WatchEvent event;
        *event.mutable_status() = status;
        deferred.events.emplace_back(std::move(it->second.second), std::move(event));
        it = watchers_.erase(it);
      } else {
        ++it;
      }
    }
    replays_.Cancel(project, NotFoundError(fmt::format("project {} was removed", project)),
                    deferred.replays);
    // Out of the list before the long polls are served (ForgetTasksLocked); a generation being
    // finished holds its own reference.
    const std::shared_ptr<Entry> gone = projects_.at(project);
    projects_.erase(project);
    ForgetTasksLocked(*gone, deferred);
  }
  RunDeferred(deferred);
  return status;
}

StatusOr<std::uint64_t> Scheduler::Watch(std::uint64_t project, WatchCallback callback) {
  Deferred deferred;
  std::uint64_t id = 0;
  {
    std::lock_guard lock(mutex_);
    Entry* e = Find(project);
    if (!e) return NoProject(project);
    id = next_watch_++;
    v1::WatchEvent event;
    *event.mutable_status() = StatusLocked(*e);
    watchers_[id] = {project, callback};
    deferred.events.emplace_back(std::move(callback), std::move(event));
  }
  RunDeferred(deferred);
  return id;
}

void Scheduler::Unwatch(std::uint64_t watch_id) {
  std::lock_guard lock(mutex_);
  watchers_.erase(watch_id);
}

void Scheduler::NotifyLocked(Entry& e, Deferred& deferred,
                             std::vector<v1::GenerationStats> generations) {
  v1::WatchEvent event;
  *event.mutable_status() = StatusLocked(e);
  for (v1::GenerationStats& g : generations) *event.add_generations() = std::move(g);
  for (const auto& [id, watcher] : watchers_) {
    if (watcher.first == e.id) deferred.events.emplace_back(watcher.second, event);
  }
}

// Replays ---------------------------------------------------------------------------------------

Status Scheduler::RequestReplay(std::uint64_t project, const Genome& genome, int environment,
                                const EvaluationSeed& seed, int steps_per_frame,
                                ReplayCallback done) {
  if (steps_per_frame < 1 || steps_per_frame > 60) {
    return InvalidArgumentError(
        fmt::format("steps per frame: must be in [1, 60], got {}", steps_per_frame));
  }
  Deferred deferred;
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
    task.shared_genome = std::make_shared<const Genome>(genome);
    task.options = e->environment_options[static_cast<std::size_t>(environment)];
    task.evaluation = e->environment_wire[static_cast<std::size_t>(environment)];
    task.replay_steps_per_frame = steps_per_frame;
    replays_.Add(std::move(task), std::move(done));
    ServeWaitersLocked(deferred);
  }
  RunDeferred(deferred);
  return Status::Ok();
}

void Scheduler::Shutdown() {
  Deferred deferred;
  {
    std::lock_guard lock(mutex_);
    shutdown_ = true;
    for (Waiter& w : waiters_) {
      deferred.leases.emplace_back(std::move(w.done), UnavailableError("the server is shutting down"));
    }
    waiters_.clear();
    replays_.Cancel(0, UnavailableError("the server is shutting down"), deferred.replays);
  }
  RunDeferred(deferred);
}

Scheduler::Counters Scheduler::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

}  // namespace ero

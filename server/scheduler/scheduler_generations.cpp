// The Scheduler's generations: one queued as tasks, finished (speciation, reproduction) and
// saved by the project's sink outside the lock, and the next one queued.
#include "server/scheduler/scheduler.h"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "server/scheduler/scheduler_entry.h"
#include "server/scheduler/task_order.h"

namespace ero {
namespace {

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

std::vector<double> Scheduler::PredictCosts(const Project& project) const {
  if (!options_.longest_first) return {};
  const int max_parts = project.options().evaluation.base.validity.max_parts;
  std::vector<double> costs;
  int individual = -1;
  double cost = 0.0;
  for (const Task& task : project.Tasks()) {
    if (task.individual != individual) {  // (an individual's environments are in a row)
      individual = task.individual;
      cost = PredictedCost(project.GenomeOf(task), max_parts);
    }
    costs.push_back(cost);
  }
  return costs;
}

void Scheduler::QueueGenerationLocked(Entry& e) {
  e.generation = e.project->generation();
  const std::vector<Task> tasks = e.project->Tasks();
  e.tasks.Reset(tasks, next_task_,
                e.next_costs.size() == tasks.size() ? LongestFirst(e.next_costs)
                                                    : std::vector<int>{});
  for (int i = 0; i < static_cast<int>(e.tasks.slots().size()); ++i) {
    tasks_[e.tasks.slot(i).id] = {e.id, i};
  }
  e.progress.tasks_generated += static_cast<long>(e.tasks.slots().size());
}

void Scheduler::MarkFinishingLocked(const std::shared_ptr<Entry>& e,
                                    std::vector<std::shared_ptr<Entry>>& complete) {
  if (e->finishing) return;
  e->finishing = true;
  complete.push_back(e);
}

void Scheduler::FinishGenerations(std::vector<std::shared_ptr<Entry>> entries) {
  for (const std::shared_ptr<Entry>& e : entries) {
    double start = 0.0;
    {
      std::lock_guard lock(mutex_);
      start = e->tasks.generation_start;
    }
    // Speciation, reproduction and the results folder, outside the lock: nothing else touches
    // this project's Project while `finishing` is set.
    Unsaved unsaved;
    unsaved.record = e->project->FinishGeneration();
    unsaved.last = e->project->finished();
    if (!unsaved.last) e->next_costs = PredictCosts(*e->project);
    unsaved.seconds = start >= 0.0 ? Now() - start : 0.0;
    unsaved.stats = StatsOf(unsaved.record, unsaved.seconds);
    SaveGeneration(e, std::move(unsaved));
  }
}

void Scheduler::SaveGeneration(const std::shared_ptr<Entry>& e, Unsaved unsaved) {
  // The results folder, then the checkpoint (outside the lock).
  Status written = Status::Ok();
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
  Deferred deferred;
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
      StateChangedLocked(e, deferred);
      NotifyLocked(*e, deferred, {});
    } else {
      GoOnLocked(e, written, last, stats, deferred);
    }
  }
  RunDeferred(deferred);
}

void Scheduler::GoOnLocked(const std::shared_ptr<Entry>& e, const Status& written, bool last,
                           const v1::GenerationStats& stats, Deferred& deferred) {
  e->unsaved.reset();
  e->error.clear();
  for (const TaskSlot& slot : e->tasks.slots()) tasks_.erase(slot.id);
  e->progress.history.push_back(stats);
  if (!written.ok() || last) e->ended = Now();
  if (!written.ok()) {
    e->state = v1::PROJECT_FAILED;
    e->error = std::string(written.message());
    e->tasks.Clear();
  } else if (last) {
    e->state = v1::PROJECT_FINISHED;
    e->tasks.Clear();
  } else {
    QueueGenerationLocked(*e);
  }
  if (e->state != v1::PROJECT_RUNNING && e->state != v1::PROJECT_PAUSED) {
    StateChangedLocked(e, deferred);
  }
  NotifyLocked(*e, deferred, {stats});
  ServeWaitersLocked(deferred);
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

}  // namespace ero

// The Scheduler's generations: one queued as tasks, finished (reproduction) outside the lock,
// the next one queued, then split into species and saved by the project's sink while it is
// evaluated.
#include "server/scheduler/scheduler.h"

#include <algorithm>
#include <cassert>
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
  // (The rate of the evaluations made: the elites' carried over took no time.)
  s.set_evaluations_per_second(seconds > 0.0 ? (record.evaluations - record.carried) / seconds
                                             : 0.0);
  return s;
}

}  // namespace

Scheduler::NextGeneration Scheduler::PrepareGeneration(const Project& project) const {
  NextGeneration next;
  next.generation = project.generation();
  const int max_parts = project.options().evaluation.base.validity.max_parts;
  const std::vector<Individual>& population = project.evolution().population();
  for (const Individual& individual : population) {
    next.genomes.push_back(std::make_shared<const Genome>(individual.genome));
  }
  if (options_.longest_first) {  // one cost per task (an elite carried over has none)
    std::vector<double> cost(population.size(), -1.0);
    for (const Task& task : project.Tasks()) {
      const auto i = static_cast<std::size_t>(task.individual);
      if (cost[i] < 0.0) cost[i] = PredictedCost(population[i], max_parts);
      next.costs.push_back(cost[i]);
    }
  }
  return next;
}

void Scheduler::QueueGenerationLocked(Entry& e) {
  e.generation = e.project->generation();
  const std::vector<Task> tasks = e.project->Tasks();
  if (e.next.generation != e.generation) e.next = PrepareGeneration(*e.project);  // (not made)
  e.genomes = std::move(e.next.genomes);
  e.tasks.Reset(tasks, next_task_,
                e.next.costs.size() == tasks.size() ? LongestFirst(e.next.costs)
                                                    : std::vector<int>{});
  e.next = {};
  for (int i = 0; i < static_cast<int>(e.tasks.slots().size()); ++i) {
    tasks_[e.tasks.slot(i).id] = {e.id, i};
  }
  CountGenerationLocked(e);
}

void Scheduler::CountGenerationLocked(Entry& e) {
  e.generation = e.project->generation();
  e.progress.tasks_generated += static_cast<long>(e.tasks.slots().size());
  e.progress.tasks_carried += static_cast<long>(e.project->evolution().population().size() *
                                                e.environment_options.size()) -
                              static_cast<long>(e.tasks.slots().size());
}

void Scheduler::StartStreamingLocked(Entry& e, Deferred& deferred) {
  for (const TaskSlot& slot : e.tasks.slots()) tasks_.erase(slot.id);
  e.failed_unrecorded = e.tasks.failed;
  e.tasks.Clear();
  deferred.released.push_back(std::move(e.genomes));
  e.genomes.assign(static_cast<std::size_t>(std::max(0, e.project->options().evolution.population_size)),
                   nullptr);
  e.next = {};
  e.streaming = true;
  e.streamed_any = false;
  e.coming = static_cast<long>(e.genomes.size() * e.environment_options.size());
  e.early.clear();
}

void Scheduler::QueueChildLocked(Entry& e, int individual, std::shared_ptr<const Genome> genome,
                                 const std::vector<Task>& tasks, double cost, double boundary_start,
                                 Deferred& deferred) {
  const auto i = static_cast<std::size_t>(individual);
  if (e.genomes.size() <= i) e.genomes.resize(i + 1);
  e.genomes[i] = std::move(genome);
  e.coming = std::max(0L, e.coming - static_cast<long>(e.environment_options.size()));
  if (tasks.empty()) return;  // (an elite carried over)
  if (!e.streamed_any && e.state == v1::PROJECT_RUNNING) {
    // The workers waited from the last result to the first task of the next generation.
    ++counters_.boundaries;
    counters_.boundary_seconds += Now() - boundary_start;
  }
  e.streamed_any = true;
  for (const Task& task : tasks) {
    const int index = e.tasks.Add(task, next_task_, options_.longest_first ? cost : 0.0);
    tasks_[e.tasks.slot(index).id] = {e.id, index};
  }
  ServeWaitersLocked(deferred);
}

Project::ChildReady Scheduler::StreamTo(Entry& e, double boundary_start) {
  const int max_parts = e.project->options().evaluation.base.validity.max_parts;
  return [this, &e, max_parts, boundary_start](int individual, const Individual& child,
                                               std::vector<Task> tasks) {
    // The genome's copy for the tasks and its predicted cost outside the lock.
    auto genome = std::make_shared<const Genome>(child.genome);
    const double cost = PredictedCost(child, max_parts);
    Deferred deferred;
    {
      std::lock_guard lock(mutex_);
      if (!e.removed) {
        QueueChildLocked(e, individual, std::move(genome), tasks, cost, boundary_start, deferred);
      }
    }
    RunDeferred(deferred);
    if (options_.on_child_queued) options_.on_child_queued(individual);
  };
}

void Scheduler::QueueStreamedLocked(Entry& e) {
  e.streaming = false;
  assert(e.tasks.slots().size() == e.project->Tasks().size());
  CountGenerationLocked(e);
  for (Entry::Early& r : std::exchange(e.early, {})) {
    // (The project takes every result of a task it listed; one it did not would be evaluated
    // again rather than leave the generation waiting.)
    if (!RecordLocked(e, r.slot, std::move(r.result), r.wall_seconds)) {
      e.tasks.Requeue(r.slot, /*front=*/true);
    }
  }
}

void Scheduler::MarkFinishingLocked(const std::shared_ptr<Entry>& e,
                                    std::vector<std::shared_ptr<Entry>>& complete) {
  if (e->finishing) return;
  if (e->writing || e->failed_write) {  // the last generation's checkpoint first
    e->finish_after_write = true;
    return;
  }
  e->finishing = true;
  complete.push_back(e);
}

void Scheduler::FinishGenerations(std::vector<std::shared_ptr<Entry>> entries) {
  // (A checkpoint's writing may find the next generation complete: it is finished here too.)
  while (!entries.empty()) {
    const std::shared_ptr<Entry> e = entries.back();
    entries.pop_back();
    double start = 0.0;
    Unsaved unsaved;
    unsaved.boundary_start = Now();
    bool streaming = false;
    {
      Deferred deferred;
      {
        std::lock_guard lock(mutex_);
        start = e->tasks.generation_start;
        streaming = options_.stream_generations && !e->removed && !e->project->last_generation();
        if (streaming) StartStreamingLocked(*e, deferred);
      }
      RunDeferred(deferred);
    }
    // Reproduction outside the lock: nothing else touches this project's Project while
    // `finishing` is set (results of a streamed generation wait in Entry::early). The next
    // generation's speciation waits for its checkpoint's writing, while it is evaluated.
    Project::ChildReady ready;
    if (streaming) ready = StreamTo(*e, unsaved.boundary_start);
    unsaved.record = e->project->FinishGeneration(Project::Speciation::kLater, ready);
    unsaved.last = e->project->finished();
    if (!e->check_options.empty()) {  // the best's integration check, while the next is run
      const GenerationRecord& r = unsaved.record;
      const auto best = static_cast<std::size_t>(r.best);
      CheckRequest request{r.generation, r.population[best].id, r.population[best].genome,
                           r.results[best].seed, r.best_fitness};
      Deferred deferred;
      {
        std::lock_guard lock(mutex_);
        if (!e->removed) RequestCheckLocked(e, std::move(request), deferred);
      }
      RunDeferred(deferred);
    }
    if (!unsaved.last && !streaming) e->next = PrepareGeneration(*e->project);
    unsaved.seconds = start >= 0.0 ? Now() - start : 0.0;
    unsaved.stats = StatsOf(unsaved.record, unsaved.seconds);
    for (std::shared_ptr<Entry>& next : SaveGeneration(e, std::move(unsaved))) {
      entries.push_back(std::move(next));
    }
  }
}

std::vector<std::shared_ptr<Scheduler::Entry>> Scheduler::SaveGeneration(
    const std::shared_ptr<Entry>& e, Unsaved unsaved) {
  // The progress is taken now; the generation's rows (the results folder), the next
  // generation's speciation and the checkpoint follow, in that order, while the next generation
  // is evaluated (WriteCheckpoint); the last generation's rows and checkpoint are written before
  // the project finishes.
  const bool last = unsaved.last;
  const int generation = unsaved.record.generation;
  Status written = Status::Ok();
  if (e->sink && last && !unsaved.written) {
    written = e->sink->OnGeneration(unsaved.record, last, unsaved.seconds);
    unsaved.written = written.ok();
  }
  const v1::GenerationStats stats = unsaved.stats;
  ProjectSink::CheckpointWrite write;
  if (written.ok() && e->sink) {
    ProjectProgress progress;
    {
      std::lock_guard lock(mutex_);
      progress = e->progress;
      progress.runtime = Now() - e->submitted;
      progress.history.push_back(stats);
    }
    write = Checkpoint(*e, std::move(progress));
  }
  // The next generation split into species before its checkpoint, after the rows.
  if (written.ok() && e->project->speciation_pending()) write = SpeciationFirst(*e, std::move(write));
  if (write && e->sink && !unsaved.written) {
    write = RowsFirst(*e->sink, std::move(unsaved.record), unsaved.seconds, std::move(write));
  }
  if (write && last) {  // written before the project finishes
    written = write();
    write = nullptr;
  }
  Deferred deferred;
  std::vector<std::shared_ptr<Entry>> complete;
  {
    std::lock_guard lock(mutex_);
    e->finishing = false;
    if (e->removed) return {};
    if (!written.ok() && options_.pause_on_save_error) {
      // Paused, not failed: nothing is lost but the writing, which Resume does again.
      PauseUnsavedLocked(e, SaveError(generation, written), deferred);
      unsaved.boundary_start = -1.0;
      e->unsaved = std::make_unique<Unsaved>(std::move(unsaved));
    } else {
      const bool streamed = e->streaming;
      GoOnLocked(e, written, last, stats, deferred);
      if (unsaved.boundary_start >= 0.0 && e->state == v1::PROJECT_RUNNING && !last &&
          !streamed) {
        ++counters_.boundaries;
        counters_.boundary_seconds += Now() - unsaved.boundary_start;
      }
      // The rows, the speciation and the checkpoint are done while the next generation is
      // evaluated (it is not finished before: MarkFinishingLocked).
      e->writing = static_cast<bool>(write);
      e->speciating = e->writing && e->project->speciation_pending();
      // A generation of elites alone, every result carried over, is complete at once.
      if ((e->state == v1::PROJECT_RUNNING || e->state == v1::PROJECT_PAUSED) &&
          e->project->GenerationComplete()) {
        MarkFinishingLocked(e, complete);
      }
    }
  }
  RunDeferred(deferred);
  if (!write) return complete;
  return WriteCheckpoint(e, std::move(write), generation);
}

ProjectSink::CheckpointWrite Scheduler::Checkpoint(Entry& e, ProjectProgress progress) {
  struct Made {
    ProjectProgress progress;
    ProjectSink::CheckpointWrite write;  // the sink's, once prepared
  };
  auto made = std::make_shared<Made>(Made{std::move(progress), nullptr});
  return [&e, made]() -> Status {
    if (!made->write) {  // (prepared again after a failure to prepare)
      ERO_ASSIGN_OR_RETURN(made->write, e.sink->PrepareCheckpoint(*e.project, made->progress));
      if (!made->write) made->write = [] { return Status::Ok(); };
    }
    return made->write();
  };
}

ProjectSink::CheckpointWrite Scheduler::SpeciationFirst(Entry& e,
                                                        ProjectSink::CheckpointWrite then) {
  // (`e` by reference, as Checkpoint's: a writing kept in e.failed_write must not keep e alive.)
  return [this, &e, then = std::move(then)]() -> Status {
    if (e.project->speciation_pending()) {  // (not again after a failure of `then`)
      e.project->Speciate();
      std::lock_guard lock(mutex_);
      e.speciating = false;
    }
    return then ? then() : Status::Ok();
  };
}

ProjectSink::CheckpointWrite Scheduler::RowsFirst(ProjectSink& sink, GenerationRecord record,
                                                  double seconds,
                                                  ProjectSink::CheckpointWrite checkpoint) {
  struct Rows {
    GenerationRecord record;
    double seconds = 0.0;
    bool written = false;
  };
  auto rows = std::make_shared<Rows>(Rows{std::move(record), seconds, false});
  return [&sink, rows, checkpoint = std::move(checkpoint)]() -> Status {
    if (!rows->written) {  // (run again after a failure)
      ERO_RETURN_IF_ERROR(sink.OnGeneration(rows->record, false, rows->seconds));
      rows->written = true;
    }
    return checkpoint();
  };
}

std::string Scheduler::SaveError(int generation, const Status& status) {
  return fmt::format("generation {} could not be saved: {}; paused: `ero resume` saves it and "
                     "goes on once the cause is fixed",
                     generation, status.message());
}

std::vector<std::shared_ptr<Scheduler::Entry>> Scheduler::WriteCheckpoint(
    const std::shared_ptr<Entry>& e, ProjectSink::CheckpointWrite write, int generation) {
  const double start = Now();
  const Status written = write();
  Deferred deferred;
  std::vector<std::shared_ptr<Entry>> complete;
  {
    std::lock_guard lock(mutex_);
    counters_.checkpoint_write_seconds += Now() - start;
    e->writing = false;
    if (e->removed) return {};
    if (!written.ok() && options_.pause_on_save_error) {
      // The next generation stays queued, and its results are taken; Resume writes this again
      // and then finishes the generation if it is complete.
      PauseUnsavedLocked(e, SaveError(generation, written), deferred);
      e->failed_write = std::make_unique<FailedWrite>(FailedWrite{std::move(write), generation});
    } else if (!written.ok()) {
      ForgetTasksLocked(*e, deferred);  // (the next generation's, leased or not)
      e->state = v1::PROJECT_FAILED;
      e->error = std::string(written.message());
      e->tasks.Clear();
      e->ended = Now();
      StateChangedLocked(e, deferred);
      NotifyLocked(*e, deferred, {});
    } else if (e->finish_after_write) {
      e->finish_after_write = false;
      MarkFinishingLocked(e, complete);
    }
  }
  RunDeferred(deferred);
  return complete;
}

void Scheduler::PauseUnsavedLocked(const std::shared_ptr<Entry>& e, std::string error,
                                   Deferred& deferred) {
  e->state = v1::PROJECT_PAUSED;
  e->error = std::move(error);
  StateChangedLocked(e, deferred);
  NotifyLocked(*e, deferred, {});
}

void Scheduler::GoOnLocked(const std::shared_ptr<Entry>& e, const Status& written, bool last,
                           const v1::GenerationStats& stats, Deferred& deferred) {
  e->unsaved.reset();
  e->error.clear();
  // (A streamed generation's tasks are the next generation's, already out.)
  const bool streamed = e->streaming && written.ok() && !last;
  if (!streamed) {
    for (const TaskSlot& slot : e->tasks.slots()) {
      tasks_.erase(slot.id);
      if (e->streaming) DropHoldersLocked(slot);
    }
    e->streaming = false;
    e->early.clear();
  }
  e->progress.history.push_back(stats);
  e->failed_unrecorded = 0;
  // (A last generation whose best's check is still out finishes once it is in.)
  const bool finished = last && ChecksDoneLocked(*e);
  if (!written.ok() || finished) e->ended = Now();
  if (!written.ok()) {
    e->state = v1::PROJECT_FAILED;
    e->error = std::string(written.message());
    e->tasks.Clear();
  } else if (last) {
    if (finished) {
      e->state = v1::PROJECT_FINISHED;
    } else {
      e->finish_when_checked = true;
    }
    e->tasks.Clear();
  } else if (streamed) {
    QueueStreamedLocked(*e);
  } else {
    deferred.released.push_back(std::move(e->genomes));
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
      // (Not while a checkpoint is written: its transaction drops the partial results saved.)
      if (!e->project || !e->sink || e->finishing || e->writing || e->project->finished() ||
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

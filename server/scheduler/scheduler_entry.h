// The Scheduler's own records (scheduler.h), shared by its five source files: scheduler.cpp
// (projects, statuses, watchers), scheduler_leases.cpp (workers, lease calls, results),
// scheduler_take.cpp (what a lease gives), scheduler_time.cpp (expiry, long polls' ends,
// activity) and scheduler_generations.cpp (a generation queued, finished and saved). Not for
// other users.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <optional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "common/evaluation/evaluation_spec.h"
#include "server/scheduler/scheduler.h"
#include "server/scheduler/task_table.h"

namespace ero {

// A finished generation not yet (all) in its sink's hands.
struct Scheduler::Unsaved {
  GenerationRecord record;
  bool last = false;
  double seconds = 0.0;
  v1::GenerationStats stats;
  bool written = false;  // OnGeneration succeeded; only the checkpoint is left
  double boundary_start = -1.0;  // when its last result came (none for a retry)
};

// A checkpoint whose writing failed after the next generation was queued: Resume writes it.
struct Scheduler::FailedWrite {
  ProjectSink::CheckpointWrite write;
  int generation = 0;
};

struct Scheduler::NextGeneration {
  int generation = -1;        // the project's generation it was made for
  std::vector<double> costs;  // each task's predicted cost (task_order.h); empty: queue order
  std::vector<std::shared_ptr<const Genome>> genomes;  // each individual's
};

struct Scheduler::Entry {
  std::uint64_t id = 0;
  std::unique_ptr<Project> project;
  std::unique_ptr<ProjectSink> sink;
  // Per environment, and encoded for the wire once (not per task).
  std::vector<std::shared_ptr<const EvaluationOptions>> environment_options;
  std::vector<std::shared_ptr<const v1::EvaluationSpec>> environment_wire;
  // The integration check of each generation's best (EvaluationPlan::check): the same per
  // environment at the check's substeps; empty when the project checks none.
  std::vector<std::shared_ptr<const EvaluationOptions>> check_options;
  std::vector<std::shared_ptr<const v1::EvaluationSpec>> check_wire;
  RunCheckOptions check;
  // All of the above from `plan`.
  void SetEvaluation(const EvaluationPlan& plan);
  struct PendingCheck {
    CheckRequest request;
    // Later generations' bests that are the same test (an elite still best): reported with it.
    std::vector<CheckRequest> followers;
    std::vector<double> fitness;  // per environment, as they come
    int missing = 0;
    std::string error;            // the first environment's that was given up
  };
  std::map<int, PendingCheck> checks;  // in flight, by generation
  // The last check reported, and what it tested: a best with the same genome and seeds scores
  // the same, so it is not tested again.
  std::optional<CheckReport> last_check;
  std::optional<CheckRequest> last_checked;
  int reports_in_flight = 0;  // reports made, not yet in the sink's hands
  // The last generation is done and its checks are not: finished once they are.
  bool finish_when_checked = false;
  int alarms = 0;          // bests whose check lost more than its alarm_loss (each once)
  std::string last_alarm;  // what the last alarm said
  v1::ProjectState state = v1::PROJECT_RUNNING;
  std::string error;
  std::string error_name;  // a broken project's name
  bool finishing = false;  // a generation is being finished outside the lock
  bool writing = false;    // the last generation's checkpoint is being written outside it
  bool finish_after_write = false;  // and the generation after was complete meanwhile
  bool speciating = false;  // the writing is splitting the current generation into species
  // While `finishing`: the next generation's tasks are queued child by child as it is made
  // (Options::stream_generations), in `tasks`; their results wait in `early` for the project.
  bool streaming = false;
  bool streamed_any = false;  // a task of the generation streamed was queued
  long coming = 0;            // its tasks still to be made (the children not yet queued's)
  int failed_unrecorded = 0;  // the tasks the generation before gave up, until its stats are in
                              // the history (its task table is gone: the status counts these)
  // Its queued tasks may be leased now: running, and not finishing a generation but one streamed.
  bool leasing() const { return state == v1::PROJECT_RUNNING && (!finishing || streaming); }
  struct Early {
    Task task;
    EvaluationResult result;
    double wall_seconds = 0.0;
    int slot = 0;
  };
  std::vector<Early> early;
  std::atomic<bool> removed{false};
  int generation = 0;        // the project's, kept here so that status never reads the
                             // Project while a generation is being finished outside the lock
  std::mutex sink_state;     // orders the sink's state changes (taken before mutex_, never after)
  TaskTable tasks;           // the current generation's
  // The generation queued next as PrepareGeneration made it outside the lock (when the project
  // is added or restored, and after each generation), and the current one's genomes, one per
  // individual.
  NextGeneration next;
  std::vector<std::shared_ptr<const Genome>> genomes;
  std::uint64_t last_served = 0;  // lease_sequence_ when it last had a task leased
  // A generation its sink could not save (Options::pause_on_save_error): Resume saves it.
  std::unique_ptr<Unsaved> unsaved;
  std::unique_ptr<FailedWrite> failed_write;  // (the same, after the next generation was queued)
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
  std::function<bool()> cancelled;  // the caller gave up on the call (none: never)
};

// Callbacks made due under the lock, run by RunDeferred once it is released.
struct Scheduler::Deferred {
  std::vector<std::pair<LeaseCallback, StatusOr<std::vector<LeasedTask>>>> leases;
  std::vector<std::pair<WatchCallback, v1::WatchEvent>> events;
  std::vector<std::function<void()>> calls;  // sinks' state changes
  std::vector<ReplayJobs::Due> replays;
  // Finished generations' genomes (Entry::genomes), freed once the lock is released.
  std::vector<std::vector<std::shared_ptr<const Genome>>> released;
};

Status NoProject(std::uint64_t project);
Status NoWorker(std::uint64_t worker);
Status LeaseCancelled();  // a long poll whose caller has gone

}  // namespace ero

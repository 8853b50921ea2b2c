// Where a project's results go (its results folder, its checkpoints), as the scheduler
// (scheduler.h) hands them over: finished generations, the integration checks of their bests,
// checkpoints and changes of state; and what a project read back from disk gives the scheduler.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/evaluation/evaluation_options.h"
#include "common/genome/genome.h"
#include "common/status/status.h"
#include "ero/v1/service.pb.h"
#include "server/project/project.h"
#include "server/project/robustness_file.h"

namespace ero {

// A project's progress as the scheduler counts it (2.3.1): what a checkpoint keeps besides the
// project itself.
struct ProjectProgress {
  long tasks_generated = 0;  // before the current generation's tasks
  long tasks_carried = 0;    // results carried over instead (ProjectOptions::carry_elites)
  long tasks_finished = 0;
  double simulating = 0.0;   // worker seconds spent on its tasks
  double runtime = 0.0;      // seconds since submission, pauses and restarts included
  std::vector<v1::GenerationStats> history;
  std::vector<v1::ActivitySample> activity;
};

// Where a project's finished generations go (its results folder, its checkpoints). Called
// outside the scheduler's lock, one call at a time per project, in order.
class ProjectSink {
 public:
  virtual ~ProjectSink() = default;
  // A finished generation's rows. `seconds`: wall time from the generation's first lease to its
  // last result. Called at the start of the checkpoint's writing, while the next generation is
  // evaluated (docs/performance.md, goal 3), or for the last generation before
  // PrepareCheckpoint. An error pauses the project (Options::pause_on_save_error; Resume calls
  // it again) or fails it.
  virtual Status OnGeneration(const GenerationRecord& record, bool last, double seconds) = 0;
  // When a generation is finished: the project as it goes on (the next generation made, or
  // finished) and its progress. A server checkpoints here. An error pauses or fails the project
  // as OnGeneration's does.
  virtual Status OnCheckpoint(const Project&, const ProjectProgress&) { return Status::Ok(); }
  // OnCheckpoint in two halves, so that the writing overlaps the next generation's evaluation
  // (goal 3): called where OnCheckpoint is, after the generation's OnGeneration, once the next
  // generation is queued and split into species and before it is finished (the project's
  // state is at rest meanwhile; its results are not part of it), it takes what it needs of the
  // project and returns the writing, which the scheduler runs at once; a failing preparation
  // or writing pauses or fails the project as a failing OnCheckpoint does, and Resume does
  // again what failed (OnGeneration only if it failed). The last generation's is written
  // before the project finishes. By default OnCheckpoint, at once, and an empty writing: a
  // sink that writes its checkpoint again after a failure without taking it again (a
  // server's: it keeps it encoded) overrides this.
  using CheckpointWrite = std::function<Status()>;
  virtual StatusOr<CheckpointWrite> PrepareCheckpoint(const Project& project,
                                                      const ProjectProgress& progress) {
    ERO_RETURN_IF_ERROR(OnCheckpoint(project, progress));
    return CheckpointWrite([] { return Status::Ok(); });
  }
  // The project was paused, resumed, finished or failed (`error` says why).
  virtual void OnStateChange(v1::ProjectState, const std::string& /*error*/) {}
  // The server is stopping: the current generation's results so far, to take back at the
  // next start.
  virtual void OnStop(int /*generation*/, const std::vector<Project::Recorded>& /*results*/) {}
  // A generation's best was checked (EvaluationPlan::check), in any order of generations, on
  // whichever thread the check's result came; an error is logged, not fatal: the check is a
  // report on the run, not part of it.
  virtual Status OnCheck(const CheckReport&) { return Status::Ok(); }
  // Once restored: the finished generations whose best has no check recorded (those in flight
  // at the last stop), to check again.
  virtual std::vector<CheckRequest> UncheckedGenerations() { return {}; }
};

// A project read back from a server's disk.
struct RestoredProject {
  std::uint64_t id = 0;
  ProjectOptions options;
  std::optional<ProjectState> state;  // none: no generation had finished; start afresh
  ProjectProgress progress;
  v1::ProjectState project_state = v1::PROJECT_RUNNING;
  std::string error;
  double submitted_unix = 0.0;
  std::unique_ptr<ProjectSink> sink;
  // Results of the current generation saved at the last stop (OnStop); others are dropped.
  int partial_generation = -1;
  std::vector<Project::Recorded> partial;
};

}  // namespace ero

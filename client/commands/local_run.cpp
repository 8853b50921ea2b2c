#include "client/commands/local_run.h"

#include <fmt/format.h>

#include <chrono>
#include <future>
#include <thread>
#include <utility>

#include "common/io/dir_lock.h"
#include "common/spec/spec_text.h"
#include "server/core/stored_project.h"
#include "server/http/dashboard.h"
#include "server/project/results_writer.h"
#include "server/scheduler/scheduler.h"
#include "worker/sim/evaluation.h"
#include "worker/sim/replay_recorder.h"

namespace ero {
namespace {

namespace fs = std::filesystem;

// The run's folder and state (server/core/stored_project.h), the progress lines; stops the
// workers when the project ends.
class LocalSink : public ProjectSink {
 public:
  LocalSink(std::unique_ptr<ProjectSink> stored, const Progress& progress, Scheduler& scheduler,
            const LocalRunExtras* extras)
      : stored_(std::move(stored)), progress_(progress), scheduler_(scheduler), extras_(extras) {}

  Status OnGeneration(const GenerationRecord& record, bool last, double seconds) override {
    ERO_RETURN_IF_ERROR(stored_->OnGeneration(record, last, seconds));
    if (progress_) progress_(record, seconds);
    return Status::Ok();
  }
  Status OnCheckpoint(const Project& project, const ProjectProgress& progress) override {
    return stored_->OnCheckpoint(project, progress);
  }
  StatusOr<CheckpointWrite> PrepareCheckpoint(const Project& project,
                                              const ProjectProgress& progress) override {
    return stored_->PrepareCheckpoint(project, progress);
  }
  void OnStateChange(v1::ProjectState state, const std::string& error) override {
    stored_->OnStateChange(state, error);
    if (state == v1::PROJECT_FINISHED || state == v1::PROJECT_FAILED) scheduler_.Shutdown();
  }
  void OnStop(int generation, const std::vector<Project::Recorded>& results) override {
    stored_->OnStop(generation, results);
  }
  Status OnCheck(const CheckReport& report) override {
    const Status written = stored_->OnCheck(report);
    if (extras_ && extras_->checked) extras_->checked(report);
    return written;
  }
  std::vector<CheckRequest> UncheckedGenerations() override {
    return stored_->UncheckedGenerations();
  }

 private:
  std::unique_ptr<ProjectSink> stored_;
  const Progress& progress_;
  Scheduler& scheduler_;
  const LocalRunExtras* extras_;
};

// Lease() made synchronous.
StatusOr<std::vector<LeasedTask>> LeaseAndWait(Scheduler& scheduler, std::uint64_t worker) {
  std::promise<StatusOr<std::vector<LeasedTask>>> promise;
  std::future<StatusOr<std::vector<LeasedTask>>> future = promise.get_future();
  // No Tick() runs here, so the wait lasts until tasks are queued or the run ends.
  scheduler.Lease(worker, 1, 1.0, [&promise](StatusOr<std::vector<LeasedTask>> tasks) {
    promise.set_value(std::move(tasks));
  });
  return future.get();
}

// The run's folder made ready: locked, its project given to the scheduler (afresh, or from its
// state), or found finished.
struct Prepared {
  DirectoryLock lock;
  std::shared_ptr<StoredFolder> stored;
  std::uint64_t project = 0;
  int resumed_at = -1;
  bool finished = false;  // nothing to run
};

constexpr std::uint64_t kProject = 1;

// Checks the stored spec of an unfinished run against `spec`; a run that failed last time
// (a full disk) is marked running, to go on.
Status CheckUnfinished(const fs::path& folder, const v1::ProjectSpec& spec) {
  StatusOr<std::unique_ptr<StateDb>> opened = StateDb::Open(RunStateDatabase(folder));
  if (!opened.ok()) {
    return FailedPreconditionError(fmt::format(
        "{}: its unfinished run cannot go on: {}; pass --overwrite to start it again",
        folder.string(), opened.status().message()));
  }
  std::unique_ptr<StateDb> db = *std::move(opened);
  if (const std::string difference = SpecDifference(db->spec(), spec); !difference.empty()) {
    return FailedPreconditionError(fmt::format(
        "{} holds an unfinished run of another spec ({}): run its own spec ({}) to go on, or "
        "pass --overwrite to replace it",
        folder.string(), difference, (folder / "spec.txtpb").string()));
  }
  if (db->state() == v1::PROJECT_FAILED) return db->SetState(v1::PROJECT_RUNNING);
  return Status::Ok();
}

// Goes on with the unfinished run in `folder` from its state.
Status ResumeFolder(Prepared& prepared, const v1::ProjectSpec& spec, Scheduler& scheduler,
                    const Progress& progress, const LocalRunExtras* extras) {
  const fs::path& folder = prepared.stored->path;
  ERO_RETURN_IF_ERROR(CheckUnfinished(folder, spec));
  StoredRecovery found = RecoverStored(kProject, prepared.stored);
  if (found.kind != StoredRecovery::Kind::kRestored) {
    return FailedPreconditionError(
        fmt::format("{}: its unfinished run cannot go on: {}; pass --overwrite to start it again",
                    folder.string(),
                    found.kind == StoredRecovery::Kind::kRemoved ? "it was removed" : found.error));
  }
  RestoredProject& restored = found.project;
  // Stopped after its last checkpoint, before tidying up: finished, once the checks of its
  // generations' bests cut off by the stop are made (the scheduler makes them).
  if (restored.state && restored.state->finished &&
      (!restored.sink || restored.sink->UncheckedGenerations().empty())) {
    prepared.finished = true;
    return Status::Ok();
  }
  prepared.resumed_at = restored.state ? restored.state->evolution.generation : 0;
  restored.project_state = v1::PROJECT_RUNNING;
  restored.sink =
      std::make_unique<LocalSink>(std::move(restored.sink), progress, scheduler, extras);
  scheduler.Restore(std::move(restored));
  prepared.project = kProject;
  return Status::Ok();
}

// Refusals of what the folder holds, before anything is written into it.
Status RefuseContents(FolderContents contents, const fs::path& folder, const FolderPolicy& policy) {
  const std::string name = folder.string();
  switch (contents) {
    case FolderContents::kFile:
      return FailedPreconditionError(fmt::format("{} is a file, not a folder", name));
    case FolderContents::kOther:
      return FailedPreconditionError(
          fmt::format("{} is not empty and holds no run: choose a new or empty --out", name));
    default:
      break;
  }
  if (policy.resume_only && contents != FolderContents::kUnfinished) {
    return FailedPreconditionError(
        fmt::format("--resume: {} holds no unfinished run{}", name,
                    contents == FolderContents::kFinished ? " (its run is finished)" : ""));
  }
  if (policy.overwrite) return Status::Ok();
  if (contents == FolderContents::kUnresumable) {
    return FailedPreconditionError(fmt::format(
        "{} already holds a run that did not finish and has no state to go on from (stopped "
        "under ERO 0.1, or its {}/ removed); pass --overwrite to start it again",
        name, kRunStateFolder));
  }
  return Status::Ok();
}

// What to do with the locked folder: go on, read back, or start afresh.
Status Decide(Prepared& prepared, const ProjectOptions& options, const FolderPolicy& policy,
              Scheduler& scheduler, const Progress& progress, const LocalRunExtras* extras) {
  const fs::path& folder = prepared.stored->path;
  const v1::ProjectSpec spec = SpecFromProject(options);
  // Again under the lock: another process may have been writing it.
  const FolderContents contents = InspectFolder(folder);
  ERO_RETURN_IF_ERROR(RefuseContents(contents, folder, policy));
  if (contents == FolderContents::kFinished && !policy.overwrite) {
    ERO_ASSIGN_OR_RETURN(const v1::ProjectSpec was, LoadSpecFile(folder / "spec.txtpb"));
    if (const std::string difference = SpecDifference(was, spec); !difference.empty()) {
      return FailedPreconditionError(fmt::format(
          "{} already holds a finished run of another spec ({}); choose another --out or pass "
          "--overwrite",
          folder.string(), difference));
    }
    prepared.finished = true;
    return Status::Ok();
  }
  std::error_code ec;
  if (contents == FolderContents::kUnfinished && !policy.overwrite &&
      fs::exists(folder / "spec.txtpb", ec)) {
    return ResumeFolder(prepared, spec, scheduler, progress, extras);
  }
  // (Unfinished without a spec: stopped while its state database was being made, before
  // anything else was written; it starts afresh.)
  StateDb::Remove(prepared.stored->database);  // --overwrite: the old run's state goes too
  ERO_ASSIGN_OR_RETURN(std::unique_ptr<ProjectSink> sink,
                       CreateStored(prepared.stored, spec, /*submitted_unix=*/0.0));
  prepared.project = scheduler.AddProject(
      options, std::make_unique<LocalSink>(std::move(sink), progress, scheduler, extras));
  return Status::Ok();
}

StatusOr<Prepared> PrepareFolder(const ProjectOptions& options, const fs::path& folder,
                                 const FolderPolicy& policy, Scheduler& scheduler,
                                 const Progress& progress, const LocalRunExtras* extras) {
  // Nothing is written into a folder that is no run's.
  ERO_RETURN_IF_ERROR(
      RefuseContents(InspectFolder(folder), folder, FolderPolicy{true, policy.resume_only}));
  std::error_code ec;
  fs::create_directories(RunStateFolder(folder), ec);
  if (ec) return FailedPreconditionError(fmt::format("{}: {}", folder.string(), ec.message()));
  Prepared prepared;
  ERO_ASSIGN_OR_RETURN(prepared.lock,
                       DirectoryLock::Acquire(RunStateFolder(folder), folder.string()));
  prepared.stored = std::make_shared<StoredFolder>();
  prepared.stored->path = folder;
  prepared.stored->database = RunStateDatabase(folder);
  prepared.stored->label = folder.string();
  if (Status decided = Decide(prepared, options, policy, scheduler, progress, extras);
      !decided.ok()) {
    // The state folder made for nothing goes again (a refused folder is left as it was).
    if (!fs::exists(prepared.stored->database, ec)) fs::remove_all(RunStateFolder(folder), ec);
    return decided;
  }
  return prepared;
}

// Every thread of `pool` evaluates the scheduler's tasks until the run is over.
void Work(Scheduler& scheduler, std::uint64_t worker, ThreadPool& pool) {
  pool.ParallelFor(static_cast<std::size_t>(pool.size()), [&](std::size_t) {
    for (;;) {
      StatusOr<std::vector<LeasedTask>> tasks = LeaseAndWait(scheduler, worker);
      if (!tasks.ok()) return;  // the run is over
      std::vector<TaskOutcome> outcomes;
      for (const LeasedTask& t : *tasks) {
        if (t.replay_steps_per_frame > 0) {  // someone watching the dashboard asked for it
          TaskOutcome outcome{t.task_id, {}, 0.0, nullptr};
          outcome.replay = std::make_shared<const v1::Replay>(RecordTest(
              t.genome(), *t.options, t.task.seed, t.replay_steps_per_frame, "", &outcome.result));
          outcomes.push_back(std::move(outcome));
        } else {
          outcomes.push_back({t.task_id, Evaluate(t.genome(), *t.options, t.task.seed), 0.0, nullptr});
        }
      }
      scheduler.Submit(worker, std::move(outcomes));
    }
  });
}

// The run's dashboard, when asked for.
StatusOr<std::unique_ptr<Dashboard>> ServeDashboard(Scheduler& scheduler, const fs::path& folder,
                                                    const LocalRunExtras* extras) {
  if (!extras || extras->http.empty()) return std::unique_ptr<Dashboard>();
  DashboardOptions http;
  http.listen = extras->http;
  ERO_ASSIGN_OR_RETURN(
      std::unique_ptr<Dashboard> served,
      Dashboard::Start(http, scheduler, [folder](std::uint64_t) { return folder; }));
  if (extras->dashboard_started) extras->dashboard_started(served->url());
  return served;
}

// The end of a run that finished: its state removed (the folder is now what an undisturbed run
// writes), its summary read back.
StatusOr<RunSummary> Finish(Prepared& prepared, const ProjectOptions& options) {
  {
    std::lock_guard lock(prepared.stored->db_mutex);
    prepared.stored->db.reset();
  }
  const fs::path& folder = prepared.stored->path;
  // Read before the state goes: a run stopped in between is a finished run of the same spec,
  // which the same command reads back.
  StatusOr<RunSummary> summary = ReadRunSummary(folder, options);
  std::error_code ec;
  if (summary.ok() || !fs::exists(prepared.stored->database, ec)) RemoveRunState(folder);
  if (summary.ok()) summary->resumed_at = prepared.resumed_at;
  return summary;
}

}  // namespace

StatusOr<RunSummary> RunLocally(ProjectOptions options, const fs::path& folder,
                                const FolderPolicy& policy, ThreadPool& pool,
                                const Progress& progress, const LocalRunExtras* extras) {
  // The server's scheduler with this process's threads as its one worker.
  Scheduler scheduler(Scheduler::Options{});
  const std::uint64_t worker = scheduler.RegisterWorker("local", pool.size());
  // The dashboard's address first: a bad one stops the run before the folder is touched.
  StatusOr<std::unique_ptr<Dashboard>> served = ServeDashboard(scheduler, folder, extras);
  if (!served.ok()) {
    scheduler.Shutdown();
    return served.status();
  }
  StatusOr<Prepared> prepared_or =
      PrepareFolder(options, folder, policy, scheduler, progress, extras);
  if (!prepared_or.ok() || prepared_or->finished) {
    if (*served) (*served)->Stop();
    scheduler.Shutdown();
  }
  if (!prepared_or.ok()) return prepared_or.status();
  Prepared prepared = *std::move(prepared_or);
  if (prepared.finished) {
    StatusOr<RunSummary> summary = Finish(prepared, options);
    if (!summary.ok()) {
      return FailedPreconditionError(fmt::format("{} holds a finished run that cannot be read: {}",
                                                 folder.string(), summary.status().message()));
    }
    summary->already_finished = true;
    return summary;
  }
  if (prepared.resumed_at >= 0 && extras && extras->resumed) extras->resumed(prepared.resumed_at);
  // A ticker, as the server has: the dashboard's activity samples need time to pass; it
  // reports the status and stops the run when interrupted.
  std::atomic<bool> done{false};
  std::atomic<bool> stopped{false};
  std::thread ticker([&] {
    for (int tick = 0; !done; ++tick) {
      if (*served) scheduler.Tick();
      if (extras && extras->interrupted && *extras->interrupted && !stopped.exchange(true)) {
        scheduler.Shutdown();
      }
      if (extras && extras->status && tick % 2 == 0) {
        if (StatusOr<v1::ProjectStatus> s = scheduler.Get(prepared.project); s.ok()) {
          extras->status(*s);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(125));
    }
  });
  Work(scheduler, worker, pool);
  done = true;
  ticker.join();
  if (*served) (*served)->Stop();
  ERO_ASSIGN_OR_RETURN(const v1::ProjectStatus status, scheduler.Get(prepared.project));
  if (status.state() == v1::PROJECT_FAILED) return InternalError(status.error());
  if (status.state() != v1::PROJECT_FINISHED) {
    scheduler.SaveProgress();  // the generation in progress: its results so far
    return CancelledError(fmt::format(
        "interrupted in generation {}; {} keeps the run's state: the same command goes on from "
        "there",
        status.generation(), folder.string()));
  }
  return Finish(prepared, options);
}

}  // namespace ero

// A project run to its end in this process: the embedded server (Project) with local workers
// (a ThreadPool evaluating tasks) writing a results folder and checkpointing it after every
// generation (run_folder.h), so that a run stopped at any moment (Ctrl-C, kill -9, a crash)
// goes on from its last finished generation to the folder an undisturbed run writes.
// `ero run` and `ero experiment` use it.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "client/commands/run_folder.h"
#include "common/concurrency/thread_pool.h"
#include "common/status/status.h"
#include "ero/v1/service.pb.h"
#include "server/project/project.h"
#include "server/project/project_spec.h"
#include "server/project/robustness_file.h"

namespace ero {

// Called after every generation with its record and the seconds its evaluation took.
using Progress = std::function<void(const GenerationRecord&, double seconds)>;

// What a run may do besides running: serve its live dashboard (server/http/dashboard.h) on
// `http` while it lasts (`dashboard_started` is told its URL once it serves), tell `status`
// the project's status every quarter second (a progress bar within generations), and stop
// when `interrupted` becomes true (a signal): the results of the generation in progress are
// kept with the state, and the run returns Cancelled.
struct LocalRunExtras {
  std::string http;  // empty: no dashboard
  std::function<void(const std::string& url)> dashboard_started;
  std::function<void(const v1::ProjectStatus&)> status;
  const std::atomic<bool>* interrupted = nullptr;
  // Told the generation a resumed run goes on from, before it does.
  std::function<void(int generation)> resumed;
  // Told each generation's best's integration check (EvaluationPlan::check) as it comes.
  std::function<void(const CheckReport&)> checked;
};

// What to do with what the results folder holds already (run_folder.h).
struct FolderPolicy {
  bool overwrite = false;           // replace any run in it, finished or not
  bool resume_only = false;         // --resume: it must hold an unfinished run
};

// Runs `options` on `pool` into `folder`: from its seed into a new or empty folder; from the
// last finished generation of an unfinished run of the same spec; a finished run of the same
// spec is read back, not run again (RunSummary::already_finished); refusing (FailedPrecondition
// naming the folder and what to do) a run of another spec and files that are no run's. `extras`
// when given (a dashboard address
// that cannot be served stops the run before it starts).
StatusOr<RunSummary> RunLocally(ProjectOptions options, const std::filesystem::path& folder,
                                const FolderPolicy& policy, ThreadPool& pool,
                                const Progress& progress, const LocalRunExtras* extras = nullptr);

}  // namespace ero

// A project run to its end in this process: the embedded server (Project) with local workers
// (a ThreadPool evaluating tasks) writing a results folder. `ero run` and `ero experiment` use it.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/concurrency/thread_pool.h"
#include "common/status/status.h"
#include "ero/v1/service.pb.h"
#include "server/project/project.h"
#include "server/project/project_spec.h"

namespace ero {

// What a run leaves besides its folder, for summaries.
struct RunSummary {
  std::vector<double> best_fitness;  // per generation
  std::vector<double> best_so_far;   // per generation: the best of it and all before (4.3)
  std::vector<double> mean_fitness;  // per generation
  std::vector<int> coverage;         // per generation, cumulative (4.3.1)
  // The fittest individual of every generation and its evaluation seeds (before TaskSeed).
  std::vector<Genome> best_genomes;
  std::vector<EvaluationSeed> best_seeds;
  long evaluations = 0;
};

// Called after every generation with its record and the seconds its evaluation took.
using Progress = std::function<void(const GenerationRecord&, double seconds)>;

// What a run may do besides running: serve its live dashboard (server/http/dashboard.h) on
// `http` while it lasts (`dashboard_started` is told its URL once it serves), and tell
// `status` the project's status every quarter second (a progress bar within generations).
struct LocalRunExtras {
  std::string http;  // empty: no dashboard
  std::function<void(const std::string& url)> dashboard_started;
  std::function<void(const v1::ProjectStatus&)> status;
};

// Runs `options` on `pool`, writing the results folder `folder` (see ResultsWriter::Create for
// `overwrite`), with `extras` when given (a dashboard address that cannot be served stops the
// run before it starts).
StatusOr<RunSummary> RunLocally(ProjectOptions options, const std::filesystem::path& folder,
                                bool overwrite, ThreadPool& pool, const Progress& progress,
                                const LocalRunExtras* extras = nullptr);

}  // namespace ero

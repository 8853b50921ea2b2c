#include "commands/run_command.h"

#include <ostream>

#include <fmt/format.h>

#include "commands/local_run.h"
#include "commands/spec_overrides.h"
#include "project/project_spec.h"

namespace ero {

int RunProject(const RunArgs& args, std::ostream& out, std::ostream& err) {
  if (args.threads < 0) {
    err << "error: --threads: must be at least 1\n";
    return 1;
  }
  const StatusOr<v1::ProjectSpec> spec = LoadSpecWithOverrides(args.spec_path, args.overrides);
  if (!spec.ok()) {
    err << "error: " << spec.status().message() << "\n";
    return 1;
  }
  StatusOr<ProjectOptions> options = ProjectFromSpec(*spec);
  if (!options.ok()) {
    err << "error: " << args.spec_path << ": " << options.status().message() << "\n";
    return 1;
  }
  const std::string folder = args.out.empty() ? "results/" + options->name : args.out;
  const int threads = args.threads > 0 ? args.threads : ThreadPool::HardwareThreads();
  ThreadPool pool(threads);
  if (!args.quiet) {
    out << fmt::format("{}: population {}, {} generations, {} thread{}, results in {}\n",
                       options->name, options->evolution.population_size, options->generations,
                       threads, threads == 1 ? "" : "s", folder);
  }
  LocalDashboard dashboard{args.http, [&](const std::string& url) {
                              out << "dashboard at " << url << "\n";
                              out.flush();
                            }};
  const StatusOr<RunSummary> summary = RunLocally(
      *std::move(options), folder, args.overwrite, pool,
      [&](const GenerationRecord& record, double seconds) {
        if (args.quiet) return;
        out << fmt::format(
            "gen {:4}  best {:9.3f}  mean {:8.3f}  species {:3}  threshold {:.3f}  evals/s {:7.1f}\n",
            record.generation, record.best_fitness, record.mean_fitness, record.species.size(),
            record.threshold, seconds > 0 ? record.evaluations / seconds : 0.0);
        out.flush();
      },
      args.http.empty() ? nullptr : &dashboard);
  if (!summary.ok()) {
    err << "error: " << summary.status().message() << "\n";
    return 1;
  }
  if (!args.quiet) out << "results in " << folder << "\n";
  return 0;
}

}  // namespace ero

#include "client/commands/run_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <mutex>
#include <ostream>

#include "client/commands/local_run.h"
#include "common/cli/exit_codes.h"
#include "common/spec/spec_overrides.h"
#include "server/project/project_spec.h"

namespace ero {

namespace {

// The progress bar of a run on a terminal: the generation in progress, its evaluations done of
// all, written over itself ("\r").
// A new best's integration check that found the 60 Hz step's error (docs/physics.md).
std::string AlarmLine(const CheckReport& r) {
  return fmt::format("alarm: generation {}'s best keeps {:.0f} % of its fitness at {} ODE steps "
                     "per step ({:.6g} of {:.6g}; robustness.csv)\n",
                     r.generation, 100.0 * KeptShare(r), r.substeps, r.robust_fitness, r.fitness);
}

std::string ProgressLine(const v1::ProjectStatus& s, int per_generation) {
  const int open = static_cast<int>(s.tasks_in_flight() + s.tasks_queued());
  const int done = std::clamp(per_generation - open, 0, per_generation);
  const int width = 30;
  const int full = per_generation > 0 ? done * width / per_generation : 0;
  return fmt::format("\rgen {:4} [{}{}] {:>6}/{} evaluations", s.generation(),
                     std::string(static_cast<std::size_t>(full), '#'),
                     std::string(static_cast<std::size_t>(width - full), '.'), done,
                     per_generation);
}

// The line of a finished generation.
std::string GenerationLine(const GenerationRecord& record, double seconds) {
  return fmt::format(
      "gen {:4}  best {:9.3f}  mean {:8.3f}  species {:3}  threshold {:.3f}  evals/s {:7.1f}\n",
      record.generation, record.best_fitness, record.mean_fitness, record.species.size(),
      record.threshold, seconds > 0 ? record.evaluations / seconds : 0.0);
}

// What a run going on from its state says first.
std::string ResumedLine(const std::string& folder, int generation) {
  return generation > 0
             ? fmt::format("{} holds this run unfinished: going on from generation {} "
                           "(generations 0-{} kept)\n",
                           folder, generation, generation - 1)
             : fmt::format("{} holds this run unfinished before its first generation: "
                           "starting again from generation 0\n",
                           folder);
}

// The options, then the spec with the overrides, as the project to run; the problem said on `err` otherwise
// (InvalidArgument: a usage error; any other code: the spec).
StatusOr<ProjectOptions> LoadProject(const RunArgs& args, std::ostream& err) {
  if (args.resume && args.overwrite) {
    err << "error: --resume and --overwrite exclude each other\n";
    return InvalidArgumentError("--resume");
  }
  if (args.threads < 0 || args.threads > ThreadPool::kMaxThreads) {
    err << "error: --threads: must be in [1, " << ThreadPool::kMaxThreads << "], got "
        << args.threads << "\n";
    return InvalidArgumentError("--threads");
  }
  if (const Status usage = CheckOverrides(args.overrides); !usage.ok()) {
    err << "error: " << usage.message() << "\n";
    return usage;
  }
  const StatusOr<v1::ProjectSpec> spec = LoadSpecWithOverrides(args.spec_path, args.overrides);
  if (!spec.ok()) {
    err << "error: " << spec.status().message() << "\n";
    return DataLossError(spec.status().message());
  }
  StatusOr<ProjectOptions> options = ProjectFromSpec(*spec);
  if (!options.ok()) {
    err << "error: " << args.spec_path << ": " << options.status().message() << "\n";
    return DataLossError(options.status().message());
  }
  return options;
}

}  // namespace

int RunExitCode(const Status& status) {
  switch (status.code()) {
    case StatusCode::kCancelled:
      return exit_code::kInterrupted;
    case StatusCode::kFailedPrecondition:  // the folder cannot be used
      return exit_code::kBadInput;
    case StatusCode::kInvalidArgument:  // --http's address, or a file
      return exit_code::OfInput(status);
    default:
      return exit_code::kRunFailed;
  }
}

int RunProject(const RunArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<ProjectOptions> options = LoadProject(args, err);
  if (!options.ok())
    return options.status().code() == StatusCode::kInvalidArgument ? exit_code::kUsage
                                                                   : exit_code::kBadInput;
  const std::string folder = args.out.empty() ? "results/" + options->name : args.out;
  const int threads = args.threads > 0 ? args.threads : ThreadPool::HardwareThreads();
  ThreadPool pool(threads);
  if (!args.quiet) {
    out << fmt::format("{}: population {}, {} generations, {} thread{}, results in {}\n",
                       options->name, options->evolution.population_size, options->generations,
                       threads, threads == 1 ? "" : "s", folder);
  }
  // Lines go through one lock, the generation lines from the run, the progress bar (on a
  // terminal: the generation in progress, its evaluations done of all) from its ticker.
  std::mutex mutex;
  bool transient = false;
  auto clear = [&] {
    if (transient) out << "\r" << std::string(79, ' ') << "\r";
    transient = false;
  };
  const int per_generation =
      options->evolution.population_size * static_cast<int>(options->evaluation.environments.size());
  LocalRunExtras extras;
  extras.http = args.http;
  extras.interrupted = args.interrupted;
  extras.resumed = [&](int generation) {
    std::lock_guard lock(mutex);
    out << ResumedLine(folder, generation);
    out.flush();
  };
  extras.dashboard_started = [&](const std::string& url) {
    std::lock_guard lock(mutex);
    out << "dashboard at " << url << "\n";
    out.flush();
  };
  extras.checked = [&](const CheckReport& r) {
    if (args.quiet || !r.alarm || r.repeated) return;
    std::lock_guard lock(mutex);
    clear();
    out << AlarmLine(r) << std::flush;
  };
  if (args.tty && !args.quiet) {
    extras.status = [&](const v1::ProjectStatus& s) {
      if (s.state() != v1::PROJECT_RUNNING) return;
      const std::string line = ProgressLine(s, per_generation);
      std::lock_guard lock(mutex);
      out << line;
      out.flush();
      transient = true;
    };
  }
  const StatusOr<RunSummary> summary = RunLocally(
      *std::move(options), folder, FolderPolicy{args.overwrite, args.resume}, pool,
      [&](const GenerationRecord& record, double seconds) {
        if (args.quiet) return;
        std::lock_guard lock(mutex);
        clear();
        out << GenerationLine(record, seconds);
        out.flush();
      },
      &extras);
  {
    std::lock_guard lock(mutex);
    clear();
  }
  if (!summary.ok()) {
    err << "error: " << summary.status().message() << "\n";
    return RunExitCode(summary.status());
  }
  if (summary->already_finished) {
    out << fmt::format("{} already holds this run, finished: nothing to run (--overwrite runs it "
                       "again)\n",
                       folder);
    return exit_code::kOk;
  }
  if (!args.quiet) out << "results in " << folder << "\n";
  return exit_code::kOk;
}

}  // namespace ero

#include "client/commands/experiment_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <thread>

#include "client/commands/local_run.h"
#include "client/commands/run_command.h"
#include "common/cli/exit_codes.h"
#include "common/genome/genome_proto.h"
#include "common/io/csv.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/spec/spec_overrides.h"
#include "common/spec/spec_text.h"
#include "common/stats/statistics.h"
#include "ero/v1/results.pb.h"
#include "server/project/project.h"
#include "server/project/project_spec.h"
#include "server/project/results_writer.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

struct Configuration {
  std::string label;
  v1::ProjectSpec spec;
  std::vector<RunSummary> runs;
  std::vector<std::vector<double>> cross;  // per run, per generation: minimum over environments
};

// The environments of --cross-environments, each the configuration's own where it has one of
// that name (keeping its overrides), else the named preset.
StatusOr<std::vector<Environment>> CrossEnvironments(const std::vector<std::string>& names,
                                                     const EvaluationPlan& plan) {
  std::vector<Environment> environments;
  for (const std::string& name : names) {
    const auto own = std::find_if(plan.environments.begin(), plan.environments.end(),
                                  [&](const Environment& e) { return e.name == name; });
    if (own != plan.environments.end()) {
      environments.push_back(*own);
      continue;
    }
    std::optional<Environment> preset = Environment::Named(name);
    if (!preset) {
      return InvalidArgumentError("--cross-environments: " + Environment::Unknown(name));
    }
    environments.push_back(*preset);
  }
  return environments;
}

// Every generation's best of `run` in every environment (with the run's learning and seeds,
// environment e drawing TaskSeed(seed, e) as the project does): writes
// `folder/cross_environments.csv` and returns the minimum per generation.
StatusOr<std::vector<double>> CrossEvaluate(const RunSummary& run, const EvaluationOptions& base,
                                            const std::vector<Environment>& environments,
                                            const std::filesystem::path& folder,
                                            ThreadPool& pool) {
  const std::size_t generations = run.best_genomes.size();
  const std::size_t n = environments.size();
  std::vector<double> fitness(generations * n);
  pool.ParallelFor(fitness.size(), [&](std::size_t i) {
    const std::size_t g = i / n;
    const std::size_t e = i % n;
    EvaluationOptions evaluation = base;
    evaluation.environment = environments[e];
    const EvaluationSeed& seed = run.best_seeds[g];
    fitness[i] = Evaluate(run.best_genomes[g], evaluation, TaskSeed(seed, e)).fitness;
  });
  std::string csv = "generation";
  for (const Environment& e : environments) csv += ",fitness_" + e.name;
  csv += ",minimum\n";
  std::vector<double> minimum(generations);
  for (std::size_t g = 0; g < generations; ++g) {
    csv += fmt::format("{}", g);
    minimum[g] = fitness[g * n];
    for (std::size_t e = 0; e < n; ++e) {
      csv += fmt::format(",{:.17g}", fitness[g * n + e]);
      minimum[g] = std::min(minimum[g], fitness[g * n + e]);
    }
    csv += fmt::format(",{:.17g}\n", minimum[g]);
  }
  ERO_RETURN_IF_ERROR(WriteTextFileAtomically(folder / "cross_environments.csv", csv));
  return minimum;
}

// The configurations: every spec, under every requested algorithm, with the overrides.
StatusOr<std::vector<Configuration>> Configurations(const ExperimentArgs& args) {
  std::vector<Configuration> configs;
  for (const std::string& path : args.spec_paths) {
    // The spec's own algorithm, or each of --algorithms in turn, with the scale-down overrides.
    const std::vector<std::string> algorithms =
        args.algorithms.empty() ? std::vector<std::string>{""} : args.algorithms;
    for (const std::string& algorithm : algorithms) {
      ERO_ASSIGN_OR_RETURN(
          v1::ProjectSpec spec,
          LoadSpecWithOverrides(
              path, SpecOverrides{args.generations, args.population, std::nullopt, algorithm}));
      if (args.seconds) spec.mutable_evaluation()->set_seconds(*args.seconds);
      const std::string stem = std::filesystem::path(path).stem().string();
      const std::string name = spec.name().empty() ? stem : spec.name();
      configs.push_back(
          {algorithm.empty() ? name : fmt::format("{}-{}", name, algorithm), spec, {}, {}});
    }
  }
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const Configuration& c = configs[i];
    StatusOr<ProjectOptions> check = ProjectFromSpec(c.spec);
    if (!check.ok()) return check.status().WithPrefix(c.label);
    for (std::size_t j = 0; j < i; ++j) {
      if (configs[j].label == c.label) {
        return InvalidArgumentError(fmt::format(
            "two configurations are named '{}' (their runs would share a folder): give the specs "
            "different names, or the algorithms once each",
            c.label));
      }
    }
  }
  return configs;
}

// What the t-tests compare: the best fitness found over the run (4.3's "maximum fitness"), or,
// with cross environments, the last generation's best's minimum over them (3.4's measure).
std::vector<double> Compared(const Configuration& c) {
  std::vector<double> v;
  if (!c.cross.empty()) {
    for (const std::vector<double>& r : c.cross) v.push_back(r.back());
    return v;
  }
  for (const RunSummary& r : c.runs) v.push_back(r.best_so_far.back());
  return v;
}

std::string MeanSd(const std::vector<double>& v) {
  return fmt::format("{:.3f} ± {:.3f}", Mean(v), StandardDeviation(v));
}

// One seed of one configuration to run, and what came of it.
struct SeedJob {
  std::size_t config = 0;
  int seed = 0;
  std::vector<Environment> cross;  // --cross-environments, or none
};
struct SeedOutcome {
  int code = exit_code::kOk;
  std::string error;  // the lines for stderr, when code is not kOk
  std::optional<RunSummary> run;
  std::vector<double> cross;  // per generation: the best's minimum over the cross environments
};

// Runs (or reads back) `job` on `pool` into root/label/seed_N, its lines to `out` under
// `out_mutex` (several seeds may run side by side).
SeedOutcome RunSeed(const ExperimentArgs& args, const Configuration& c, const SeedJob& job,
                    const std::filesystem::path& root, ThreadPool& pool, std::ostream& out,
                    std::mutex& out_mutex) {
  const int seed = job.seed;
  const auto say = [&](const std::string& line) {
    std::lock_guard lock(out_mutex);
    out << line;
    out.flush();
  };
  SeedOutcome outcome;
  v1::ProjectSpec spec = c.spec;
  spec.set_seed(static_cast<std::uint64_t>(seed));
  spec.set_name(c.label);
  StatusOr<ProjectOptions> options = ProjectFromSpec(spec);
  if (!options.ok()) {
    return {exit_code::kBadInput, fmt::format("error: {}: {}\n", c.label, options.status().message()),
            std::nullopt, {}};
  }
  const EvaluationOptions base = options->evaluation.base;
  const std::filesystem::path folder = root / c.label / fmt::format("seed_{}", seed);
  const auto start = std::chrono::steady_clock::now();
  LocalRunExtras extras;
  extras.interrupted = args.interrupted;
  extras.resumed = [&](int generation) {
    if (generation > 0) {
      say(fmt::format("{} seed {}: unfinished in {}, going on from generation {}\n", c.label, seed,
                      folder.string(), generation));
    }
  };
  StatusOr<RunSummary> run = RunLocally(*std::move(options), folder,
                                        FolderPolicy{args.overwrite, false}, pool, nullptr, &extras);
  if (!run.ok()) {
    return {RunExitCode(run.status()),
            fmt::format("error: {} seed {}: {}\n", c.label, seed, run.status().message()),
            std::nullopt, {}};
  }
  if (run->already_finished) {
    say(fmt::format("{} seed {}: finished in {}, not run again\n", c.label, seed, folder.string()));
  }
  std::string cross_note;
  if (!job.cross.empty()) {
    StatusOr<std::vector<double>> minimum = CrossEvaluate(*run, base, job.cross, folder, pool);
    if (!minimum.ok()) {
      return {exit_code::kRunFailed,
              fmt::format("error: {} seed {}: {}\n", c.label, seed, minimum.status().message()),
              std::nullopt, {}};
    }
    cross_note = fmt::format(", minimum over the cross environments {:.3f}", minimum->back());
    outcome.cross = *std::move(minimum);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  say(fmt::format("{} seed {}: best {:.3f} (last generation {:.3f}, generation 0 {:.3f}){}, "
                  "coverage {}, {} evaluations, {:.0f} s\n",
                  c.label, seed, run->best_so_far.back(), run->best_fitness.back(),
                  run->best_fitness.front(), cross_note, run->coverage.back(), run->evaluations,
                  seconds));
  outcome.run = *std::move(run);
  return outcome;
}

// Runs `jobs` by args.parallel runners side by side, each with its share of `threads`, each
// taking the next job when it is done. A failed run, or an interruption, stops the runs under
// way as an interruption stops one (their state kept) and begins no more. Every run's results
// are its own (a run gives the same whatever its threads), so only the lines' order can change.
// Returns kOk with every outcome; else every failed run's lines go to `err`, and the code is the
// first failure's in the jobs' order, or kInterrupted if every one was stopped.
int RunJobs(const ExperimentArgs& args, const std::vector<Configuration>& configs,
            const std::vector<SeedJob>& jobs, const std::filesystem::path& root, int threads,
            std::ostream& out, std::ostream& err, std::vector<std::optional<SeedOutcome>>& outcomes) {
  const int parallel = std::min(args.parallel, static_cast<int>(jobs.size()));
  std::vector<std::unique_ptr<ThreadPool>> pools;
  for (int r = 0; r < parallel; ++r) {
    pools.push_back(std::make_unique<ThreadPool>(threads / parallel + (r < threads % parallel)));
  }
  std::atomic<bool> stop{false};
  const auto interrupted = [&args] { return args.interrupted && *args.interrupted; };
  ExperimentArgs run_args = args;
  run_args.interrupted = &stop;  // (what each run's ticker watches)
  std::atomic<std::size_t> next{0};
  std::atomic<int> running{parallel};
  std::mutex out_mutex;
  const auto runner = [&](ThreadPool& pool) {
    for (std::size_t j; !stop && !interrupted() && (j = next++) < jobs.size();) {
      outcomes[j] = RunSeed(run_args, configs[jobs[j].config], jobs[j], root, pool, out, out_mutex);
      if (outcomes[j]->code != exit_code::kOk) stop = true;
    }
    --running;
  };
  std::thread watcher([&] {  // an interruption passed on to the runs
    while (running > 0) {
      if (interrupted()) stop = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  std::vector<std::thread> side;
  for (int r = 1; r < parallel; ++r) side.emplace_back(runner, std::ref(*pools[r]));
  runner(*pools[0]);
  for (std::thread& t : side) t.join();
  watcher.join();
  int code = exit_code::kOk;
  for (const std::optional<SeedOutcome>& o : outcomes) {
    if (!o || o->code == exit_code::kOk) continue;  // (not begun: one before it failed)
    err << o->error;
    if (code == exit_code::kOk || (code == exit_code::kInterrupted && o->code != code)) {
      code = o->code;
    }
  }
  return code;
}

}  // namespace

int RunExperiment(const ExperimentArgs& args, std::ostream& out, std::ostream& err) {
  if (args.spec_paths.empty()) {
    err << "error: no spec given\n";
    return exit_code::kUsage;
  }
  if (args.seeds < 1 || args.seeds > 1000) {
    err << "error: --seeds: must be in [1, 1000], got " << args.seeds << "\n";
    return exit_code::kUsage;
  }
  StatusOr<std::vector<Configuration>> configs = Configurations(args);
  if (!configs.ok()) {
    err << "error: " << configs.status().message() << "\n";
    return exit_code::OfInput(configs.status());
  }
  if (args.threads < 0 || args.threads > ThreadPool::kMaxThreads) {
    err << "error: --threads: must be in [1, " << ThreadPool::kMaxThreads << "], got "
        << args.threads << "\n";
    return exit_code::kUsage;
  }
  const int threads = args.threads > 0 ? args.threads : ThreadPool::HardwareThreads();
  if (args.parallel < 1 || args.parallel > threads) {
    err << "error: --parallel: must be in [1, " << threads << "] (the threads), got "
        << args.parallel << "\n";
    return exit_code::kUsage;
  }
  const std::filesystem::path root = args.out;

  // Every configuration over every seed, in that order, with the environments every best is
  // tested in: the configuration's own, or presets.
  std::vector<SeedJob> jobs;
  for (std::size_t i = 0; i < configs->size(); ++i) {
    const Configuration& c = (*configs)[i];
    std::vector<Environment> cross;
    if (!args.cross_environments.empty()) {
      const StatusOr<ProjectOptions> plan = ProjectFromSpec(c.spec);
      StatusOr<std::vector<Environment>> named =
          plan.ok() ? CrossEnvironments(args.cross_environments, plan->evaluation)
                    : StatusOr<std::vector<Environment>>(plan.status());
      if (!named.ok()) {
        err << "error: " << named.status().message() << "\n";
        return exit_code::OfInput(named.status());
      }
      cross = *std::move(named);
    }
    for (int seed = 1; seed <= args.seeds; ++seed) jobs.push_back({i, seed, cross});
  }
  std::vector<std::optional<SeedOutcome>> outcomes(jobs.size());
  if (const int code = RunJobs(args, *configs, jobs, root, threads, out, err, outcomes);
      code != exit_code::kOk) {
    return code;
  }
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    Configuration& c = (*configs)[jobs[j].config];
    if (!outcomes[j]->cross.empty()) c.cross.push_back(std::move(outcomes[j]->cross));
    c.runs.push_back(*std::move(outcomes[j]->run));
  }

  // The summary: one row per configuration.
  std::string csv =
      "configuration,runs,evaluations_per_run,first_best_mean,first_best_sd,final_best_mean,"
      "final_best_sd,best_so_far_mean,best_so_far_sd,final_mean_fitness_mean,coverage_mean,"
      "coverage_sd,reached_target,generations_to_target_mean,cross_minimum_mean,"
      "cross_minimum_sd\n";
  const bool crossed = !args.cross_environments.empty();
  std::string cross_names;
  for (const std::string& e : args.cross_environments) {
    cross_names += (cross_names.empty() ? "" : ", ") + e;
  }
  std::string md = fmt::format(
      "| configuration | runs | evaluations per run | best, generation 0 | best, last generation | "
      "best found in the run | mean, last generation | coverage (1 m³ cells) |{}{}\n"
      "|---|---|---|---|---|---|---|---|{}{}\n",
      args.target ? fmt::format(" reached {:g} (generation) |", *args.target) : "",
      crossed ? fmt::format(" last generation's best, minimum over {} |", cross_names) : "",
      args.target ? "---|" : "", crossed ? "---|" : "");
  for (const Configuration& c : *configs) {
    std::vector<double> first, final_best, so_far, final_mean, coverage, to_target;
    for (const RunSummary& r : c.runs) {
      first.push_back(r.best_fitness.front());
      final_best.push_back(r.best_fitness.back());
      so_far.push_back(r.best_so_far.back());
      final_mean.push_back(r.mean_fitness.back());
      coverage.push_back(r.coverage.back());
      if (args.target) {
        for (std::size_t g = 0; g < r.best_fitness.size(); ++g) {
          if (r.best_fitness[g] >= *args.target) {
            to_target.push_back(static_cast<double>(g));
            break;
          }
        }
      }
    }
    const long evaluations = c.runs.front().evaluations;
    const std::vector<double> cross = crossed ? Compared(c) : std::vector<double>{};
    csv += fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},"
                       "{},{},{}\n",
                       c.label, c.runs.size(), evaluations, Mean(first), StandardDeviation(first),
                       Mean(final_best), StandardDeviation(final_best), Mean(so_far),
                       StandardDeviation(so_far), Mean(final_mean),
                       Mean(coverage), StandardDeviation(coverage), to_target.size(),
                       to_target.empty() ? "" : fmt::format("{:.6g}", Mean(to_target)),
                       crossed ? fmt::format("{:.6g}", Mean(cross)) : "",
                       crossed ? fmt::format("{:.6g}", StandardDeviation(cross)) : "");
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {:.3f} | {:.1f} ± {:.1f} |{}{}\n", c.label,
                      c.runs.size(), evaluations, MeanSd(first), MeanSd(final_best), MeanSd(so_far),
                      Mean(final_mean), Mean(coverage), StandardDeviation(coverage),
                      args.target ? fmt::format(" {}/{} ({}) |", to_target.size(), c.runs.size(),
                                                to_target.empty()
                                                    ? "–"
                                                    : fmt::format("{:.1f}", Mean(to_target)))
                                  : "",
                      crossed ? fmt::format(" {} |", MeanSd(cross)) : "");
  }
  // Welch's t-test on what Compared() gives, every pair.
  if (configs->size() > 1) {
    md += crossed ? fmt::format("\nWelch's t-test on the last generation's best, minimum over "
                                "{} (two-sided p):\n\n|  |",
                                cross_names)
                  : "\nWelch's t-test on the best fitness found in the run (two-sided p):\n\n|  |";
    for (const Configuration& c : *configs) md += fmt::format(" {} |", c.label);
    md += "\n|---|";
    for (std::size_t i = 0; i < configs->size(); ++i) md += "---|";
    md += "\n";
    for (const Configuration& a : *configs) {
      md += fmt::format("| {} |", a.label);
      for (const Configuration& b : *configs) {
        md += &a == &b ? " |" : fmt::format(" {:.3g} |", WelchTTest(Compared(a), Compared(b)).p);
      }
      md += "\n";
    }
  }
  if (Status s = WriteTextFileAtomically(root / "summary.csv", csv); !s.ok()) {
    err << "error: " << s.message() << "\n";
    return exit_code::kBadInput;
  }
  if (Status s = WriteTextFileAtomically(root / "summary.md", md); !s.ok()) {
    err << "error: " << s.message() << "\n";
    return exit_code::kBadInput;
  }
  out << "\n" << md << "\nsummary in " << (root / "summary.md").string() << "\n";
  return exit_code::kOk;
}

}  // namespace ero

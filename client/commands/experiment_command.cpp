#include "commands/experiment_command.h"

#include <chrono>
#include <filesystem>
#include <ostream>

#include <fmt/format.h>

#include "commands/local_run.h"
#include "io/file.h"
#include "project/project_spec.h"
#include "stats/statistics.h"

namespace ero {
namespace {

struct Configuration {
  std::string label;
  v1::ProjectSpec spec;
  std::vector<RunSummary> runs;
};

StatusOr<v1::ProjectSpec::Algorithm> AlgorithmNamed(const std::string& name) {
  if (name == "neat") return v1::ProjectSpec::HIERARCHICAL_NEAT;
  if (name == "ga") return v1::ProjectSpec::STANDARD_GA;
  if (name == "random") return v1::ProjectSpec::RANDOM_SEARCH;
  return InvalidArgumentError(
      fmt::format("--algorithms: unknown algorithm '{}' (choose neat, ga or random)", name));
}

// The configurations: every spec, under every requested algorithm, with the overrides.
StatusOr<std::vector<Configuration>> Configurations(const ExperimentArgs& args) {
  std::vector<Configuration> configs;
  for (const std::string& path : args.spec_paths) {
    StatusOr<v1::ProjectSpec> spec = LoadSpecFile(path);
    if (!spec.ok()) return spec.status();
    if (args.population) spec->set_population_size(static_cast<std::uint32_t>(*args.population));
    if (args.generations) spec->set_generations(static_cast<std::uint32_t>(*args.generations));
    if (args.seconds) spec->mutable_evaluation()->set_seconds(*args.seconds);
    const std::string stem = std::filesystem::path(path).stem().string();
    const std::string name = spec->name().empty() ? stem : spec->name();
    if (args.algorithms.empty()) {
      configs.push_back({name, *spec, {}});
      continue;
    }
    for (const std::string& algorithm : args.algorithms) {
      StatusOr<v1::ProjectSpec::Algorithm> a = AlgorithmNamed(algorithm);
      if (!a.ok()) return a.status();
      Configuration c{fmt::format("{}-{}", name, algorithm), *spec, {}};
      c.spec.set_algorithm(*a);
      configs.push_back(std::move(c));
    }
  }
  for (const Configuration& c : configs) {
    StatusOr<ProjectOptions> check = ProjectFromSpec(c.spec);
    if (!check.ok()) return check.status().WithPrefix(c.label);
  }
  return configs;
}

std::vector<double> FinalBest(const Configuration& c) {
  std::vector<double> v;
  for (const RunSummary& r : c.runs) v.push_back(r.best_fitness.back());
  return v;
}

std::string MeanSd(const std::vector<double>& v) {
  return fmt::format("{:.3f} ± {:.3f}", Mean(v), StandardDeviation(v));
}

}  // namespace

int RunExperiment(const ExperimentArgs& args, std::ostream& out, std::ostream& err) {
  if (args.spec_paths.empty()) {
    err << "error: no spec given\n";
    return 1;
  }
  if (args.seeds < 1 || args.seeds > 1000) {
    err << "error: --seeds: must be in [1, 1000], got " << args.seeds << "\n";
    return 1;
  }
  StatusOr<std::vector<Configuration>> configs = Configurations(args);
  if (!configs.ok()) {
    err << "error: " << configs.status().message() << "\n";
    return 1;
  }
  const int threads = args.threads > 0 ? args.threads : ThreadPool::HardwareThreads();
  ThreadPool pool(threads);
  const std::filesystem::path root = args.out;

  // Every configuration over every seed.
  for (Configuration& c : *configs) {
    for (int seed = 1; seed <= args.seeds; ++seed) {
      v1::ProjectSpec spec = c.spec;
      spec.set_seed(static_cast<std::uint64_t>(seed));
      spec.set_name(c.label);
      StatusOr<ProjectOptions> options = ProjectFromSpec(spec);
      if (!options.ok()) {
        err << "error: " << c.label << ": " << options.status().message() << "\n";
        return 1;
      }
      const auto start = std::chrono::steady_clock::now();
      StatusOr<RunSummary> run = RunLocally(*std::move(options),
                                            root / c.label / fmt::format("seed_{}", seed),
                                            args.overwrite, pool, nullptr);
      if (!run.ok()) {
        err << "error: " << c.label << " seed " << seed << ": " << run.status().message() << "\n";
        return 1;
      }
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      out << fmt::format("{} seed {}: best {:.3f} (generation 0: {:.3f}), coverage {}, {} "
                         "evaluations, {:.0f} s\n",
                         c.label, seed, run->best_fitness.back(), run->best_fitness.front(),
                         run->coverage.back(), run->evaluations, seconds);
      out.flush();
      c.runs.push_back(*std::move(run));
    }
  }

  // The summary: one row per configuration.
  std::string csv =
      "configuration,runs,evaluations_per_run,first_best_mean,first_best_sd,final_best_mean,"
      "final_best_sd,final_mean_fitness_mean,coverage_mean,coverage_sd,reached_target,"
      "generations_to_target_mean\n";
  std::string md = fmt::format(
      "| configuration | runs | evaluations per run | best, generation 0 | best, last generation | "
      "mean, last generation | coverage (1 m³ cells) |{}\n|---|---|---|---|---|---|---|{}\n",
      args.target ? fmt::format(" reached {:g} (generation) |", *args.target) : "",
      args.target ? "---|" : "");
  for (const Configuration& c : *configs) {
    std::vector<double> first, final_best, final_mean, coverage, to_target;
    for (const RunSummary& r : c.runs) {
      first.push_back(r.best_fitness.front());
      final_best.push_back(r.best_fitness.back());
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
    csv += fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{}\n",
                       c.label, c.runs.size(), evaluations, Mean(first), StandardDeviation(first),
                       Mean(final_best), StandardDeviation(final_best), Mean(final_mean),
                       Mean(coverage), StandardDeviation(coverage), to_target.size(),
                       to_target.empty() ? "" : fmt::format("{:.6g}", Mean(to_target)));
    md += fmt::format("| {} | {} | {} | {} | {} | {:.3f} | {:.1f} ± {:.1f} |{}\n", c.label,
                      c.runs.size(), evaluations, MeanSd(first), MeanSd(final_best),
                      Mean(final_mean), Mean(coverage), StandardDeviation(coverage),
                      args.target ? fmt::format(" {}/{} ({}) |", to_target.size(), c.runs.size(),
                                                to_target.empty()
                                                    ? "–"
                                                    : fmt::format("{:.1f}", Mean(to_target)))
                                  : "");
  }
  // Welch's t-test on the final best fitness, every pair.
  if (configs->size() > 1) {
    md += "\nWelch's t-test on the best fitness of the last generation (two-sided p):\n\n|  |";
    for (const Configuration& c : *configs) md += fmt::format(" {} |", c.label);
    md += "\n|---|";
    for (std::size_t i = 0; i < configs->size(); ++i) md += "---|";
    md += "\n";
    for (const Configuration& a : *configs) {
      md += fmt::format("| {} |", a.label);
      for (const Configuration& b : *configs) {
        md += &a == &b ? " |" : fmt::format(" {:.3g} |", WelchTTest(FinalBest(a), FinalBest(b)).p);
      }
      md += "\n";
    }
  }
  if (Status s = WriteTextFileAtomically(root / "summary.csv", csv); !s.ok()) {
    err << "error: " << s.message() << "\n";
    return 1;
  }
  if (Status s = WriteTextFileAtomically(root / "summary.md", md); !s.ok()) {
    err << "error: " << s.message() << "\n";
    return 1;
  }
  out << "\n" << md << "\nsummary in " << (root / "summary.md").string() << "\n";
  return 0;
}

}  // namespace ero

#include "commands/run_command.h"

#include <chrono>
#include <ostream>

#include <fmt/format.h>

#include "concurrency/thread_pool.h"
#include "project/project.h"
#include "project/project_spec.h"
#include "project/results_writer.h"
#include "sim/evaluation.h"

namespace ero {
namespace {

// The spec with the command line's overrides applied.
StatusOr<v1::ProjectSpec> SpecWithOverrides(const RunArgs& args) {
  StatusOr<v1::ProjectSpec> spec = LoadSpecFile(args.spec_path);
  if (!spec.ok()) return spec;
  if (args.generations) {
    if (*args.generations < 1) return InvalidArgumentError("--generations: must be at least 1");
    spec->set_generations(static_cast<std::uint32_t>(*args.generations));
  }
  if (args.population) {
    if (*args.population < 2) return InvalidArgumentError("--population: must be at least 2");
    spec->set_population_size(static_cast<std::uint32_t>(*args.population));
  }
  if (args.seed) spec->set_seed(*args.seed);
  if (!args.algorithm.empty()) {
    if (args.algorithm == "neat") {
      spec->set_algorithm(v1::ProjectSpec::HIERARCHICAL_NEAT);
    } else if (args.algorithm == "ga") {
      spec->set_algorithm(v1::ProjectSpec::STANDARD_GA);
    } else if (args.algorithm == "random") {
      spec->set_algorithm(v1::ProjectSpec::RANDOM_SEARCH);
    } else {
      return InvalidArgumentError(fmt::format(
          "--algorithm: unknown algorithm '{}' (choose neat, ga or random)", args.algorithm));
    }
  }
  return spec;
}

}  // namespace

int RunProject(const RunArgs& args, std::ostream& out, std::ostream& err) {
  if (args.threads < 0) {
    err << "error: --threads: must be at least 1\n";
    return 1;
  }
  const StatusOr<v1::ProjectSpec> spec = SpecWithOverrides(args);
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
  StatusOr<std::unique_ptr<ResultsWriter>> writer =
      ResultsWriter::Create(folder, SpecFromProject(*options), args.overwrite);
  if (!writer.ok()) {
    err << "error: " << writer.status().message() << "\n";
    return 1;
  }

  const int threads = args.threads > 0 ? args.threads : ThreadPool::HardwareThreads();
  ThreadPool pool(threads);
  Project project(*std::move(options));
  if (!args.quiet) {
    out << fmt::format("{}: population {}, {} generations, {} thread{}, results in {}\n",
                       project.options().name, project.options().evolution.population_size,
                       project.options().generations, threads, threads == 1 ? "" : "s", folder);
  }
  while (!project.finished()) {
    // Evaluate the generation: every task independent, each result in its own slot.
    const std::vector<Task> tasks = project.Tasks();
    std::vector<EvaluationResult> results(tasks.size());
    const auto start = std::chrono::steady_clock::now();
    pool.ParallelFor(tasks.size(), [&](std::size_t i) {
      const Task& t = tasks[i];
      results[i] = Evaluate(project.GenomeOf(t), project.options().evaluation.For(t.environment),
                            t.seed);
    });
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (std::size_t i = 0; i < tasks.size(); ++i) project.Record(tasks[i], std::move(results[i]));

    const GenerationRecord record = project.FinishGeneration();
    if (const Status s = (*writer)->Write(record, project.finished()); !s.ok()) {
      err << "error: " << s.message() << "\n";
      return 1;
    }
    if (!args.quiet) {
      out << fmt::format(
          "gen {:4}  best {:9.3f}  mean {:8.3f}  species {:3}  threshold {:.3f}  evals/s {:7.1f}\n",
          record.generation, record.best_fitness, record.mean_fitness, record.species.size(),
          record.threshold, seconds > 0 ? record.evaluations / seconds : 0.0);
      out.flush();
    }
  }
  if (!args.quiet) out << "results in " << folder << "\n";
  return 0;
}

}  // namespace ero

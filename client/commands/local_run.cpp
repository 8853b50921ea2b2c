#include "commands/local_run.h"

#include <chrono>

#include "project/results_writer.h"
#include "sim/evaluation.h"

namespace ero {

StatusOr<RunSummary> RunLocally(ProjectOptions options, const std::filesystem::path& folder,
                                bool overwrite, ThreadPool& pool, const Progress& progress) {
  StatusOr<std::unique_ptr<ResultsWriter>> writer =
      ResultsWriter::Create(folder, SpecFromProject(options), overwrite);
  if (!writer.ok()) return writer.status();
  Project project(std::move(options));
  RunSummary summary;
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
    ERO_RETURN_IF_ERROR((*writer)->Write(record, project.finished()));
    summary.best_fitness.push_back(record.best_fitness);
    summary.mean_fitness.push_back(record.mean_fitness);
    summary.coverage.push_back(record.coverage);
    const Individual& best = record.population[static_cast<std::size_t>(record.best)];
    summary.best_genomes.push_back(best.genome);
    summary.best_seeds.push_back(project.SeedOf(best));
    summary.evaluations += record.evaluations;
    if (progress) progress(record, seconds);
  }
  return summary;
}

}  // namespace ero

// What lifetime learning (Algorithm 3.2.1) costs: the same genomes evaluated with Chapter 3's
// settings, a 48 s test alone and after 8 learning steps of 2 s, on all cores. Prints the
// evaluations per second of each and the ratio. The thesis expects learning to add a third
// (48 s -> 64 s of simulated time, 3.4.2).
//
// The genomes are a real run's population (--from, e.g. results/swimming/final_population.json);
// --count limits how many.
//
//   learning_bench --from FINAL_POPULATION.json [--count N] [--env NAME] [--threads T]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "bench/population_file.h"
#include "common/concurrency/thread_pool.h"
#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "ero/v1/results.pb.h"
#include "worker/sim/evaluation.h"

namespace {

struct Measurement {
  double seconds = 0.0;
  double simulated = 0.0;  // simulated seconds per evaluation, learning included
  double mean_fitness = 0.0;
};

Measurement Measure(const std::vector<ero::Genome>& genomes, const ero::EvaluationOptions& options,
                    ero::ThreadPool& pool) {
  std::vector<ero::EvaluationResult> results(genomes.size());
  const auto start = std::chrono::steady_clock::now();
  pool.ParallelFor(genomes.size(), [&](std::size_t i) {
    results[i] = ero::Evaluate(genomes[i], options, ero::EvaluationSeed(1, i + 1));
  });
  Measurement m;
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double steps = 0.0;
  for (const ero::EvaluationResult& r : results) {
    steps += static_cast<double>(r.simulated_steps);
    m.mean_fitness += r.fitness;
  }
  const double n = static_cast<double>(genomes.size());
  m.simulated = steps / n / options.physics.steps_per_second;
  m.mean_fitness /= n;
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::string from;
  std::string environment = "water";
  int count = 300;
  int threads = static_cast<int>(std::thread::hardware_concurrency());
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--from") from = argv[i + 1];
    if (flag == "--env") environment = argv[i + 1];
    if (flag == "--count") count = std::atoi(argv[i + 1]);
    if (flag == "--threads") threads = std::atoi(argv[i + 1]);
  }
  const std::vector<ero::Genome> genomes =
      ero::bench::LoadPopulationGenomes(from, static_cast<std::size_t>(std::max(0, count)));
  if (genomes.empty()) {
    std::fprintf(stderr, "usage: learning_bench --from FINAL_POPULATION.json [--count N] "
                         "[--env NAME] [--threads T]\n");
    return 1;
  }
  const auto env = ero::Environment::Named(environment);
  if (!env || genomes.empty() || threads < 1) {
    std::fprintf(stderr, "no genomes, unknown environment or bad --threads\n");
    return 1;
  }
  ero::EvaluationOptions options;
  options.seconds = 48.0;
  options.fitness = ero::FitnessMeasure::kSpeed;
  options.environment = *env;
  ero::ThreadPool pool(threads);
  const Measurement plain = Measure(genomes, options, pool);
  options.learning.enabled = true;
  const Measurement learning = Measure(genomes, options, pool);
  std::printf("%zu genomes from %s, %s, %d threads\n", genomes.size(), from.c_str(),
              environment.c_str(), threads);
  std::printf("without learning: %.1f evaluations/s, %.1f simulated s each, mean speed %.4f\n",
              static_cast<double>(genomes.size()) / plain.seconds, plain.simulated,
              plain.mean_fitness);
  std::printf("with learning:    %.1f evaluations/s, %.1f simulated s each, mean speed %.4f\n",
              static_cast<double>(genomes.size()) / learning.seconds, learning.simulated,
              learning.mean_fitness);
  std::printf("learning costs %.2fx the time of an evaluation\n", learning.seconds / plain.seconds);
  return 0;
}

// Parallel efficiency at generation boundaries (thesis 2.3.1, Fig. 2.15), measured and modelled.
//
// Every genome of a real population (--from, e.g. results/swimming/final_population.json) is
// evaluated once on one thread with the spec's evaluation (--spec, default
// examples/swimming.txtpb), and its time is kept. The serial part of a generation is the median
// of five Evolution::Advance calls on that population. Then one generation is replayed for W
// workers: the server hands out the tasks in queue order to whichever worker is free, each task
// costs its measured time plus --latency-ms of dispatch (one lease and one submit round trip),
// and the generation ends when the last result is in; the serial part follows, during which
// every worker waits. Printed for every W of --workers:
//
//   generation     the seconds one generation takes
//   efficiency     worker time spent simulating / (W x generation)
//   tail wait      the share of worker time spent idle at the end of the generation, waiting
//                  for the slowest evaluations
//   serial wait    the share spent waiting for the server's selection and reproduction
//   dispatch       the share spent on round trips
//   longest first  the efficiency if the queue were sorted by each task's (known) time, the
//                  best order a scheduler that predicts evaluation times could reach
//
//   efficiency_bench --from FINAL_POPULATION.json [--spec SPEC] [--latency-ms L]
//                    [--workers 2,20,260]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <numeric>
#include <queue>
#include <sstream>
#include <string>
#include <vector>

#include "bench/population_file.h"
#include "bench/spec_file.h"
#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/random/random.h"
#include "common/spec/spec_text.h"
#include "ero/v1/results.pb.h"
#include "server/neat/evolution.h"
#include "server/project/project_spec.h"
#include "worker/sim/evaluation.h"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

struct Replay {
  double makespan = 0.0;  // first task leased to last result in
};

// Greedy list scheduling: each task, in order, goes to the worker that is free first.
Replay Schedule(const std::vector<double>& tasks, int workers, double latency) {
  std::priority_queue<double, std::vector<double>, std::greater<>> free_at;
  for (int w = 0; w < workers; ++w) free_at.push(0.0);
  Replay replay;
  for (double t : tasks) {
    const double start = free_at.top();
    free_at.pop();
    const double end = start + t + latency;
    replay.makespan = std::max(replay.makespan, end);
    free_at.push(end);
  }
  return replay;
}

}  // namespace

int main(int argc, char** argv) {
  std::string from;
  std::string spec_path = "examples/swimming.txtpb";
  std::string worker_list = "2,20,260";
  double latency = 0.001;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--from") from = argv[i + 1];
    if (flag == "--spec") spec_path = argv[i + 1];
    if (flag == "--workers") worker_list = argv[i + 1];
    if (flag == "--latency-ms") latency = std::atof(argv[i + 1]) / 1000.0;
  }
  const std::vector<ero::Genome> genomes = ero::bench::LoadPopulationGenomes(from);
  if (genomes.empty()) {
    std::fprintf(stderr, "usage: efficiency_bench --from FINAL_POPULATION.json [--spec SPEC] "
                         "[--latency-ms L] [--workers 2,20,260]\n");
    return 1;
  }
  const auto project = ero::bench::LoadProject(spec_path);
  if (!project.ok()) {
    std::fprintf(stderr, "%s\n", project.status().ToString().c_str());
    return 1;
  }
  std::vector<int> workers;
  std::stringstream list(worker_list);
  for (std::string item; std::getline(list, item, ',');) {
    const int w = std::atoi(item.c_str());
    if (w < 1) {
      std::fprintf(stderr, "--workers: '%s' is not a worker count\n", item.c_str());
      return 1;
    }
    workers.push_back(w);
  }

  // One task per genome and environment, each timed alone on this thread.
  const ero::EvaluationPlan& plan = project->evaluation;
  std::vector<double> tasks;
  std::vector<double> scores(genomes.size(), 0.0);
  for (std::size_t i = 0; i < genomes.size(); ++i) {
    for (std::size_t e = 0; e < plan.environments.size(); ++e) {
      const auto start = Clock::now();
      const ero::EvaluationResult r =
          ero::Evaluate(genomes[i], plan.For(e), ero::EvaluationSeed(project->seed, i + 1));
      tasks.push_back(Seconds(start));
      scores[i] = e == 0 ? r.fitness : std::min(scores[i], r.fitness);
    }
  }
  const double simulating = std::accumulate(tasks.begin(), tasks.end(), 0.0);

  // The serial part: what the server does between the last result and the first new task.
  ero::EvolutionConfig config = project->evolution;
  config.population_size = static_cast<int>(genomes.size());
  ero::Evolution evolution(config, project->seed, genomes);
  ero::Random rng(7);
  std::vector<double> serial_times;
  for (int g = 0; g < 5; ++g) {
    const auto start = Clock::now();
    evolution.Advance(scores);
    serial_times.push_back(Seconds(start));
    for (double& s : scores) s = rng.Uniform(0.0, 10.0);
  }
  std::sort(serial_times.begin(), serial_times.end());
  const double serial = serial_times[serial_times.size() / 2];

  std::vector<double> sorted = tasks;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  std::printf("%zu tasks from %s (%s), evaluated on one thread\n", tasks.size(), from.c_str(),
              spec_path.c_str());
  std::printf("task time: mean %.1f ms, median %.1f ms, longest %.1f ms; serial part %.1f ms; "
              "dispatch %.1f ms per task\n",
              1000.0 * simulating / static_cast<double>(tasks.size()),
              1000.0 * sorted[sorted.size() / 2], 1000.0 * sorted.front(), 1000.0 * serial,
              1000.0 * latency);
  std::printf("%8s %12s %11s %10s %12s %9s %14s\n", "workers", "generation", "efficiency",
              "tail wait", "serial wait", "dispatch", "longest first");
  for (int w : workers) {
    const double makespan = Schedule(tasks, w, latency).makespan;
    const double generation = makespan + serial;
    const double total = static_cast<double>(w) * generation;
    const double dispatch = latency * static_cast<double>(tasks.size());
    const double tail = total - simulating - dispatch - static_cast<double>(w) * serial;
    const double best = Schedule(sorted, w, latency).makespan + serial;
    std::printf("%8d %10.3f s %10.1f%% %9.1f%% %11.1f%% %8.1f%% %13.1f%%\n", w, generation,
                100.0 * simulating / total, 100.0 * tail / total,
                100.0 * static_cast<double>(w) * serial / total, 100.0 * dispatch / total,
                100.0 * simulating / (static_cast<double>(w) * best));
  }
  return 0;
}

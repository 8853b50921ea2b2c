// Parallel efficiency at generation boundaries (thesis 2.3.1, Fig. 2.15), measured and modelled.
//
// Every genome of a real population (--from, e.g. results/swimming/final_population.json) is
// evaluated once on one thread with the spec's evaluation (--spec, default
// examples/swimming.txtpb), and its time is kept. Then the next generation is made from those
// results (Evolution::Reproduce, as the server does, each child's tasks prepared as soon as it
// is final: the times kept) and evaluated until its two shortest times agree within a tenth
// (2 to 6 times), the shortest time of each task kept: that
// generation is the one modelled; its elites' tasks are left out, as the server carries their
// results over. The serial part of a generation made whole before it is queued is the median
// of five more reproductions (on random scores), each with the next generation's tasks
// prepared after it; the speciation that follows each is timed apart, as the server does it
// while the next generation is evaluated. The offspring generation is replayed for W one-thread workers (Makespan, lease_model.h: leases
// of --latency-ms per call, tasks run in the order they came), and the generation ends when the
// last result is in. Printed for every W of --workers, the efficiency (worker time spent
// simulating / (W x generation)) of:
//
//   1 per call     one task per lease, in queue order (the population's), the generation queued
//                  once made whole (every worker waits for the serial part): ero-worker before
//                  issue 16
//   prefetch 2     each worker holding 2 tasks ready beside the one it runs, queue order
//   +parts         ... the queue sorted longest predicted first (task_order.h: phenotype parts)
//   +ready back    ... and a worker that holds nothing gets its ready tasks from the back of
//                  the queue (scheduler_take.cpp): the server before it streamed generations
//   parent time    the same, with each task's cost predicted from its first parent's measured
//                  time instead, scaled by their parts (the other predictor; the server
//                  does not use it)
//   known order    the same with the queue sorted by the measured times, the best a
//                  prediction could reach
//   spec waited    +ready back, with the speciation waited for too (the server before it was
//                  done while the next generation is evaluated)
//   serial wait    the serial part's share of a generation made whole first (+ready back)
//
// and, streamed (Scheduler::Options::stream_generations: each child's tasks queued as soon as
// it is final, at the times measured, each taking its place in the queue by its predicted cost):
//
//   streamed       with +ready back's rules: the server before the taper
//   +taper         ... and a worker's ready places filled only while the tasks not yet leased
//                  leave each worker its share (Scheduler::PrefetchLocked)
//   +hand-over     ... and an idle worker that finds nothing queued takes over a task waiting
//                  on another worker (Scheduler::TakeOverLocked)
//   +idle first    ... and, while more is coming, a worker whose thread is idle answered as
//                  soon as a task is queued, not only in full (Scheduler::Options::idle_first):
//                  the server now
//   foreseen       +idle first, and each worker calling a round trip before its running task
//                  ends, when the task runs its full length (Policy::ends_foreseen: not the
//                  server's; docs/performance.md says why)
//   known times    +idle first, with the queue ordered by the measured times
//   bound          the shortest the generation could take, whatever the order and with no
//                  round trips (Bound)
//
// and "generation", the seconds one generation takes the server now (+idle first), and where
// the rest of the workers' time goes then (Idle, lease_model.h; shares of workers x generation,
// so that efficiency + the three = 100 %): "start", before each worker's first task (the first
// child made, the first round trip); "tail", after each worker's last task that counted until
// the generation's last result; "between", waits between a worker's tasks (and a task run
// twice before its last result that counted).
//
//   efficiency_bench --from FINAL_POPULATION.json [--spec SPEC] [--latency-ms L]
//                    [--workers 2,20,100,260]   (the goal's 20 and 100 among them)
//                    [--save-generation FILE]   (the streamed generation, for pool_bench)
//
// The model's rules are tested on small generations in tests/lease_model_test.cpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <numeric>
#include <string>
#include <unordered_map>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/generation_file.h"
#include "bench/lease_model.h"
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
#include "server/scheduler/task_order.h"
#include "worker/sim/evaluation.h"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double ab = 0.0, aa = 0.0, bb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab += (a[i] - ma) * (b[i] - mb);
    aa += (a[i] - ma) * (a[i] - ma);
    bb += (b[i] - mb) * (b[i] - mb);
  }
  return aa > 0.0 && bb > 0.0 ? ab / std::sqrt(aa * bb) : 0.0;
}

using ero::bench::AtOnce;
using ero::bench::Bound;
using ero::bench::Makespan;
using ero::bench::Policy;
using ero::bench::QueuedTask;

// One generation's tasks (one per genome and environment, in population order), each timed alone
// on this thread, with the costs the server predicts for them.
struct Measured {
  std::vector<double> tasks;   // seconds
  std::vector<double> parts;   // predicted by phenotype parts (task_order.h)
  std::vector<double> scores;  // per genome: its fitness (the lowest over environments)
  std::vector<double> to_end;  // 1 where the evaluation ran its full length
};

// Whether the two shortest of `times` agree within a tenth (an evaluation is deterministic: its
// times differ by the machine's pauses only).
bool TwoAgree(std::vector<double> times) {
  if (times.size() < 2) return false;
  std::sort(times.begin(), times.end());
  return times[1] <= 1.1 * times[0];
}

// Each task timed `repeats` times, the shortest kept: a pause of this VM (a tenth of a second
// and more, now and then) would otherwise make one evaluation the generation's longest. With
// repeats, a task is timed again (up to 6 times) until its two shortest times agree, as pauses
// came often enough in some hours to spoil two.
Measured Measure(const std::vector<ero::Genome>& genomes, const ero::ProjectOptions& project,
                 int repeats = 1) {
  const ero::EvaluationPlan& plan = project.evaluation;
  Measured m;
  m.scores.assign(genomes.size(), 0.0);
  for (std::size_t i = 0; i < genomes.size(); ++i) {
    for (std::size_t e = 0; e < plan.environments.size(); ++e) {
      m.parts.push_back(ero::PredictedCost(genomes[i], plan.base.validity.max_parts));
      ero::EvaluationResult r;
      std::vector<double> times;
      while (static_cast<int>(times.size()) < repeats ||
             (repeats > 1 && times.size() < 6 && !TwoAgree(times))) {
        const auto start = Clock::now();
        r = ero::Evaluate(genomes[i], plan.For(e), ero::EvaluationSeed(project.seed, i + 1));
        times.push_back(Seconds(start));
      }
      m.tasks.push_back(*std::min_element(times.begin(), times.end()));
      m.to_end.push_back(r.stop_reason == ero::StopReason::kFinished ? 1.0 : 0.0);
      m.scores[i] = e == 0 ? r.fitness : std::min(m.scores[i], r.fitness);
    }
  }
  return m;
}

// Each offspring task's cost predicted from its first parent's measured time on the same
// environment, scaled by the parts of the offspring against the parent's; an offspring without
// a measured parent gets its parts times the mean seconds per part of the parents.
std::vector<double> FromParents(const std::vector<ero::Individual>& parents, const Measured& was,
                                const std::vector<ero::Individual>& offspring,
                                const Measured& now, std::size_t environments) {
  std::unordered_map<std::uint64_t, std::size_t> index;
  for (std::size_t i = 0; i < parents.size(); ++i) index[parents[i].id] = i;
  const double per_part = std::accumulate(was.tasks.begin(), was.tasks.end(), 0.0) /
                          std::accumulate(was.parts.begin(), was.parts.end(), 0.0);
  std::vector<double> costs;
  for (std::size_t i = 0; i < offspring.size(); ++i) {
    const auto parent = index.find(offspring[i].parents[0]);
    for (std::size_t e = 0; e < environments; ++e) {
      const double parts = now.parts[i * environments + e];
      if (parent == index.end()) {
        costs.push_back(parts * per_part);
        continue;
      }
      const std::size_t task = parent->second * environments + e;
      costs.push_back(was.tasks[task] * parts / was.parts[task]);
    }
  }
  return costs;
}

// The tasks in the order of decreasing `costs`, ties in queue order.
std::vector<double> Ordered(const std::vector<double>& tasks, const std::vector<double>& costs) {
  std::vector<double> order;
  for (int i : ero::LongestFirst(costs)) order.push_back(tasks[static_cast<std::size_t>(i)]);
  return order;
}

// The serial part of a generation as the server has it: what every worker waits for (the
// reproduction, and the next generation's tasks prepared as Scheduler::PrepareGeneration does:
// a copy of each genome and its predicted cost), and the speciation of the next generation,
// done while it is evaluated (Project::Speciation::kLater).
struct Serial {
  double waited = 0.0;
  double overlapped = 0.0;
  // In the first reproduction, the seconds from its start at which each individual was made
  // and its tasks prepared: when the server (streaming the generation) queues them.
  std::vector<double> ready;
};

// On a copy of `evolution`, six reproductions: the first on `scores`, as the server streams
// it (`ready`; `offspring`: the population it made), then five on random scores, each made
// whole and then its tasks prepared (the medians of `waited` and `overlapped`).
Serial SerialPart(const ero::Evolution& evolution, const std::vector<double>& scores,
                  int max_parts, std::vector<ero::Individual>* offspring) {
  ero::Random rng(7);
  Serial serial;
  std::vector<double> waited, overlapped;
  ero::Evolution copy = evolution;
  std::vector<double> s = scores;
  serial.ready.assign(static_cast<std::size_t>(evolution.config().population_size), 0.0);
  for (int g = 0; g < 6; ++g) {
    std::vector<ero::Individual> replaced;  // (the server keeps it for the results' rows)
    const auto start = Clock::now();
    // Streamed: each child's genome copied for its tasks and its cost predicted as soon as it
    // is final, on the brood's thread, as the server's scheduler does.
    auto streamed = [&](std::size_t k, const ero::Individual& child) {
      const auto genome = std::make_shared<const ero::Genome>(child.genome);
      const double cost = ero::PredictedCost(child, max_parts);
      if (k < serial.ready.size() && genome && cost >= 0.0) serial.ready[k] = Seconds(start);
    };
    copy.Reproduce(s, &replaced, g == 0 ? ero::IndividualReady(streamed) : nullptr);
    if (g > 0) {  // made whole, then the tasks prepared (Scheduler::PrepareGeneration)
      std::vector<std::shared_ptr<const ero::Genome>> genomes;
      std::vector<double> costs;
      for (const ero::Individual& individual : copy.population()) {
        genomes.push_back(std::make_shared<const ero::Genome>(individual.genome));
        costs.push_back(ero::PredictedCost(individual, max_parts));
      }
      waited.push_back(Seconds(start));
    }
    const auto speciation = Clock::now();
    copy.Speciate();
    if (g > 0) overlapped.push_back(Seconds(speciation));
    if (g == 0) *offspring = copy.population();
    for (double& x : s) x = rng.Uniform(0.0, 10.0);
  }
  std::sort(waited.begin(), waited.end());
  std::sort(overlapped.begin(), overlapped.end());
  serial.waited = waited[waited.size() / 2];
  serial.overlapped = overlapped[overlapped.size() / 2];
  return serial;
}

// Whether the server carries an individual's results over instead of evaluating it
// (Project::CarryElites): an elite, without lifetime learning.
bool Carried(const ero::Individual& individual, const ero::ProjectOptions& project) {
  return ero::CarriesElites(project) && individual.origin == ero::Origin::kElite;
}

// `values` (one per individual and environment) without those of the individuals carried over.
std::vector<double> Evaluated(const std::vector<double>& values,
                              const std::vector<ero::Individual>& offspring,
                              const ero::ProjectOptions& project) {
  const std::size_t environments = project.evaluation.environments.size();
  std::vector<double> kept;
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (!Carried(offspring[k / environments], project)) kept.push_back(values[k]);
  }
  return kept;
}

// The evaluated tasks (`tasks`, `parts`: as Evaluated gives them) streamed, as the server
// does: each child's tasks queued when it was final (`ready`, measured), each task taking its
// place in the queue by its predicted cost.
std::vector<QueuedTask> Streamed(const std::vector<double>& tasks, const std::vector<double>& parts,
                                 const std::vector<ero::Individual>& offspring,
                                 const ero::ProjectOptions& project,
                                 const std::vector<double>& ready,
                                 const std::vector<double>& to_end) {
  std::vector<double> individual_of;
  for (std::size_t k = 0; k < offspring.size() * project.evaluation.environments.size(); ++k) {
    individual_of.push_back(static_cast<double>(k / project.evaluation.environments.size()));
  }
  individual_of = Evaluated(individual_of, offspring, project);
  std::vector<QueuedTask> streamed;
  for (int i : ero::LongestFirst(parts)) {
    const auto k = static_cast<std::size_t>(i);
    streamed.push_back({tasks[k], ready[static_cast<std::size_t>(individual_of[k])],
                        to_end[k] > 0.0});
  }
  return streamed;
}

struct Args {
  std::string from;
  std::string spec_path = "examples/swimming.txtpb";
  std::vector<int> workers = {2, 20, 100, 260};
  double latency = 0.001;
  std::string save;  // the streamed generation, for pool_bench
};

bool ParseArgs(int argc, char** argv, Args* args) {
  return ero::bench::ForEachFlag(argc, argv, [args](const std::string& flag,
                                                    const std::string& value) {
    if (flag == "--from") {
      args->from = value;
    } else if (flag == "--spec") {
      args->spec_path = value;
    } else if (flag == "--workers") {
      return ero::bench::CountsFlag(flag, value, &args->workers);
    } else if (flag == "--save-generation") {
      args->save = value;
    } else if (flag == "--latency-ms") {
      return ero::bench::LatencyFlag(value, &args->latency);
    } else {
      std::fprintf(stderr, "unknown flag '%s' (--from, --spec, --workers, --latency-ms, "
                           "--save-generation)\n",
                   flag.c_str());
      return false;
    }
    return true;
  });
}

// The efficiency of each policy with the generation made whole first (efficiency_bench's
// first table), per worker count: `tasks` in queue order, ordered by `parts`, by `from_parents`
// or by their own times.
void PrintMadeWhole(const Args& args, const std::vector<double>& tasks,
                    const std::vector<double>& parts, const std::vector<double>& from_parents,
                    const Serial& part) {
  const double simulating = std::accumulate(tasks.begin(), tasks.end(), 0.0);
  const double serial = part.waited;
  std::vector<double> sorted = tasks;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  const std::vector<double> predicted = Ordered(tasks, parts);
  const std::vector<double> by_parents = Ordered(tasks, from_parents);
  std::printf("made whole, then queued (the server before it streamed generations):\n");
  std::printf("%8s %11s %11s %11s %11s %11s %11s %11s %11s\n", "workers", "1 per call",
              "prefetch 2", "+parts", "+ready back", "parent time", "known order", "spec waited",
              "serial wait");
  const Policy single{.prefetch = 0}, ahead{.prefetch = 2},
      back{.prefetch = 2, .ready_from_back = true};
  for (int w : args.workers) {
    auto efficiency = [&](const std::vector<double>& order, Policy policy, double waited) {
      const double generation = Makespan(AtOnce(order), w, args.latency, policy) + waited;
      return 100.0 * simulating / (static_cast<double>(w) * generation);
    };
    const double made_whole = Makespan(AtOnce(predicted), w, args.latency, back) + serial;
    // ("spec waited": had the workers waited for the speciation too.)
    std::printf("%8d %10.1f%% %10.1f%% %10.1f%% %10.1f%% %10.1f%% %10.1f%% %10.1f%% %10.1f%%\n", w,
                efficiency(tasks, single, serial), efficiency(tasks, ahead, serial),
                efficiency(predicted, ahead, serial), efficiency(predicted, back, serial),
                efficiency(by_parents, back, serial), efficiency(sorted, back, serial),
                efficiency(predicted, back, serial + part.overlapped), 100.0 * serial / made_whole);
  }
}

// The efficiency of each streamed policy (efficiency_bench's second table), per worker count.
void PrintStreamed(const Args& args, const std::vector<double>& tasks,
                   const std::vector<QueuedTask>& streamed, const std::vector<QueuedTask>& known) {
  const double simulating = std::accumulate(tasks.begin(), tasks.end(), 0.0);
  std::printf("streamed (each child queued once it is final):\n");
  std::printf("%8s %12s %9s %9s %10s %11s %9s %11s %8s %7s %7s %7s\n", "workers", "generation",
              "streamed", "+taper", "+hand-over", "+idle first", "foreseen", "known times",
              "bound", "start", "tail", "between");
  const Policy back{.prefetch = 2, .ready_from_back = true};
  Policy taper = back, hand_over = back;
  taper.taper = hand_over.taper = true;
  hand_over.hand_over = true;
  Policy now = hand_over;  // the server now
  now.idle_first = true;
  Policy foreseen = now;
  foreseen.ends_foreseen = true;
  for (int w : args.workers) {
    auto efficiency = [&](const std::vector<QueuedTask>& queued, Policy policy) {
      return 100.0 * simulating /
             (static_cast<double>(w) * Makespan(queued, w, args.latency, policy));
    };
    ero::bench::Idle idle;
    const double generation = Makespan(streamed, w, args.latency, now, &idle);
    const double share = 100.0 / (static_cast<double>(w) * generation);
    std::printf("%8d %10.3f s %8.1f%% %8.1f%% %9.1f%% %10.1f%% %8.1f%% %10.1f%% %7.1f%% %6.1f%% "
                "%6.1f%% %6.1f%%\n",
                w, generation, efficiency(streamed, back), efficiency(streamed, taper),
                efficiency(streamed, hand_over), share * simulating,
                efficiency(streamed, foreseen), efficiency(known, now),
                100.0 * simulating / (static_cast<double>(w) * Bound(streamed, w)),
                share * idle.start, share * idle.tail, share * idle.between);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!ParseArgs(argc, argv, &args)) return 1;
  std::string error;
  const std::vector<ero::Genome> genomes =
      ero::bench::LoadPopulationGenomes(args.from, static_cast<std::size_t>(-1), &error);
  if (genomes.empty()) {
    if (!args.from.empty()) {
      std::fprintf(stderr, "--from %s: %s\n", args.from.c_str(),
                   error.empty() ? "no genomes in it" : error.c_str());
    }
    std::fprintf(stderr, "usage: efficiency_bench --from FINAL_POPULATION.json [--spec SPEC] "
                         "[--latency-ms L] [--workers 2,20,100,260] [--save-generation FILE]\n");
    return 1;
  }
  const auto project = ero::bench::LoadProject(args.spec_path);
  if (!project.ok()) {
    std::fprintf(stderr, "%s\n", project.status().ToString().c_str());
    return 1;
  }
  // The file's population is measured; the generation modelled is its offspring, which the
  // server orders before any of them has run.
  const Measured parents = Measure(genomes, *project);
  ero::EvolutionConfig config = project->evolution;
  config.population_size = static_cast<int>(genomes.size());
  ero::Evolution evolution(config, project->seed, genomes);
  std::vector<ero::Individual> offspring;
  const Serial part = SerialPart(evolution, parents.scores,
                                 project->evaluation.base.validity.max_parts, &offspring);
  std::vector<ero::Genome> children;
  for (const ero::Individual& i : offspring) children.push_back(i.genome);
  const Measured m = Measure(children, *project, /*repeats=*/2);
  // The elites' tasks are not made (their results are carried over): not modelled either.
  const std::vector<double> tasks = Evaluated(m.tasks, offspring, *project);
  const std::vector<double> parts = Evaluated(m.parts, offspring, *project);
  const std::vector<double> from_parents =
      Evaluated(FromParents(evolution.population(), parents, offspring, m,
                            project->evaluation.environments.size()),
                offspring, *project);

  const std::vector<double> to_end = Evaluated(m.to_end, offspring, *project);
  const std::vector<QueuedTask> streamed =
      Streamed(tasks, parts, offspring, *project, part.ready, to_end);
  // (The same, ordered by the times measured: the best a prediction could do.)
  const std::vector<QueuedTask> known =
      Streamed(tasks, tasks, offspring, *project, part.ready, to_end);

  const double simulating = std::accumulate(tasks.begin(), tasks.end(), 0.0);
  std::vector<double> sorted = tasks;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  std::printf("%zu tasks: the offspring of %s (%s), evaluated on one thread until the two "
              "shortest times agree within a tenth (2 to 6 times; the shortest kept); %zu elites' "
              "tasks carried over\n",
              tasks.size(), args.from.c_str(), args.spec_path.c_str(), m.tasks.size() - tasks.size());
  std::printf("task time: mean %.1f ms, median %.1f ms, longest %.1f ms; serial part %.1f ms "
              "waited for made whole (streamed: first child final at %.1f ms, last at %.1f ms), "
              "%.1f ms of speciation while the generation is evaluated; round trip %.1f ms\n"
              "correlation with the time: phenotype parts %.2f, the parent's time scaled "
              "by parts %.2f\n",
              1000.0 * simulating / static_cast<double>(tasks.size()),
              1000.0 * sorted[sorted.size() / 2], 1000.0 * sorted.front(), 1000.0 * part.waited,
              1000.0 * part.ready.front(), 1000.0 * part.ready.back(), 1000.0 * part.overlapped,
              1000.0 * args.latency, Correlation(parts, tasks), Correlation(from_parents, tasks));
  std::printf("efficiency = time simulating / (workers x generation), the generation from the "
              "last result before it (made whole first: + serial part); one-thread workers\n");
  PrintMadeWhole(args, tasks, parts, from_parents, part);
  PrintStreamed(args, tasks, streamed, known);
  if (!args.save.empty() && !ero::bench::WriteGeneration(args.save, streamed)) {
    std::fprintf(stderr, "--save-generation %s: cannot be written\n", args.save.c_str());
    return 1;
  }
  return 0;
}

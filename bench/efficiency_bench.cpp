// Parallel efficiency at generation boundaries (thesis 2.3.1, Fig. 2.15), measured and modelled.
//
// Every genome of a real population (--from, e.g. results/swimming/final_population.json) is
// evaluated once on one thread with the spec's evaluation (--spec, default
// examples/swimming.txtpb), and its time is kept. Then the next generation is made from those
// results (Evolution::Reproduce, as the server does, each child's tasks prepared as soon as it
// is final: the times kept) and evaluated the same way: that generation is the one modelled;
// its elites' tasks are left out, as the server carries their results over. The serial part of
// a generation made whole before it is queued is the median of five more reproductions (on
// random scores), each with the next generation's tasks prepared after it; the speciation that
// follows each is timed apart, as the server does it while the next generation is evaluated.
// The offspring generation is replayed for W one-thread workers (Makespan below: leases of
// --latency-ms per call, tasks run in the order they came), and the generation ends when the
// last result is in. Printed for every W of --workers, the efficiency (worker time spent
// simulating / (W x generation)) of:
//
//   1 per call     one task per lease, in queue order (the population's), the generation queued
//                  once made whole (every worker waits for the serial part): ero-worker before
//                  issue 16
//   prefetch 2     each worker holding 2 tasks ready beside the one it runs, queue order
//   +parts         ... the queue sorted longest predicted first (task_order.h: phenotype parts)
//   +ready back    ... and a worker that holds nothing gets its ready tasks from the back of
//                  the queue (scheduler_leases.cpp): the server before it streamed generations
//   parent time    the same, with each task's cost predicted from its first parent's measured
//                  time instead, scaled by their parts (the other predictor; the server
//                  does not use it)
//   known order    the same with the queue sorted by the measured times, the best a
//                  prediction could reach
//   spec waited    +ready back, with the speciation waited for too (the server before it was
//                  done while the next generation is evaluated)
//   streamed       +ready back, with each child's tasks queued as soon as it is final (at the
//                  times measured), each taking its place in the queue by its predicted cost:
//                  the server now (Scheduler::Options::stream_generations)
//
// and "generation", the seconds one generation takes the server now (streamed); "serial wait",
// the serial part's share of a generation made whole before it is queued (+ready back).
//
//   efficiency_bench --from FINAL_POPULATION.json [--spec SPEC] [--latency-ms L]
//                    [--workers 2,20,260]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <functional>
#include <memory>
#include <numeric>
#include <queue>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <unordered_map>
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

// How the server hands out a generation's tasks in the model.
struct Policy {
  int prefetch = 0;  // tasks a one-thread worker holds ready beside the one it runs
  // A worker that holds nothing (at a generation's start) gets its ready tasks from the back
  // of the queue, the shortest predicted, so that the longest go to as many workers as possible.
  bool ready_from_back = false;
};

// A task as the model queues it: its seconds, and when it is queued (0: with the others).
struct QueuedTask {
  double seconds = 0.0;
  double queued = 0.0;
};

// The tasks in queue order, all queued at once.
std::vector<QueuedTask> AtOnce(const std::vector<double>& tasks) {
  std::vector<QueuedTask> queued;
  for (double t : tasks) queued.push_back({t, 0.0});
  return queued;
}

// The seconds from the first lease to the last result of one generation whose tasks, in queue
// order, take `tasks` seconds each, on `workers` one-thread workers: each worker leases as
// many tasks as its thread and its prefetch have room for, in one call that takes `latency`
// seconds, whenever it has room and no call under way; its thread runs the tasks in the order
// they came. Without prefetch this is greedy list scheduling with a round trip per task. A task
// queued later than the others takes its place in the queue when it comes; while more is
// coming, a worker's call is answered only with all it has room for, and a worker that could
// not be is answered when enough has come (the server answers its long poll).
double Makespan(const std::vector<QueuedTask>& tasks, int workers, double latency, Policy policy) {
  std::set<std::size_t> queue;  // positions in `tasks` of those queued and not yet leased
  struct Worker {
    std::deque<double> ready;
    double busy_until = -1.0;  // < 0: idle
    bool calling = false;
  };
  std::vector<Worker> pool(static_cast<std::size_t>(workers));
  // Events: (time, worker, 0 = a task ends, 1 = a lease arrives with the tasks in `arriving`,
  // 2 = the task at position `worker` is queued).
  using Event = std::tuple<double, int, int>;
  std::priority_queue<Event, std::vector<Event>, std::greater<>> events;
  std::size_t coming = 0;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].queued <= 0.0) {
      queue.insert(i);
    } else {
      events.emplace(tasks[i].queued, static_cast<int>(i), 2);
      ++coming;
    }
  }
  std::vector<std::vector<double>> arriving(pool.size());
  double makespan = 0.0;
  auto call = [&](int w, double now) {
    Worker& k = pool[static_cast<std::size_t>(w)];
    const int held = static_cast<int>(k.ready.size()) + (k.busy_until >= 0.0 ? 1 : 0);
    const int room = 1 + policy.prefetch - held;
    if (k.calling || room <= 0 || queue.empty()) return;
    // While more is coming, a call is answered only in full, or with 8 at least
    // (Scheduler::WholeAnswerLocked).
    if (coming > 0 && static_cast<int>(queue.size()) < std::min(room, 8)) return;
    // The server takes the tasks when the call arrives; modelled at its start.
    std::vector<double>& got = arriving[static_cast<std::size_t>(w)];
    for (int i = 0; i < room && !queue.empty(); ++i) {
      const bool back = policy.ready_from_back && held == 0 && i >= 1;
      const auto it = back ? std::prev(queue.end()) : queue.begin();
      got.push_back(tasks[*it].seconds);
      queue.erase(it);
    }
    k.calling = true;
    events.emplace(now + latency, w, 1);
  };
  auto start_next = [&](int w, double now) {
    Worker& k = pool[static_cast<std::size_t>(w)];
    if (k.busy_until >= 0.0 || k.ready.empty()) return;
    k.busy_until = now + k.ready.front();
    k.ready.pop_front();
    events.emplace(k.busy_until, w, 0);
  };
  for (int w = 0; w < workers; ++w) call(w, 0.0);
  while (!events.empty()) {
    const auto [now, w, kind] = events.top();
    events.pop();
    if (kind == 2) {
      queue.insert(static_cast<std::size_t>(w));
      --coming;
      // The long polls waiting are answered (ServeWaitersLocked): whoever has room asks.
      for (int v = 0; v < workers && !queue.empty(); ++v) call(v, now);
      continue;
    }
    Worker& k = pool[static_cast<std::size_t>(w)];
    if (kind == 1) {
      k.calling = false;
      for (double t : arriving[static_cast<std::size_t>(w)]) k.ready.push_back(t);
      arriving[static_cast<std::size_t>(w)].clear();
    } else {
      k.busy_until = -1.0;
      makespan = std::max(makespan, now);
    }
    start_next(w, now);
    call(w, now);
    // Idle workers whose calls found the queue empty wait for the next task queued, if any.
  }
  return makespan;
}

// One generation's tasks (one per genome and environment, in population order), each timed alone
// on this thread, with the costs the server predicts for them.
struct Measured {
  std::vector<double> tasks;   // seconds
  std::vector<double> parts;   // predicted by phenotype parts (task_order.h)
  std::vector<double> scores;  // per genome: its fitness (the lowest over environments)
};

Measured Measure(const std::vector<ero::Genome>& genomes, const ero::ProjectOptions& project) {
  const ero::EvaluationPlan& plan = project.evaluation;
  Measured m;
  m.scores.assign(genomes.size(), 0.0);
  for (std::size_t i = 0; i < genomes.size(); ++i) {
    for (std::size_t e = 0; e < plan.environments.size(); ++e) {
      m.parts.push_back(ero::PredictedCost(genomes[i], plan.base.validity.max_parts));
      const auto start = Clock::now();
      const ero::EvaluationResult r =
          ero::Evaluate(genomes[i], plan.For(e), ero::EvaluationSeed(project.seed, i + 1));
      m.tasks.push_back(Seconds(start));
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
                                 const std::vector<double>& ready) {
  std::vector<double> individual_of;
  for (std::size_t k = 0; k < offspring.size() * project.evaluation.environments.size(); ++k) {
    individual_of.push_back(static_cast<double>(k / project.evaluation.environments.size()));
  }
  individual_of = Evaluated(individual_of, offspring, project);
  std::vector<QueuedTask> streamed;
  for (int i : ero::LongestFirst(parts)) {
    const auto k = static_cast<std::size_t>(i);
    streamed.push_back({tasks[k], ready[static_cast<std::size_t>(individual_of[k])]});
  }
  return streamed;
}

struct Args {
  std::string from;
  std::string spec_path = "examples/swimming.txtpb";
  std::vector<int> workers = {2, 20, 260};
  double latency = 0.001;
};

bool ParseArgs(int argc, char** argv, Args* args) {
  std::string worker_list;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--from") args->from = argv[i + 1];
    if (flag == "--spec") args->spec_path = argv[i + 1];
    if (flag == "--workers") worker_list = argv[i + 1];
    if (flag == "--latency-ms") args->latency = std::atof(argv[i + 1]) / 1000.0;
  }
  if (worker_list.empty()) return true;
  args->workers.clear();
  std::stringstream list(worker_list);
  for (std::string item; std::getline(list, item, ',');) {
    const int w = std::atoi(item.c_str());
    if (w < 1) {
      std::fprintf(stderr, "--workers: '%s' is not a worker count\n", item.c_str());
      return false;
    }
    args->workers.push_back(w);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!ParseArgs(argc, argv, &args)) return 1;
  const std::vector<ero::Genome> genomes = ero::bench::LoadPopulationGenomes(args.from);
  if (genomes.empty()) {
    std::fprintf(stderr, "usage: efficiency_bench --from FINAL_POPULATION.json [--spec SPEC] "
                         "[--latency-ms L] [--workers 2,20,260]\n");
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
  const double serial = part.waited;
  std::vector<ero::Genome> children;
  for (const ero::Individual& i : offspring) children.push_back(i.genome);
  const Measured m = Measure(children, *project);
  // The elites' tasks are not made (their results are carried over): not modelled either.
  const std::vector<double> tasks = Evaluated(m.tasks, offspring, *project);
  const std::vector<double> parts = Evaluated(m.parts, offspring, *project);
  const std::vector<double> from_parents =
      Evaluated(FromParents(evolution.population(), parents, offspring, m,
                            project->evaluation.environments.size()),
                offspring, *project);

  const std::vector<QueuedTask> streamed = Streamed(tasks, parts, offspring, *project, part.ready);

  const double simulating = std::accumulate(tasks.begin(), tasks.end(), 0.0);
  std::vector<double> sorted = tasks;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  const std::vector<double> predicted = Ordered(tasks, parts);
  const std::vector<double> by_parents = Ordered(tasks, from_parents);
  std::printf("%zu tasks: the offspring of %s (%s), evaluated on one thread; %zu elites' tasks "
              "carried over\n",
              tasks.size(), args.from.c_str(), args.spec_path.c_str(), m.tasks.size() - tasks.size());
  std::printf("task time: mean %.1f ms, median %.1f ms, longest %.1f ms; serial part %.1f ms "
              "waited for made whole (streamed: first child final at %.1f ms, last at %.1f ms), "
              "%.1f ms of speciation while the generation is evaluated; round trip %.1f ms\n"
              "correlation with the time: phenotype parts %.2f, the parent's time scaled "
              "by parts %.2f\n",
              1000.0 * simulating / static_cast<double>(tasks.size()),
              1000.0 * sorted[sorted.size() / 2], 1000.0 * sorted.front(), 1000.0 * serial,
              1000.0 * part.ready.front(), 1000.0 * part.ready.back(), 1000.0 * part.overlapped,
              1000.0 * args.latency, Correlation(parts, tasks), Correlation(from_parents, tasks));
  std::printf("efficiency = time simulating / (workers x generation), the generation from the "
              "last result before it (made whole first: + serial part); one-thread workers\n");
  std::printf("%8s %12s %11s %11s %11s %11s %11s %11s %11s %11s %11s\n", "workers",
              "generation", "1 per call", "prefetch 2", "+parts", "+ready back", "parent time",
              "known order", "spec waited", "serial wait", "streamed");
  const Policy single{0, false}, ahead{2, false}, back{2, true};
  for (int w : args.workers) {
    auto efficiency = [&](const std::vector<double>& order, Policy policy, double waited) {
      const double generation = Makespan(AtOnce(order), w, args.latency, policy) + waited;
      return 100.0 * simulating / (static_cast<double>(w) * generation);
    };
    const double made_whole = Makespan(AtOnce(predicted), w, args.latency, back) + serial;
    const double generation = Makespan(streamed, w, args.latency, back);
    // ("spec waited": the server now, had the workers waited for the speciation too.)
    std::printf("%8d %10.3f s %10.1f%% %10.1f%% %10.1f%% %10.1f%% %10.1f%% %10.1f%% %10.1f%% "
                "%10.1f%% %10.1f%%\n",
                w, generation, efficiency(tasks, single, serial), efficiency(tasks, ahead, serial),
                efficiency(predicted, ahead, serial), efficiency(predicted, back, serial),
                efficiency(by_parents, back, serial), efficiency(sorted, back, serial),
                efficiency(predicted, back, serial + part.overlapped), 100.0 * serial / made_whole,
                100.0 * simulating / (static_cast<double>(w) * generation));
  }
  return 0;
}

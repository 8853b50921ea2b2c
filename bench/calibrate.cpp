// Calibration of the open physics points (docs/physics.md): evaluates creatures over a grid of
// drag coefficients and torque scales and prints how far they swim, so the defaults can be
// chosen against the thesis's results.
//
//   calibrate [OPTIONS] GENOME.json...        per creature: the distance swum in each cell of the
//                                             grid, or the watchdog's reason for stopping
//   calibrate [OPTIONS] --random N            N random creatures (Algorithm A.1.1), summarised
//   calibrate [OPTIONS] --mutants N [--mutations M]
//                                             N minimal creatures mutated M times (default 20)
//                                             without selection, those with a joint
//   calibrate [OPTIONS] --from POP.json       a run's population (final_population.json), summarised
//   calibrate [OPTIONS] --random N|--mutants N|--from POP.json --reference K
//                                             the integration's error: each creature at one ODE
//                                             step per step against K shorter ones (first drag
//                                             and torque of the lists), no watchdog
//   calibrate [OPTIONS] --at DRAG TORQUE GENOME.json...
//                                             one point, with peak speeds and the widest joint gap
//
// OPTIONS: --seconds S, --drags a,b,..., --torques a,b,..., --threads T, --seed S (of the random
// creatures; with --at, the evaluation's physics seed, 1 by default), --individual-seed S (with
// --at: the physics seed a run gives the first environment's task of an individual whose
// recorded `seed` is S, so that one ODE step per step reproduces the run), --neurons K (neurons per random network, Table A.3's 0 by default; with K > 0 they
// are drawn from all three transfer functions), --count N (of --from), and --set FIELD=VALUE for
// density, joint_limit, max_angular_speed, max_linear_speed, max_separation, effector_window,
// substeps,
// cfm, erp, solver_iterations, steps_per_second.
//
// A summary cell is "valid creatures / share that moved >= 1 m / median / 90th percentile / best /
// share stopped by the watchdog / share whose joints a varying signal drives / their median",
// distances in metres over the test.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <cstdlib>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/population_file.h"
#include "common/concurrency/thread_pool.h"
#include "common/genome/genome_io.h"
#include "common/phenotype/phenotype.h"
#include "common/phenotype/validity.h"
#include "common/random/seed.h"
#include "server/neat/creature_operators.h"
#include "worker/sim/evaluation.h"

namespace {

// The largest part speed, spin and joint gap seen during a run.
class Peaks : public ero::StepObserver {
 public:
  void OnStep(const ero::Simulation& sim) override {
    for (int p = 0; p < sim.part_count(); ++p) {
      speed = std::max(speed, sim.linear_velocity(p).norm());
      spin = std::max(spin, sim.angular_velocity(p).norm());
    }
    gap = std::max(gap, sim.max_joint_gap());
  }
  double speed = 0.0;
  double spin = 0.0;
  double gap = 0.0;
};

// Whether any joint is driven by a varying signal: the largest standard deviation over the run
// of a joint's applied torque, relative to the torque at effector value 1.
class Drive : public ero::StepObserver {
 public:
  void OnStep(const ero::Simulation& sim) override {
    if (sum.empty()) {
      sum.assign(static_cast<std::size_t>(sim.part_count()) * 3, 0.0);
      sum2 = sum;
    }
    for (int p = 1; p < sim.part_count(); ++p) {
      const double scale = 1.0 / std::max(1e-12, sim.torque_scale(p));
      for (int d = 0; d < 3; ++d) {
        const double t = sim.joint_torque(p, d) * scale;
        sum[static_cast<std::size_t>(3 * p + d)] += t;
        sum2[static_cast<std::size_t>(3 * p + d)] += t * t;
      }
    }
    ++steps;
  }
  double Variation() const {
    double best = 0.0;
    for (std::size_t i = 0; i < sum.size(); ++i) {
      const double mean = sum[i] / steps;
      best = std::max(best, std::sqrt(std::max(0.0, sum2[i] / steps - mean * mean)));
    }
    return best;
  }
  std::vector<double> sum, sum2;
  double steps = 0.0;
};

// The distance moved, whether or not the watchdog stopped the run.
double Moved(const ero::EvaluationResult& r) { return (r.final_centre - r.start_centre).norm(); }

// "12.34" for a finished run, else the first letters of the stop reason.
std::string Cell(const ero::EvaluationResult& r) {
  char text[32];
  if (r.stop_reason == ero::StopReason::kFinished) {
    std::snprintf(text, sizeof(text), "%7.2f", Moved(r));
  } else {
    std::snprintf(text, sizeof(text), "%7s",
                  std::string(ero::StopReasonName(r.stop_reason)).substr(0, 7).c_str());
  }
  return text;
}

// One creature's run in a summary: its result and how much its joints were driven.
struct Run {
  ero::EvaluationResult result;
  double drive = 0.0;
};

// Over the valid creatures: how many, the share that moved >= 1 m, median, 90th percentile and
// best distance (a watchdog stop counts 0), the share stopped, the share whose joints a varying
// signal drives (torque standard deviation above 5 % of its scale) and their median distance.
std::string Summary(const std::vector<Run>& runs) {
  std::vector<double> moved;
  std::vector<double> driven;
  int stopped = 0;
  for (const Run& run : runs) {
    const ero::EvaluationResult& r = run.result;
    if (r.stop_reason == ero::StopReason::kInvalid) continue;
    const bool finished = r.stop_reason == ero::StopReason::kFinished;
    if (!finished) ++stopped;
    moved.push_back(finished ? Moved(r) : 0.0);
    if (run.drive > 0.05) driven.push_back(moved.back());
  }
  if (moved.empty()) return "no valid creature";
  std::sort(moved.begin(), moved.end());
  std::sort(driven.begin(), driven.end());
  const auto at = [](const std::vector<double>& v, double q) {
    return v.empty() ? 0.0 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  const double n = static_cast<double>(moved.size());
  const auto far = std::count_if(moved.begin(), moved.end(), [](double d) { return d >= 1.0; });
  char text[128];
  std::snprintf(text, sizeof(text), "%3zu %3.0f%% %5.2f %5.2f %6.2f %3.0f%% %3.0f%% %5.2f",
                moved.size(), 100.0 * static_cast<double>(far) / n, at(moved, 0.5),
                at(moved, 0.9), moved.back(), 100.0 * stopped / n,
                100.0 * static_cast<double>(driven.size()) / n, at(driven, 0.5));
  return text;
}

// The integration's error (--reference K): every creature without a watchdog, at one ODE step
// per step and at K shorter ones with the controller held over them; the runs are binned by the
// largest rotation a part made in one step of the first, and by its widest joint gap. A bin shows
// how many runs fell in it, the median relative difference of the distance moved,
// |d1 - dK| / (dK + 0.1 m), the share of runs that differ by more than 20 %, and the median
// difference between K/2 and K steps (what the sensitivity of the motion alone gives).
int Reference(const std::vector<ero::Genome>& population, ero::EvaluationOptions options, int k,
              std::uint64_t seed, ero::ThreadPool& pool) {
  const double inf = std::numeric_limits<double>::infinity();
  options.watchdog.max_separation = inf;
  options.watchdog.max_linear_speed = inf;
  options.watchdog.max_angular_speed = inf;
  options.watchdog.max_reversals = 64;
  ero::EvaluationOptions fine = options;
  fine.physics.substeps = k;
  ero::EvaluationOptions half = options;
  half.physics.substeps = std::max(1, k / 2);
  struct Pair {
    double error = 0.0;
    double floor = 0.0;  // the same between K/2 and K steps: what chaos alone gives
    double spin = 0.0;  // rad per step
    double gap = 0.0;
    double speed = 0.0;
    bool valid = false;
  };
  std::vector<Pair> pairs(population.size());
  pool.ParallelFor(population.size(), [&](std::size_t i) {
    const ero::EvaluationSeed s(ero::DeriveSeed(seed, {i}));
    Peaks peaks;
    const ero::EvaluationResult coarse = ero::Evaluate(population[i], options, s, &peaks);
    if (coarse.stop_reason == ero::StopReason::kInvalid) return;
    const ero::EvaluationResult reference = ero::Evaluate(population[i], fine, s);
    const ero::EvaluationResult between = ero::Evaluate(population[i], half, s);
    const auto error = [&](const ero::EvaluationResult& r) {
      const bool both = r.stop_reason == ero::StopReason::kFinished &&
                        reference.stop_reason == ero::StopReason::kFinished;
      return both ? std::abs(Moved(r) - Moved(reference)) / (Moved(reference) + 0.1) : inf;
    };
    pairs[i] = {error(coarse), error(between), peaks.spin / options.physics.steps_per_second,
                peaks.gap, peaks.speed, true};
  });
  auto table = [&](const char* what, const std::vector<double>& edges, auto value) {
    std::printf("%-24s %6s %14s %12s %16s\n", what, "runs", "median error", "error > 20%",
                "K/2 against K");
    for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
      std::vector<double> errors, floors;
      for (const Pair& p : pairs) {
        if (p.valid && value(p) >= edges[b] && value(p) < edges[b + 1]) {
          errors.push_back(p.error);
          floors.push_back(p.floor);
        }
      }
      if (errors.empty()) continue;
      std::sort(errors.begin(), errors.end());
      std::sort(floors.begin(), floors.end());
      const auto bad = std::count_if(errors.begin(), errors.end(), [](double e) { return e > 0.2; });
      std::printf("[%6.3g, %6.3g) %10zu %13.1f%% %11.0f%% %15.1f%%\n", edges[b], edges[b + 1],
                  errors.size(), 100.0 * errors[errors.size() / 2],
                  100.0 * static_cast<double>(bad) / static_cast<double>(errors.size()),
                  100.0 * floors[floors.size() / 2]);
    }
  };
  std::printf("%zu creatures, %g s, drag %g, torque %g: 1 ODE step per step against %d\n",
              population.size(), options.seconds, options.physics.drag,
              options.physics.torque_per_mass, k);
  table("largest rotation, rad/step", {0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5, 2.0, 4.0, inf},
        [](const Pair& p) { return p.spin; });
  table("widest joint gap, m", {0, 0.002, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.5, 1.0, inf},
        [](const Pair& p) { return p.gap; });
  table("fastest part, m/s", {0, 1, 2, 5, 10, 20, 50, inf}, [](const Pair& p) { return p.speed; });
  return 0;
}

std::vector<double> ParseList(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atof(item.c_str()));
  return out;
}

bool SetField(ero::EvaluationOptions& o, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) return false;
  const std::string name = assignment.substr(0, eq);
  const double value = std::atof(assignment.c_str() + eq + 1);
  if (name == "density") o.physics.density = value;
  else if (name == "joint_limit") o.physics.joint_limit = value;
  else if (name == "effector_window") o.physics.effector_window = static_cast<int>(value);
  else if (name == "cfm") o.physics.cfm = value;
  else if (name == "erp") o.physics.erp = value;
  else if (name == "solver_iterations") o.physics.solver_iterations = static_cast<int>(value);
  else if (name == "substeps") o.physics.substeps = static_cast<int>(value);
  else if (name == "torque_per_mass") o.physics.torque_per_mass = value;
  else if (name == "steps_per_second") o.physics.steps_per_second = static_cast<int>(value);
  else if (name == "max_angular_speed") o.watchdog.max_angular_speed = value;
  else if (name == "max_linear_speed") o.watchdog.max_linear_speed = value;
  else if (name == "max_separation") o.watchdog.max_separation = value;
  else return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  ero::EvaluationOptions base;
  std::vector<std::string> files;
  std::vector<double> drags = {0.25, 0.5, 1.0, 2.0};
  std::vector<double> torques = {4.0, 8.0, 16.0, 32.0, 64.0};
  double at_drag = -1.0;
  double at_torque = -1.0;
  int random_count = 0;
  int mutants = 0;
  int reference = 0;
  int mutations = 20;
  int neurons = 0;
  std::uint64_t seed = 1;
  std::string from;
  int count = 300;
  int threads = ero::ThreadPool::HardwareThreads();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--seconds" && has_value) {
      base.seconds = std::atof(argv[++i]);
    } else if (a == "--drags" && has_value) {
      drags = ParseList(argv[++i]);
    } else if (a == "--torques" && has_value) {
      torques = ParseList(argv[++i]);
    } else if (a == "--set" && has_value) {
      if (!SetField(base, argv[++i])) {
        std::fprintf(stderr, "calibrate: unknown --set %s\n", argv[i]);
        return 1;
      }
    } else if (a == "--at" && i + 2 < argc) {
      at_drag = std::atof(argv[++i]);
      at_torque = std::atof(argv[++i]);
    } else if (a == "--random" && has_value) {
      random_count = std::atoi(argv[++i]);
    } else if (a == "--mutants" && has_value) {
      mutants = std::atoi(argv[++i]);
    } else if (a == "--reference" && has_value) {
      reference = std::atoi(argv[++i]);
    } else if (a == "--mutations" && has_value) {
      mutations = std::atoi(argv[++i]);
    } else if (a == "--neurons" && has_value) {
      neurons = std::atoi(argv[++i]);
    } else if (a == "--seed" && has_value) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--individual-seed" && has_value) {  // as a run splits it (TaskSeed)
      seed = ero::DeriveSeed(std::strtoull(argv[++i], nullptr, 10), {0});
    } else if (a == "--from" && has_value) {
      from = argv[++i];
    } else if (a == "--count" && has_value) {
      count = std::atoi(argv[++i]);
    } else if (a == "--threads" && has_value) {
      threads = std::max(1, std::atoi(argv[++i]));
    } else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "calibrate: unknown flag %s\n", a.c_str());
      return 1;
    } else {
      files.push_back(a);
    }
  }
  ero::ThreadPool pool(threads);
  auto options_at = [&](double drag, double torque) {
    ero::EvaluationOptions options = base;
    options.physics.drag = drag;
    options.physics.torque_per_mass = torque;
    return options;
  };

  // A population: random creatures or a run's, summarised per cell.
  std::vector<ero::Genome> population;
  if (random_count > 0) {
    ero::NeatParameters params;
    params.network.neuron_count = neurons;
    if (neurons > 0) params.network.functions = params.network_mutation.functions;
    ero::MarkingCounters markings;
    ero::Random rng(seed);
    // As evolution makes them (2.2.5): an invalid creature is made again, up to 10 times.
    for (int i = 0; i < random_count; ++i) {
      ero::Genome genome = ero::RandomCreature(params, markings, rng);
      for (int attempt = 1; attempt < params.validity_attempts; ++attempt) {
        if (ero::TestValidity(genome, base.validity).valid) break;
        genome = ero::RandomCreature(params, markings, rng);
      }
      population.push_back(std::move(genome));
    }
  } else if (mutants > 0) {
    // A random search's lineages without selection: a minimal creature mutated `mutations`
    // times, each mutant tried up to 10 times for validity; only those with a joint are kept.
    ero::NeatParameters params;
    ero::Random rng(seed);
    while (static_cast<int>(population.size()) < mutants) {
      ero::MarkingCounters markings;
      ero::Genome genome = ero::MinimalCreature(markings);
      for (int m = 0; m < mutations; ++m) {
        ero::Genome next = genome;
        for (int attempt = 0; attempt < params.validity_attempts; ++attempt) {
          next = genome;
          ero::MutateCreature(next, params, markings, rng);
          if (ero::TestValidity(next, base.validity).valid) break;
        }
        genome = std::move(next);
      }
      if (ero::BuildPhenotype(genome, base.validity.max_parts).parts.size() > 1) {
        population.push_back(std::move(genome));
      }
    }
  } else if (!from.empty()) {
    population = ero::bench::LoadPopulationGenomes(from, static_cast<std::size_t>(std::max(0, count)));
    if (population.empty()) {
      std::fprintf(stderr, "calibrate: no genomes in %s\n", from.c_str());
      return 1;
    }
  }
  if (!population.empty() && reference > 1) {
    return Reference(population, options_at(drags.front(), torques.front()), reference, seed, pool);
  }
  if (!population.empty()) {
    std::printf("%zu creatures, %g s; cell: valid, moved >= 1 m, median, 90th pct, best (m), "
                "stopped, driven, median of the driven (m)\n", population.size(), base.seconds);
    std::printf("%6s", "drag");
    for (double t : torques) std::printf(" | torque %-33g", t);
    std::printf("\n");
    for (double d : drags) {
      std::printf("%6.3g", d);
      for (double t : torques) {
        const ero::EvaluationOptions options = options_at(d, t);
        std::vector<Run> results(population.size());
        pool.ParallelFor(population.size(), [&](std::size_t i) {
          Drive drive;
          results[i].result = ero::Evaluate(population[i], options,
                                            ero::EvaluationSeed(ero::DeriveSeed(seed, {i})), &drive);
          results[i].drive = drive.Variation();
        });
        std::printf(" | %s", Summary(results).c_str());
        std::fflush(stdout);
      }
      std::printf("\n");
    }
    return 0;
  }

  for (const std::string& file : files) {
    const auto genome = ero::LoadGenomeFile(file);
    if (!genome.ok()) {
      std::fprintf(stderr, "%s\n", genome.status().ToString().c_str());
      return 1;
    }
    if (at_drag > 0.0) {
      Peaks peaks;
      const ero::EvaluationResult r = ero::Evaluate(*genome, options_at(at_drag, at_torque), seed, &peaks);
      std::printf("%s: %.3f m, %s %s; peak part speed %.2f m/s, spin %.2f rad/s, gap %.3f m\n",
                  file.c_str(), Moved(r), std::string(ero::StopReasonName(r.stop_reason)).c_str(),
                  r.stop_detail.c_str(), peaks.speed, peaks.spin, peaks.gap);
      continue;
    }
    std::printf("%s: distance in %g s (m); rows: drag, columns: torque per mass\n", file.c_str(),
                base.seconds);
    std::printf("%7s", "drag");
    for (double t : torques) std::printf(" %7g", t);
    std::printf("\n");
    for (double d : drags) {
      std::vector<ero::EvaluationResult> row(torques.size());
      pool.ParallelFor(torques.size(), [&](std::size_t i) {
        row[i] = ero::Evaluate(*genome, options_at(d, torques[i]), 1);
      });
      std::printf("%7.3g", d);
      for (const ero::EvaluationResult& r : row) std::printf(" %s", Cell(r).c_str());
      std::printf("\n");
    }
  }
  return 0;
}

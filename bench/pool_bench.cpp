// Several projects on one pool of workers, modelled (issue 16, goal 3: a pool larger than a
// generation kept busy by several projects, as `ero experiment` submits one per seed).
//
// Each --generation file is one project's generation as efficiency_bench modelled it
// (--save-generation: the offspring of a real final population, each task's measured seconds,
// queued as its child is made, in the server's order). K projects (--projects) share W
// one-thread workers (--workers) for --generations generations each, project i repeating
// file i mod N's generation, under the server's rules now (PoolMakespan, lease_model.h: each
// task from the project with the fewest in flight; prefetch 2 with its taper, ready places from
// the back, hand-overs, idle threads first; leases of --latency-ms). Each K is run N times, the
// files taken from each one in turn first, and printed as the lowest and highest of those runs:
//
//   steady      the workers' useful time (runs whose results counted) / (W x the time until
//               the first project ends), while every project still has generations to give
//   whole run   the same until the last project ends (the slower projects' last generations
//               then run with fewer beside them)
//
//   pool_bench --generation F1[,F2,...] [--projects 1,2,4,8] [--generations 20]
//              [--workers 20,100,260] [--latency-ms 1]     (--generation may be repeated)
#include <algorithm>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_flags.h"
#include "bench/generation_file.h"
#include "bench/lease_model.h"

namespace {

using ero::bench::Policy;
using ero::bench::Project;

struct Args {
  std::vector<std::string> files;
  std::vector<int> projects = {1, 2, 4, 8};
  int generations = 20;
  std::vector<int> workers = {20, 100, 260};
  double latency = 0.001;
};

// One flag's value into `args`; false, having said why, for a bad one.
bool TakeFlag(const std::string& flag, const std::string& value, Args* args) {
  using ero::bench::CountsFlag;
  if (flag == "--generation") {
    std::stringstream list(value);
    for (std::string item; std::getline(list, item, ',');) {
      if (item.empty()) {
        std::fprintf(stderr, "--generation: an empty file name in '%s'\n", value.c_str());
        return false;
      }
      args->files.push_back(item);
    }
    return true;
  }
  if (flag == "--projects") return CountsFlag(flag, value, &args->projects);
  if (flag == "--workers") return CountsFlag(flag, value, &args->workers);
  if (flag == "--latency-ms") return ero::bench::LatencyFlag(value, &args->latency);
  if (flag == "--generations") {
    std::vector<int> one;
    if (!CountsFlag(flag, value, &one)) return false;
    if (one.size() != 1) {
      std::fprintf(stderr, "--generations: '%s' is not one count\n", value.c_str());
      return false;
    }
    args->generations = one.front();
    return true;
  }
  std::fprintf(stderr, "unknown flag '%s' (--generation, --projects, --generations, --workers, "
                       "--latency-ms)\n", flag.c_str());
  return false;
}

bool ParseArgs(int argc, char** argv, Args* args) {
  if (!ero::bench::ForEachFlag(argc, argv, [args](const std::string& flag,
                                                  const std::string& value) {
        return TakeFlag(flag, value, args);
      })) {
    return false;
  }
  if (args->files.empty()) {
    std::fprintf(stderr, "usage: pool_bench --generation F1[,F2,...] [--projects 1,2,4,8] "
                         "[--generations 20] [--workers 20,100,260] [--latency-ms 1]\n");
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!ParseArgs(argc, argv, &args)) return 1;
  std::vector<std::vector<ero::bench::QueuedTask>> generations;
  for (const std::string& file : args.files) {
    std::string error;
    auto tasks = ero::bench::ReadGeneration(file, &error);
    if (!tasks) {
      std::fprintf(stderr, "--generation %s: %s\n", file.c_str(), error.c_str());
      return 1;
    }
    double work = 0.0;
    for (const auto& t : *tasks) work += t.seconds;
    std::printf("%s: %zu tasks, %.1f ms of simulation\n", file.c_str(), tasks->size(),
                1000.0 * work);
    generations.push_back(std::move(*tasks));
  }
  // (Every generation's tasks are in the model at once: a bound on its memory.)
  std::size_t largest = 0;
  for (const auto& g : generations) largest = std::max(largest, g.size());
  const int most = *std::max_element(args.projects.begin(), args.projects.end());
  constexpr double kMostTasks = 2e7;
  if (static_cast<double>(most) * args.generations * static_cast<double>(largest) > kMostTasks) {
    std::fprintf(stderr, "--projects %d x --generations %d x %zu tasks: more than %.0f tasks to "
                         "model\n", most, args.generations, largest, kMostTasks);
    return 1;
  }
  Policy now{.prefetch = 2, .ready_from_back = true};  // the server now
  now.taper = now.hand_over = now.idle_first = true;
  std::printf("%d generations a project, round trip %.1f ms; efficiency = time simulating / "
              "(workers x time), lowest and highest of %zu runs\n",
              args.generations, 1000.0 * args.latency, generations.size());
  std::printf("%8s %9s %17s %17s\n", "workers", "projects", "steady", "whole run");
  const std::size_t n = generations.size();
  for (int w : args.workers) {
    for (int k : args.projects) {
      double steady[2] = {100.0, 0.0}, whole[2] = {100.0, 0.0};
      for (std::size_t first = 0; first < n; ++first) {
        std::vector<Project> projects;
        double work = 0.0;
        for (int i = 0; i < k; ++i) {
          const auto& g = generations[(first + static_cast<std::size_t>(i)) % n];
          projects.push_back(Project{g, args.generations});
          for (const auto& t : g) work += t.seconds * args.generations;
        }
        ero::bench::Pool pool;
        const double end = ero::bench::PoolMakespan(projects, w, args.latency, now, nullptr, &pool);
        const double s = 100.0 * pool.work_before / (w * pool.first_ended);
        const double e = 100.0 * work / (w * end);
        steady[0] = std::min(steady[0], s);
        steady[1] = std::max(steady[1], s);
        whole[0] = std::min(whole[0], e);
        whole[1] = std::max(whole[1], e);
      }
      std::printf("%8d %9d %7.1f–%5.1f %% %7.1f–%5.1f %%\n", w, k, steady[0], steady[1], whole[0],
                  whole[1]);
    }
  }
  return 0;
}

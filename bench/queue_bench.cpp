// What queuing a streamed generation costs the scheduler (under its lock): each child's task is
// added to the project's queue by its predicted cost (TaskTable::Add), here N tasks of 1–9 parts
// in random order, the way a reproduction makes them. "bisected" is the queue as it is in a
// streamed generation (in order of cost); "after requeues" the same adds after two tasks were
// requeued out of their place, one at the front (a lost lease's) and one at the back (a refused
// result's), so that the adds go behind the second. Before, the first such requeue made Add walk
// the queue from the back, as it always had before bisection, until the queue emptied; now each
// begins a run of its own, and Add bisects the run it lands in.
//
//   queue_bench [--population 300,10000,100000]
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "server/scheduler/task_table.h"

namespace {

// Milliseconds to add n tasks; `requeued`: first two tasks requeued out of order, at the front
// and at the back.
double AddAll(int n, bool requeued) {
  ero::TaskTable table;
  std::uint64_t next = 1;
  if (requeued) {
    const int high = table.Add(ero::Task{}, next, 1000.0);
    const int low = table.Add(ero::Task{}, next, 0.0);
    table.Lease(1, 1, 0.0);
    table.Requeue(low, /*front=*/true);  // cost 0 before cost 1000: out of order
    table.Lease(1, 1, 0.0);
    table.Requeue(high, /*front=*/false);  // cost 1000 after cost 0: out of order again
    if (table.runs() != 2) std::exit(2);  // (never: two runs, [0] and [1000])
  }
  std::mt19937 random(5);
  std::vector<double> costs(static_cast<std::size_t>(n));
  for (double& c : costs) c = static_cast<double>(1 + random() % 9);
  const auto start = std::chrono::steady_clock::now();
  for (double c : costs) table.Add(ero::Task{}, next, c);
  const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - start;
  return took.count();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{300, 10000, 100000};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) != "--population") {
      std::fprintf(stderr, "usage: queue_bench [--population 300,10000,...]\n");
      return 2;
    }
    sizes.clear();
    std::stringstream list(argv[i + 1]);
    for (std::string item; std::getline(list, item, ',');) sizes.push_back(std::stoi(item));
  }
  std::printf("tasks queued by cost, one generation (ms; the better of 3)\n");
  std::printf("%10s %12s %16s\n", "tasks", "bisected", "after requeues");
  for (int n : sizes) {
    double best[2] = {1e300, 1e300};
    for (int k = 0; k < 3; ++k) {
      for (int requeued = 0; requeued < 2; ++requeued) {
        const double ms = AddAll(n, requeued == 1);
        if (ms < best[requeued]) best[requeued] = ms;
      }
    }
    std::printf("%10d %12.2f %16.2f\n", n, best[0], best[1]);
  }
}

#include "server/scheduler/task_order.h"

#include <algorithm>
#include <numeric>

#include "common/phenotype/phenotype.h"

namespace ero {

double PredictedCost(const Genome& genome, int max_parts) {
  return static_cast<double>(PartCount(genome, max_parts));
}

double PredictedCost(const Individual& individual, int max_parts) {
  return individual.parts >= 0 ? static_cast<double>(individual.parts)
                               : PredictedCost(individual.genome, max_parts);
}

std::vector<int> LongestFirst(const std::vector<double>& costs) {
  std::vector<int> order(costs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return costs[static_cast<std::size_t>(a)] > costs[static_cast<std::size_t>(b)];
  });
  return order;
}

}  // namespace ero

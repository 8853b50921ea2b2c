#include "worker/sim/integration_check.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "common/random/seed.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

constexpr std::uint64_t kCheckStream = 0xc4ec;

}  // namespace

const IntegrationRow* IntegrationCheck::Row(int substeps) const {
  for (const IntegrationRow& row : rows) {
    if (row.substeps == substeps) return &row;
  }
  return nullptr;
}

EvaluationSeed CheckSeed(const EvaluationSeed& seed, int i) {
  if (i == 0) return seed;
  return EvaluationSeed(DeriveSeed(seed.physics, {kCheckStream, static_cast<std::uint64_t>(i)}),
                        seed.learning);
}

IntegrationCheck CheckIntegration(const Genome& genome, const EvaluationPlan& plan,
                                  const std::vector<EvaluationSeed>& own,
                                  const IntegrationCheckOptions& options, const CheckJobs& run_all) {
  const std::size_t environments = plan.environments.size();
  assert(own.size() == environments);
  const int planned = plan.base.physics.substeps;
  std::vector<int> substeps = options.substeps;
  if (std::find(substeps.begin(), substeps.end(), planned) == substeps.end()) {
    substeps.insert(substeps.begin(), planned);
  }
  const auto seeds = static_cast<std::size_t>(std::max(1, options.seeds));
  // results[row][seed][environment]
  std::vector<std::vector<std::vector<double>>> results(
      substeps.size(), std::vector<std::vector<double>>(seeds, std::vector<double>(environments)));
  std::vector<std::function<void()>> jobs;
  for (std::size_t r = 0; r < substeps.size(); ++r) {
    for (std::size_t s = 0; s < seeds; ++s) {
      for (std::size_t e = 0; e < environments; ++e) {
        jobs.push_back([&, r, s, e] {
          EvaluationOptions o = plan.For(e);
          o.physics.substeps = substeps[r];
          results[r][s][e] = Evaluate(genome, o, CheckSeed(own[e], static_cast<int>(s))).fitness;
        });
      }
    }
  }
  run_all(jobs);

  IntegrationCheck check;
  for (std::size_t r = 0; r < substeps.size(); ++r) {
    IntegrationRow row;
    row.substeps = substeps[r];
    for (std::size_t s = 0; s < seeds; ++s) {
      row.fitness.push_back(*std::min_element(results[r][s].begin(), results[r][s].end()));
    }
    double sum = 0.0, squares = 0.0;
    for (double f : row.fitness) sum += f;
    row.mean = sum / static_cast<double>(seeds);
    for (double f : row.fitness) squares += (f - row.mean) * (f - row.mean);
    const double sd = seeds > 1 ? std::sqrt(squares / static_cast<double>(seeds - 1)) : 0.0;
    row.cv = row.mean > 0.0 ? sd / row.mean : 0.0;
    if (row.substeps == planned) check.fitness = row.fitness.front();
    check.rows.push_back(std::move(row));
  }
  for (IntegrationRow& row : check.rows) {
    row.kept = check.fitness > 0.0 ? row.fitness.front() / check.fitness
                                   : (row.fitness.front() > 0.0
                                          ? std::numeric_limits<double>::infinity()
                                          : 1.0);
  }
  return check;
}

}  // namespace ero

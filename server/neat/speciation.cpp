#include "server/neat/speciation.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "server/neat/compatibility.h"

namespace ero {

std::vector<int> AssignSpecies(std::span<const Genome* const> genomes, std::vector<Species>& species,
                               double threshold, const DistanceParameters& distance,
                               const GenomeLimits& limits, int& next_species_id) {
  for (Species& s : species) s.members.clear();
  // Every genome and representative is reduced to its signature once.
  std::vector<CreatureSignature> representatives;
  for (const Species& s : species) representatives.emplace_back(s.representative);
  std::vector<int> assignment(genomes.size(), -1);
  for (std::size_t i = 0; i < genomes.size(); ++i) {
    const CreatureSignature signature(*genomes[i]);
    for (std::size_t j = 0; j < species.size(); ++j) {
      if (CreatureDistance(signature, representatives[j], distance, limits) < threshold) {
        assignment[i] = static_cast<int>(j);
        break;
      }
    }
    if (assignment[i] < 0) {
      Species founded;
      founded.id = next_species_id++;
      founded.representative = *genomes[i];
      species.push_back(std::move(founded));
      representatives.push_back(signature);
      assignment[i] = static_cast<int>(species.size()) - 1;
    }
    species[assignment[i]].members.push_back(static_cast<int>(i));
  }
  return assignment;
}

double AdjustThreshold(double threshold, int species_count, const SpeciationParameters& params) {
  if (!params.dynamic_threshold) return threshold;
  if (species_count > params.desired_species) threshold /= params.threshold_factor;
  if (species_count < params.desired_species) threshold *= params.threshold_factor;
  return std::min(threshold, 1.0);
}

bool Stagnant(const Species& species, int index, const SpeciationParameters& params,
              int protected_species) {
  return species.stagnation >= params.max_stagnation && index != protected_species;
}

std::vector<double> SpeciesFitness(const std::vector<Species>& species,
                                   std::span<const double> scores,
                                   const SpeciationParameters& params, int protected_species) {
  std::vector<double> fitness(species.size(), 0.0);
  for (std::size_t j = 0; j < species.size(); ++j) {
    const Species& s = species[j];
    if (s.members.empty()) continue;
    // Eq. 2.6: the sum of shared fitnesses f_ij / N_j is the members' mean.
    double sum = 0.0;
    for (int i : s.members) sum += scores[i];
    fitness[j] = sum / static_cast<double>(s.members.size());
    // Eq. 2.8: young species are helped.
    if (s.age < params.youth_age) fitness[j] *= params.youth_bonus;
    // 2.4.2: a species whose best has not improved for too long is discarded.
    if (Stagnant(s, static_cast<int>(j), params, protected_species)) fitness[j] = 0.0;
  }
  return fitness;
}

std::vector<int> AllocateOffspring(std::span<const double> fitness, std::span<const int> sizes,
                                   int total) {
  const std::size_t n = fitness.size();
  std::vector<int> slots(n, 0);
  if (n == 0 || total <= 0) return slots;
  std::vector<double> weight(fitness.begin(), fitness.end());
  double sum = std::accumulate(weight.begin(), weight.end(), 0.0);
  if (!(sum > 0.0)) {
    for (std::size_t j = 0; j < n; ++j) weight[j] = sizes[j];
    sum = std::accumulate(weight.begin(), weight.end(), 0.0);
    if (!(sum > 0.0)) {
      std::fill(weight.begin(), weight.end(), 1.0);
      sum = static_cast<double>(n);
    }
  }
  // Eq. 2.7, then the largest remainders take the slots rounding down left over.
  std::vector<double> remainder(n);
  int given = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const double exact = total * weight[j] / sum;
    slots[j] = static_cast<int>(std::floor(exact));
    remainder[j] = exact - slots[j];
    given += slots[j];
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return remainder[a] > remainder[b]; });
  for (std::size_t k = 0; given < total; k = (k + 1) % n) {
    if (weight[order[k]] > 0.0) {
      ++slots[order[k]];
      ++given;
    }
  }
  return slots;
}

}  // namespace ero

// Speciation with explicit fitness sharing (thesis 2.4.2, Algorithm 2.4.1, Eqs. 2.5-2.8).
// Pure functions over genomes and scores.
#pragma once

#include <span>
#include <vector>

#include "common/genome/genome.h"
#include "server/neat/parameters.h"

namespace ero {

struct Species {
  int id = 0;
  int age = 0;                  // generations it has existed
  double best_score = -1.0;     // the best score any member ever had
  int stagnation = 0;           // generations since best_score last rose
  Genome representative;        // a member of the previous generation (2.4.2)
  std::vector<int> members;     // indices into the current population
};

// 2.4.2: puts each genome, in order, into the first species whose representative is closer than
// `threshold`, founding a new species (with the genome as its representative) when none is.
// Returns each genome's species index into `species`; species with no members are kept (the
// caller drops them).
std::vector<int> AssignSpecies(std::span<const Genome* const> genomes, std::vector<Species>& species,
                               double threshold, const DistanceParameters& distance,
                               const GenomeLimits& limits, int& next_species_id);

// 2.4.2: the dynamic threshold, divided by `threshold_factor` (raised) when there are more
// species than desired, multiplied (lowered) when fewer; never above 1.
double AdjustThreshold(double threshold, int species_count, const SpeciationParameters& params);

// 2.4.2: whether species `index` is discarded: its best score has not risen for
// `max_stagnation` generations, and it is not `protected_species` (the superchampion's).
bool Stagnant(const Species& species, int index, const SpeciationParameters& params,
              int protected_species);

// Eqs. 2.5-2.8: the fitness F_j of each species: the mean score of its members, times c_youth
// while it is young, and zero when it is discarded (Stagnant).
std::vector<double> SpeciesFitness(const std::vector<Species>& species,
                                   std::span<const double> scores,
                                   const SpeciationParameters& params, int protected_species);

// Eq. 2.7: `total` slots divided proportionally to `fitness`, rounded by largest remainder so
// they sum to `total` (ties to the earlier species); all zero shares the slots by `sizes`
// (a discarded species passes size 0). Fitness must be finite and >= 0.
std::vector<int> AllocateOffspring(std::span<const double> fitness, std::span<const int> sizes,
                                   int total);

}  // namespace ero

// The evolutionary algorithm of a project, one generation at a time (thesis Algorithm 2.4.1):
// HierarchicalNEAT, and in the same framework the standard genetic algorithm of Sims (2.4.1)
// and random search (4.2). Pure: no I/O, no clocks; every random number comes from streams
// derived from the project seed and the generation, so a seed gives one run. (While a
// generation is made, the genome rules of its children are checked on a thread of their own,
// server/neat/brood.h; nothing made depends on it.)
//
// Not thread-safe; one Evolution per project, driven by one thread.
#pragma once

#include <cassert>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "common/genome/genome.h"
#include "common/phenotype/validity.h"
#include "common/random/random.h"
#include "server/neat/markings.h"
#include "server/neat/parameters.h"
#include "server/neat/speciation.h"

namespace ero {

class Brood;

enum class Algorithm {
  kHierarchicalNeat,  // 2.4: speciation, fitness sharing, marking-based recombination
  kStandardGa,        // 2.4.1: one population, Sims's survivors, crossover and grafting
  kRandomSearch,      // 4.2: HierarchicalNEAT with selection regardless of fitness
};

enum class InitialPopulation {
  kMinimal,  // 2.4.2, 4.2.3: identical single boxes with no neurons (incremental growth)
  kRandom,   // Algorithm A.1.1 creatures, every one numbered from the same markings
};

struct EvolutionConfig {
  Algorithm algorithm = Algorithm::kHierarchicalNeat;
  InitialPopulation initial = InitialPopulation::kMinimal;  // 2.4.2, 4.2.3
  int population_size = 300;  // 4.2.3
  NeatParameters neat;
  ValidityOptions validity;   // 2.2.5: what every new genotype must pass
};

// How an individual came to be.
enum class Origin { kInitial, kElite, kMutation, kRecombination, kCrossover, kGrafting };
std::string_view OriginName(Origin origin);

struct Individual {
  std::uint64_t id = 0;          // unique within the project, from 1
  std::uint64_t parents[2] = {0, 0};  // ids; 0 for none
  Origin origin = Origin::kInitial;
  bool valid = true;             // passed the validity test (else the last of its attempts)
  int species = -1;              // species id
  // Its phenotype's parts as its validity test counted them (PartCount); -1 when not known (an
  // individual taken from a checkpoint, which does not keep it).
  int parts = -1;
  Genome genome;
};

// An individual of the generation being made, final, with its index in it (Reproduce's
// `ready`): called on another thread than Reproduce's, in order, before Reproduce returns.
using IndividualReady = std::function<void(std::size_t index, const Individual& individual)>;

// One species at the end of a generation: what the results folder records.
struct SpeciesReport {
  int id = 0;
  int size = 0;
  int age = 0;
  int stagnation = 0;
  double fitness = 0.0;  // F_j used for allocation (Eqs. 2.6-2.8)
  int offspring = 0;     // slots in the next generation, its champion included
};

// Everything an Evolution holds between two generations besides its config and seed: what a
// checkpoint keeps (docs/reliability.md). Random streams need no place here: each generation
// derives its own from the seed and the generation number.
struct EvolutionState {
  int generation = 0;
  std::uint64_t next_id = 1;
  int next_species_id = 1;
  double threshold = 0.0;
  double split_threshold = 0.0;
  MarkingCounters markings;
  std::vector<Individual> population;
  std::vector<Species> species;
};

class Evolution {
 public:
  // Creates and speciates generation 0.
  Evolution(EvolutionConfig config, std::uint64_t seed);
  // Starts from the given genomes instead (any number; the population size stays the
  // config's from the next generation on); the marking counters continue after theirs.
  Evolution(EvolutionConfig config, std::uint64_t seed, std::vector<Genome> genomes);
  // Continues from the State() of an Evolution with the same config and seed: what follows is
  // what would have followed in the original.
  Evolution(EvolutionConfig config, std::uint64_t seed, EvolutionState state);

  // Everything that changes from one generation to the next (the evolution's only state).
  const EvolutionState& State() const {
    assert(!speciation_pending_);
    return state_;
  }

  int generation() const { return state_.generation; }
  const std::vector<Individual>& population() const { return state_.population; }
  const std::vector<Species>& species() const { return state_.species; }
  // The compatibility threshold the current population was split into species with, and the
  // one the next population will be split with (after the dynamic adjustment, 2.4.2).
  double split_threshold() const { return state_.split_threshold; }
  double threshold() const { return state_.threshold; }
  const MarkingCounters& markings() const { return state_.markings; }
  const EvolutionConfig& config() const { return config_; }

  // Replaces the current generation by the next one, selecting on `scores` (one per
  // individual, >= 0: the fitness, or novelty in novelty search; random search ignores them).
  // Returns the species as they stood, with their allocation; `replaced`, when given, receives
  // the generation replaced, as it stood (instead of a copy taken before).
  std::vector<SpeciesReport> Advance(std::span<const double> scores,
                                     std::vector<Individual>* replaced = nullptr);
  // Advance in two halves, for a server whose workers evaluate the next generation while it
  // is split into species (only the generation after reads its species): Reproduce makes it
  // and leaves its speciation pending, Speciate does that. Reproduce then Speciate is Advance;
  // State() and Advance need no speciation pending (Reproduce does a pending one first).
  // `ready`, when given, is called with each individual of the next generation as soon as it
  // is final, while the rest are made (a server queues its tasks then).
  std::vector<SpeciesReport> Reproduce(std::span<const double> scores,
                                       std::vector<Individual>* replaced = nullptr,
                                       IndividualReady ready = {});
  void Speciate();  // (nothing when none is pending)
  bool speciation_pending() const { return speciation_pending_; }

 private:
  void SpeciateCurrent();
  // The next generation, made from the current one into `next` (empty); the species updated.
  std::vector<SpeciesReport> AdvanceNeat(std::span<const double> scores, Random& rng, Brood& next);
  std::vector<SpeciesReport> AdvanceGa(std::span<const double> scores, Random& rng, Brood& next);
  // Makes a new genotype by `make` until it passes the validity test or the attempts run out,
  // and adds it to `brood`.
  template <typename Make>
  void Offspring(Brood& brood, Make make);
  // The brood's individuals, which the genetic operators made by the genome rules.
  std::vector<Individual> Hatch(Brood& brood);

  EvolutionConfig config_;
  std::uint64_t seed_;
  EvolutionState state_;
  bool speciation_pending_ = false;
};

}  // namespace ero

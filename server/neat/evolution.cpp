#include "server/neat/evolution.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>

#include "common/genome/genome_validation.h"
#include "common/random/random.h"
#include "common/random/seed.h"
#include "server/neat/creature_operators.h"

namespace ero {
namespace {

// Stream purposes (DeriveSeed identities).
constexpr std::uint64_t kInitialStream = 0x1417;
constexpr std::uint64_t kReproductionStream = 0x5e9;

// Indices of `members` by descending score, ties by position.
std::vector<int> ByScore(std::vector<int> members, std::span<const double> scores) {
  std::stable_sort(members.begin(), members.end(),
                   [&](int a, int b) { return scores[a] > scores[b]; });
  return members;
}

// The best `fraction` of a ranked list, at least one.
std::span<const int> Elite(const std::vector<int>& ranked, double fraction) {
  const auto count = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(ranked.size()))));
  return std::span<const int>(ranked).first(std::min(count, ranked.size()));
}

}  // namespace

std::string_view OriginName(Origin origin) {
  switch (origin) {
    case Origin::kInitial:
      return "initial";
    case Origin::kElite:
      return "elite";
    case Origin::kMutation:
      return "mutation";
    case Origin::kRecombination:
      return "recombination";
    case Origin::kCrossover:
      return "crossover";
    case Origin::kGrafting:
      return "grafting";
  }
  return "?";
}

Evolution::Evolution(EvolutionConfig config, std::uint64_t seed)
    : config_(std::move(config)), seed_(seed), threshold_(config_.neat.speciation.initial_threshold) {
  Random rng(DeriveSeed(seed_, {kInitialStream}));
  // Every initial creature is numbered from the same markings, so that the structures random
  // generation builds in the same order correspond (docs/evolution.md).
  const MarkingCounters start = markings_;
  for (int i = 0; i < config_.population_size; ++i) {
    population_.push_back(Offspring([&] {
      MarkingCounters own = start;
      Individual individual;
      individual.genome = config_.initial == InitialPopulation::kMinimal
                              ? MinimalCreature(own)
                              : RandomCreature(config_.neat, own, rng);
      markings_.Merge(own);
      return individual;
    }));
  }
  SpeciateCurrent();
}

Evolution::Evolution(EvolutionConfig config, std::uint64_t seed, std::vector<Genome> genomes)
    : config_(std::move(config)), seed_(seed), threshold_(config_.neat.speciation.initial_threshold) {
  for (Genome& genome : genomes) {
    // The counters continue after every marking in use.
    for (const MorphNode& n : genome.nodes) {
      markings_.node = std::max(markings_.node, n.marking);
      for (const Neuron& neuron : n.network.neurons) {
        markings_.neuron = std::max(markings_.neuron, neuron.marking);
      }
    }
    for (const MorphConnection& c : genome.connections) {
      markings_.connection = std::max(markings_.connection, c.marking);
    }
    for (const Neuron& neuron : genome.brain.neurons) {
      markings_.neuron = std::max(markings_.neuron, neuron.marking);
    }
    Individual individual;
    individual.id = next_id_++;
    individual.valid = TestValidity(genome, config_.validity).valid;
    individual.genome = std::move(genome);
    population_.push_back(std::move(individual));
  }
  SpeciateCurrent();
}

Evolution::Evolution(EvolutionConfig config, std::uint64_t seed, EvolutionState state)
    : config_(std::move(config)),
      seed_(seed),
      generation_(state.generation),
      next_id_(state.next_id),
      next_species_id_(state.next_species_id),
      threshold_(state.threshold),
      split_threshold_(state.split_threshold),
      markings_(state.markings),
      population_(std::move(state.population)),
      species_(std::move(state.species)) {}

EvolutionState Evolution::State() const {
  return EvolutionState{generation_, next_id_,  next_species_id_, threshold_,
                        split_threshold_, markings_, population_, species_};
}

template <typename Make>
Individual Evolution::Offspring(Make make) {
  // 2.2.5: every new genotype is tested; an invalid one is replaced, up to the attempt limit,
  // after which the last is kept (and will score zero). A genome breaking the genome rules
  // would be an operator's bug: it never enters the population.
  Individual individual;
  const int attempts = std::max(1, config_.neat.validity_attempts);
  for (int attempt = 0; attempt < attempts; ++attempt) {
    individual = make();
    if (!ValidateGenome(individual.genome, config_.neat.limits).ok()) {
      assert(false && "genetic operators keep genomes valid");
      MarkingCounters scratch = markings_;
      individual.genome = MinimalCreature(scratch);
      individual.valid = false;
      continue;
    }
    individual.valid = TestValidity(individual.genome, config_.validity).valid;
    if (individual.valid) break;
  }
  individual.id = next_id_++;
  return individual;
}

void Evolution::SpeciateCurrent() {
  if (config_.algorithm == Algorithm::kStandardGa) {
    // One population, recorded as one species.
    if (species_.empty()) species_.push_back(Species{next_species_id_++, 0, -1.0, 0, {}, {}});
    species_[0].members.resize(population_.size());
    std::iota(species_[0].members.begin(), species_[0].members.end(), 0);
    for (Individual& individual : population_) individual.species = species_[0].id;
    return;
  }
  split_threshold_ = threshold_;
  std::vector<const Genome*> genomes;
  for (const Individual& individual : population_) genomes.push_back(&individual.genome);
  const std::vector<int> assignment =
      AssignSpecies(genomes, species_, threshold_, config_.neat.distance, config_.neat.limits,
                    next_species_id_);
  for (std::size_t i = 0; i < population_.size(); ++i) {
    population_[i].species = species_[assignment[i]].id;
  }
  // Extinct species go; indices into species_ change, so members are rebuilt after.
  std::erase_if(species_, [](const Species& s) { return s.members.empty(); });
  threshold_ = AdjustThreshold(threshold_, static_cast<int>(species_.size()),
                               config_.neat.speciation);
}

std::vector<SpeciesReport> Evolution::Advance(std::span<const double> scores) {
  Random rng(DeriveSeed(seed_, {static_cast<std::uint64_t>(generation_), kReproductionStream}));
  // Scores are fitnesses or novelties: a non-finite or negative one counts as zero. Random
  // search selects on random numbers instead (4.2).
  std::vector<double> selection(population_.size(), 0.0);
  for (std::size_t i = 0; i < selection.size() && i < scores.size(); ++i) {
    selection[i] = std::isfinite(scores[i]) ? std::max(0.0, scores[i]) : 0.0;
  }
  if (config_.algorithm == Algorithm::kRandomSearch) {
    for (double& s : selection) s = rng.Uniform();
  }
  std::vector<SpeciesReport> reports = config_.algorithm == Algorithm::kStandardGa
                                           ? AdvanceGa(selection, rng)
                                           : AdvanceNeat(selection, rng);
  ++generation_;
  SpeciateCurrent();
  return reports;
}

std::vector<SpeciesReport> Evolution::AdvanceNeat(std::span<const double> scores, Random& rng) {
  const SpeciationParameters& sp = config_.neat.speciation;
  const int n = config_.population_size;
  // The superchampion (Algorithm 2.4.1, line 4), and the species it belongs to.
  const int superchampion = static_cast<int>(
      std::max_element(scores.begin(), scores.end()) - scores.begin());
  int protected_species = -1;
  // Each species' best so far and its stagnation.
  std::vector<std::vector<int>> ranked(species_.size());
  for (std::size_t j = 0; j < species_.size(); ++j) {
    Species& s = species_[j];
    ranked[j] = ByScore(s.members, scores);
    const double best = scores[ranked[j].front()];
    if (best > s.best_score) {
      s.best_score = best;
      s.stagnation = 0;
    } else {
      ++s.stagnation;
    }
    if (std::find(s.members.begin(), s.members.end(), superchampion) != s.members.end()) {
      protected_species = static_cast<int>(j);
    }
  }
  // Eqs. 2.5-2.8 and 2.7: offspring per species; the superchampion takes one slot of its own.
  // Discarded (stagnant) species get none, even when every score is zero.
  const std::vector<double> fitness = SpeciesFitness(species_, scores, sp, protected_species);
  std::vector<int> sizes;
  std::vector<int> shares;
  std::vector<bool> discarded;
  for (std::size_t j = 0; j < species_.size(); ++j) {
    sizes.push_back(static_cast<int>(species_[j].members.size()));
    discarded.push_back(Stagnant(species_[j], static_cast<int>(j), sp, protected_species));
    shares.push_back(discarded.back() ? 0 : sizes.back());
  }
  const std::vector<int> slots = AllocateOffspring(fitness, shares, n - 1);

  std::vector<SpeciesReport> reports;
  for (std::size_t j = 0; j < species_.size(); ++j) {
    const Species& s = species_[j];
    reports.push_back(SpeciesReport{s.id, sizes[j], s.age, s.stagnation, fitness[j], slots[j]});
  }

  std::vector<Individual> next;
  next.reserve(n);
  auto copy_of = [&](int index) {
    Individual elite;
    elite.genome = population_[index].genome;
    elite.parents[0] = population_[index].id;
    elite.origin = Origin::kElite;
    elite.valid = population_[index].valid;
    elite.id = next_id_++;
    return elite;
  };
  next.push_back(copy_of(superchampion));
  for (std::size_t j = 0; j < species_.size(); ++j) {
    if (slots[j] == 0) continue;
    // The species champion, then offspring of its elite until its slots are filled.
    next.push_back(copy_of(ranked[j].front()));
    const std::span<const int> elite = Elite(ranked[j], sp.elite_fraction);
    for (int k = 1; k < slots[j]; ++k) {
      // The operator and the parents are chosen once; a child that fails the validity test is
      // made again by the same operator from the same parents, so the shares of Table 2.3 hold.
      const int first = elite[rng.Index(elite.size())];
      if (rng.Chance(sp.mutation_only_fraction)) {
        // 25 %: mutation only.
        next.push_back(Offspring([&] {
          Individual child;
          child.genome = population_[first].genome;
          child.parents[0] = population_[first].id;
          child.origin = Origin::kMutation;
          MutateCreature(child.genome, config_.neat, markings_, rng);
          return child;
        }));
        continue;
      }
      // 75 %: recombination, with a partner from another species at 0.1 (2.4.2).
      int second = elite[rng.Index(elite.size())];
      if (species_.size() > 1 && rng.Chance(sp.interspecies_probability)) {
        int other = rng.Index(species_.size() - 1);
        if (other >= static_cast<int>(j)) ++other;
        const std::span<const int> their = Elite(ranked[other], sp.elite_fraction);
        second = their[rng.Index(their.size())];
      }
      // The fitter parent is copied; a tie goes to the first drawn.
      const bool swap = scores[second] > scores[first];
      const int fitter = swap ? second : first;
      const int weaker = swap ? first : second;
      next.push_back(Offspring([&] {
        Individual child;
        child.genome =
            RecombineCreatures(population_[fitter].genome, population_[weaker].genome, rng);
        child.parents[0] = population_[fitter].id;
        child.parents[1] = population_[weaker].id;
        child.origin = Origin::kRecombination;
        if (rng.Chance(sp.mutation_after_recombination)) {
          MutateCreature(child.genome, config_.neat, markings_, rng);
        }
        return child;
      }));
    }
  }
  // Discarded species are gone; the others take representatives from this generation (2.4.2)
  // and age by a generation.
  std::vector<Species> surviving;
  for (std::size_t j = 0; j < species_.size(); ++j) {
    if (discarded[j]) continue;
    Species& s = species_[j];
    s.representative = population_[s.members[rng.Index(s.members.size())]].genome;
    ++s.age;
    surviving.push_back(std::move(s));
  }
  species_ = std::move(surviving);
  population_ = std::move(next);
  return reports;
}

std::vector<SpeciesReport> Evolution::AdvanceGa(std::span<const double> scores, Random& rng) {
  // After Sims (1994): the best fifth survive unchanged; the rest of the next generation are
  // their offspring, each parent drawn with probability proportional to its fitness.
  const StandardGaParameters& ga = config_.neat.standard_ga;
  const int n = config_.population_size;
  std::vector<int> all(population_.size());
  std::iota(all.begin(), all.end(), 0);
  const std::vector<int> ranked = ByScore(all, scores);
  const std::span<const int> survivors = Elite(ranked, ga.elite_fraction);
  double total = 0.0;
  for (int i : survivors) total += scores[i];
  auto draw_parent = [&] {
    if (!(total > 0.0)) return survivors[rng.Index(survivors.size())];
    double u = rng.Uniform(0.0, total);
    for (int i : survivors) {
      u -= scores[i];
      if (u < 0.0) return i;
    }
    return survivors.back();
  };

  Species& s = species_[0];
  const double best = scores[ranked.front()];
  if (best > s.best_score) {
    s.best_score = best;
    s.stagnation = 0;
  } else {
    ++s.stagnation;
  }
  const double mean = std::accumulate(scores.begin(), scores.end(), 0.0) /
                      std::max<double>(1.0, static_cast<double>(scores.size()));
  std::vector<SpeciesReport> reports = {
      SpeciesReport{s.id, static_cast<int>(population_.size()), s.age, s.stagnation, mean, n}};
  ++s.age;

  std::vector<Individual> next;
  next.reserve(n);
  for (int i : survivors) {
    if (static_cast<int>(next.size()) >= n) break;
    Individual survivor;
    survivor.genome = population_[i].genome;
    survivor.parents[0] = population_[i].id;
    survivor.origin = Origin::kElite;
    survivor.valid = population_[i].valid;
    survivor.id = next_id_++;
    next.push_back(std::move(survivor));
  }
  while (static_cast<int>(next.size()) < n) {
    // Operator and parents are chosen once; an invalid child is made again the same way.
    const int first = draw_parent();
    const double kind = rng.Uniform();
    const int second = kind < ga.mutation_fraction ? first : draw_parent();
    next.push_back(Offspring([&] {
      Individual child;
      child.parents[0] = population_[first].id;
      if (kind < ga.mutation_fraction) {
        child.genome = population_[first].genome;
        child.origin = Origin::kMutation;
        MutateCreature(child.genome, config_.neat, markings_, rng);
        return child;
      }
      child.parents[1] = population_[second].id;
      const Genome& a = population_[first].genome;
      const Genome& b = population_[second].genome;
      if (kind < ga.mutation_fraction + ga.crossover_fraction) {
        child.genome = SimsCrossover(a, b, config_.neat.limits, markings_, rng);
        child.origin = Origin::kCrossover;
      } else {
        child.genome = SimsGrafting(a, b, config_.neat.limits, markings_, rng);
        child.origin = Origin::kGrafting;
      }
      if (rng.Chance(ga.mutation_after_mating)) {
        MutateCreature(child.genome, config_.neat, markings_, rng);
      }
      return child;
    }));
  }
  population_ = std::move(next);
  return reports;
}

}  // namespace ero

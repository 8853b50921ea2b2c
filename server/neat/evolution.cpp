#include "server/neat/evolution.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <utility>

#include "common/random/random.h"
#include "common/random/seed.h"
#include "server/neat/brood.h"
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
    : config_(std::move(config)), seed_(seed) {
  state_.threshold = config_.neat.speciation.initial_threshold;
  Random rng(DeriveSeed(seed_, {kInitialStream}));
  // Every initial creature is numbered from the same markings, so that the structures random
  // generation builds in the same order correspond (docs/evolution.md).
  const MarkingCounters start = state_.markings;
  Brood brood(static_cast<std::size_t>(std::max(0, config_.population_size)), config_.neat.limits);
  for (int i = 0; i < config_.population_size; ++i) {
    Offspring(brood, [&] {
      MarkingCounters own = start;
      Individual individual;
      individual.genome = config_.initial == InitialPopulation::kMinimal
                              ? MinimalCreature(own)
                              : RandomCreature(config_.neat, own, rng);
      state_.markings.Merge(own);
      return individual;
    });
  }
  state_.population = Hatch(brood);
  SpeciateCurrent();
}

Evolution::Evolution(EvolutionConfig config, std::uint64_t seed, std::vector<Genome> genomes)
    : config_(std::move(config)), seed_(seed) {
  state_.threshold = config_.neat.speciation.initial_threshold;
  for (Genome& genome : genomes) {
    // The counters continue after every marking in use.
    for (const MorphNode& n : genome.nodes) {
      state_.markings.node = std::max(state_.markings.node, n.marking);
      for (const Neuron& neuron : n.network.neurons) {
        state_.markings.neuron = std::max(state_.markings.neuron, neuron.marking);
      }
    }
    for (const MorphConnection& c : genome.connections) {
      state_.markings.connection = std::max(state_.markings.connection, c.marking);
    }
    for (const Neuron& neuron : genome.brain.neurons) {
      state_.markings.neuron = std::max(state_.markings.neuron, neuron.marking);
    }
    Individual individual;
    individual.id = state_.next_id++;
    const ValidityResult validity = TestValidity(genome, config_.validity);
    individual.valid = validity.valid;
    individual.parts = validity.parts;
    individual.genome = std::move(genome);
    state_.population.push_back(std::move(individual));
  }
  SpeciateCurrent();
}

Evolution::Evolution(EvolutionConfig config, std::uint64_t seed, EvolutionState state)
    : config_(std::move(config)), seed_(seed), state_(std::move(state)) {}

namespace {

// Whether a phenotype can be built from `genome` at all: a root, and every connection between
// nodes that exist (what the phenotype builder indexes by; the genome rules check far more).
bool Buildable(const Genome& genome) {
  if (genome.nodes.empty() || genome.FindNode(genome.root) < 0) return false;
  return std::all_of(genome.connections.begin(), genome.connections.end(),
                     [&](const MorphConnection& c) {
                       return genome.FindNode(c.source) >= 0 && genome.FindNode(c.target) >= 0;
                     });
}

}  // namespace

template <typename Make>
void Evolution::Offspring(Brood& brood, Make make) {
  // 2.2.5: every new genotype is tested; an invalid one is replaced, up to the attempt limit,
  // after which the last is kept (and will score zero). The genome rules are checked by the
  // brood, once, on the genotype kept (a fifth to a half of first attempts fail the validity
  // test, which needs only a buildable genome).
  Individual individual;
  const int attempts = std::max(1, config_.neat.validity_attempts);
  for (int attempt = 0; attempt < attempts; ++attempt) {
    individual = make();
    if (!Buildable(individual.genome)) break;  // (the brood replaces it)
    const ValidityResult validity = TestValidity(individual.genome, config_.validity);
    individual.valid = validity.valid;
    individual.parts = validity.parts;
    if (individual.valid) break;
  }
  individual.id = state_.next_id++;
  brood.AddChild(std::move(individual), state_.markings);
}

std::vector<Individual> Evolution::Hatch(Brood& brood) {
  int replaced = 0;
  std::vector<Individual> individuals = brood.Take(&replaced);
  assert(replaced == 0 && "genetic operators keep genomes valid");
  (void)replaced;
  return individuals;
}

void Evolution::SpeciateCurrent() {
  if (config_.algorithm == Algorithm::kStandardGa) {
    // One population, recorded as one species.
    if (state_.species.empty()) state_.species.push_back(Species{state_.next_species_id++, 0, -1.0, 0, {}, {}});
    state_.species[0].members.resize(state_.population.size());
    std::iota(state_.species[0].members.begin(), state_.species[0].members.end(), 0);
    for (Individual& individual : state_.population) individual.species = state_.species[0].id;
    return;
  }
  state_.split_threshold = state_.threshold;
  std::vector<const Genome*> genomes;
  for (const Individual& individual : state_.population) genomes.push_back(&individual.genome);
  const std::vector<int> assignment =
      AssignSpecies(genomes, state_.species, state_.threshold, config_.neat.distance, config_.neat.limits,
                    state_.next_species_id);
  for (std::size_t i = 0; i < state_.population.size(); ++i) {
    state_.population[i].species = state_.species[assignment[i]].id;
  }
  // Extinct species go; indices into state_.species change, so members are rebuilt after.
  std::erase_if(state_.species, [](const Species& s) { return s.members.empty(); });
  state_.threshold = AdjustThreshold(state_.threshold, static_cast<int>(state_.species.size()),
                               config_.neat.speciation);
}

std::vector<SpeciesReport> Evolution::Advance(std::span<const double> scores,
                                              std::vector<Individual>* replaced) {
  std::vector<SpeciesReport> reports = Reproduce(scores, replaced);
  Speciate();
  return reports;
}

void Evolution::Speciate() {
  if (!speciation_pending_) return;
  SpeciateCurrent();
  speciation_pending_ = false;
}

std::vector<SpeciesReport> Evolution::Reproduce(std::span<const double> scores,
                                                std::vector<Individual>* replaced,
                                                IndividualReady ready) {
  Speciate();  // (the generation's species are read below)
  Random rng(DeriveSeed(seed_, {static_cast<std::uint64_t>(state_.generation), kReproductionStream}));
  // Scores are fitnesses or novelties: a non-finite or negative one counts as zero. Random
  // search selects on random numbers instead (4.2).
  std::vector<double> selection(state_.population.size(), 0.0);
  for (std::size_t i = 0; i < selection.size() && i < scores.size(); ++i) {
    selection[i] = std::isfinite(scores[i]) ? std::max(0.0, scores[i]) : 0.0;
  }
  if (config_.algorithm == Algorithm::kRandomSearch) {
    for (double& s : selection) s = rng.Uniform();
  }
  Brood next(static_cast<std::size_t>(std::max(0, config_.population_size)), config_.neat.limits,
             std::move(ready));
  std::vector<SpeciesReport> reports = config_.algorithm == Algorithm::kStandardGa
                                           ? AdvanceGa(selection, rng, next)
                                           : AdvanceNeat(selection, rng, next);
  std::vector<Individual> previous = std::exchange(state_.population, Hatch(next));
  if (replaced) *replaced = std::move(previous);
  ++state_.generation;
  speciation_pending_ = true;
  return reports;
}

std::vector<SpeciesReport> Evolution::AdvanceNeat(std::span<const double> scores, Random& rng,
                                                  Brood& next) {
  const SpeciationParameters& sp = config_.neat.speciation;
  const int n = config_.population_size;
  // The superchampion (Algorithm 2.4.1, line 4), and the species it belongs to.
  const int superchampion = static_cast<int>(
      std::max_element(scores.begin(), scores.end()) - scores.begin());
  int protected_species = -1;
  // Each species' best so far and its stagnation.
  std::vector<std::vector<int>> ranked(state_.species.size());
  for (std::size_t j = 0; j < state_.species.size(); ++j) {
    Species& s = state_.species[j];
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
  const std::vector<double> fitness = SpeciesFitness(state_.species, scores, sp, protected_species);
  std::vector<int> sizes;
  std::vector<int> shares;
  std::vector<bool> discarded;
  for (std::size_t j = 0; j < state_.species.size(); ++j) {
    sizes.push_back(static_cast<int>(state_.species[j].members.size()));
    discarded.push_back(Stagnant(state_.species[j], static_cast<int>(j), sp, protected_species));
    shares.push_back(discarded.back() ? 0 : sizes.back());
  }
  const std::vector<int> slots = AllocateOffspring(fitness, shares, n - 1);

  std::vector<SpeciesReport> reports;
  for (std::size_t j = 0; j < state_.species.size(); ++j) {
    const Species& s = state_.species[j];
    reports.push_back(SpeciesReport{s.id, sizes[j], s.age, s.stagnation, fitness[j], slots[j]});
  }

  auto copy_of = [&](int index) {
    Individual elite;
    elite.genome = state_.population[index].genome;
    elite.parents[0] = state_.population[index].id;
    elite.origin = Origin::kElite;
    elite.valid = state_.population[index].valid;
    elite.parts = state_.population[index].parts;
    elite.id = state_.next_id++;
    return elite;
  };
  next.AddCopy(copy_of(superchampion));
  for (std::size_t j = 0; j < state_.species.size(); ++j) {
    if (slots[j] == 0) continue;
    // The species champion, then offspring of its elite until its slots are filled.
    next.AddCopy(copy_of(ranked[j].front()));
    const std::span<const int> elite = Elite(ranked[j], sp.elite_fraction);
    for (int k = 1; k < slots[j]; ++k) {
      // The operator and the parents are chosen once; a child that fails the validity test is
      // made again by the same operator from the same parents, so the shares of Table 2.3 hold.
      const int first = elite[rng.Index(elite.size())];
      if (rng.Chance(sp.mutation_only_fraction)) {
        // 25 %: mutation only.
        Offspring(next, [&] {
          Individual child;
          child.genome = state_.population[first].genome;
          child.parents[0] = state_.population[first].id;
          child.origin = Origin::kMutation;
          MutateCreature(child.genome, config_.neat, state_.markings, rng);
          return child;
        });
        continue;
      }
      // 75 %: recombination, with a partner from another species at 0.1 (2.4.2).
      int second = elite[rng.Index(elite.size())];
      if (state_.species.size() > 1 && rng.Chance(sp.interspecies_probability)) {
        int other = rng.Index(state_.species.size() - 1);
        if (other >= static_cast<int>(j)) ++other;
        const std::span<const int> their = Elite(ranked[other], sp.elite_fraction);
        second = their[rng.Index(their.size())];
      }
      // The fitter parent is copied; a tie goes to the first drawn.
      const bool swap = scores[second] > scores[first];
      const int fitter = swap ? second : first;
      const int weaker = swap ? first : second;
      Offspring(next, [&] {
        Individual child;
        child.genome =
            RecombineCreatures(state_.population[fitter].genome, state_.population[weaker].genome, rng);
        child.parents[0] = state_.population[fitter].id;
        child.parents[1] = state_.population[weaker].id;
        child.origin = Origin::kRecombination;
        if (rng.Chance(sp.mutation_after_recombination)) {
          MutateCreature(child.genome, config_.neat, state_.markings, rng);
        }
        return child;
      });
    }
  }
  // Discarded species are gone; the others take representatives from this generation (2.4.2)
  // and age by a generation.
  std::vector<Species> surviving;
  for (std::size_t j = 0; j < state_.species.size(); ++j) {
    if (discarded[j]) continue;
    Species& s = state_.species[j];
    s.representative = state_.population[s.members[rng.Index(s.members.size())]].genome;
    ++s.age;
    surviving.push_back(std::move(s));
  }
  state_.species = std::move(surviving);
  return reports;
}

std::vector<SpeciesReport> Evolution::AdvanceGa(std::span<const double> scores, Random& rng,
                                                Brood& next) {
  // After Sims (1994): the best fifth survive unchanged; the rest of the next generation are
  // their offspring, each parent drawn with probability proportional to its fitness.
  const StandardGaParameters& ga = config_.neat.standard_ga;
  const int n = config_.population_size;
  std::vector<int> all(state_.population.size());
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

  Species& s = state_.species[0];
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
      SpeciesReport{s.id, static_cast<int>(state_.population.size()), s.age, s.stagnation, mean, n}};
  ++s.age;

  for (int i : survivors) {
    if (static_cast<int>(next.size()) >= n) break;
    Individual survivor;
    survivor.genome = state_.population[i].genome;
    survivor.parents[0] = state_.population[i].id;
    survivor.origin = Origin::kElite;
    survivor.valid = state_.population[i].valid;
    survivor.parts = state_.population[i].parts;
    survivor.id = state_.next_id++;
    next.AddCopy(std::move(survivor));
  }
  while (static_cast<int>(next.size()) < n) {
    // Operator and parents are chosen once; an invalid child is made again the same way.
    const int first = draw_parent();
    const double kind = rng.Uniform();
    const int second = kind < ga.mutation_fraction ? first : draw_parent();
    Offspring(next, [&] {
      Individual child;
      child.parents[0] = state_.population[first].id;
      if (kind < ga.mutation_fraction) {
        child.genome = state_.population[first].genome;
        child.origin = Origin::kMutation;
        MutateCreature(child.genome, config_.neat, state_.markings, rng);
        return child;
      }
      child.parents[1] = state_.population[second].id;
      const Genome& a = state_.population[first].genome;
      const Genome& b = state_.population[second].genome;
      if (kind < ga.mutation_fraction + ga.crossover_fraction) {
        child.genome = SimsCrossover(a, b, config_.neat.limits, state_.markings, rng);
        child.origin = Origin::kCrossover;
      } else {
        child.genome = SimsGrafting(a, b, config_.neat.limits, state_.markings, rng);
        child.origin = Origin::kGrafting;
      }
      if (rng.Chance(ga.mutation_after_mating)) {
        MutateCreature(child.genome, config_.neat, state_.markings, rng);
      }
      return child;
    });
  }
  return reports;
}

}  // namespace ero

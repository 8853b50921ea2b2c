#include "server/project/project_spec.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/spec/spec_binding.h"

namespace ero {
namespace {


using spec::Io;
using spec::Reading;
using spec::Writing;

void Bind(const Io<v1::SpeciationSpec>& io, SpeciationParameters& s) {
  using P = v1::SpeciationSpec;
  ERO_FIELD(interspecies_probability, s.interspecies_probability, 0, 1);
  ERO_FIELD(mutation_only_fraction, s.mutation_only_fraction, 0, 1);
  ERO_FIELD(mutation_after_recombination, s.mutation_after_recombination, 0, 1);
  ERO_FIELD(max_stagnation, s.max_stagnation, 0, 1e6);
  ERO_FIELD(youth_age, s.youth_age, 0, 1e6);
  ERO_FIELD(youth_bonus, s.youth_bonus, 0, 1e3);
  ERO_FIELD(initial_threshold, s.initial_threshold, 1e-6, 1);
  ERO_FLAG(dynamic_threshold, s.dynamic_threshold);
  ERO_FIELD(desired_species, s.desired_species, 1, 1e6);
  ERO_FIELD(threshold_factor, s.threshold_factor, 1e-3, 1);
  ERO_FIELD(elite_fraction, s.elite_fraction, 1e-6, 1);
}

void Bind(const Io<v1::StandardGaSpec>& io, StandardGaParameters& g) {
  using P = v1::StandardGaSpec;
  ERO_FIELD(elite_fraction, g.elite_fraction, 1e-6, 1);
  ERO_FIELD(mutation_fraction, g.mutation_fraction, 0, 1);
  ERO_FIELD(crossover_fraction, g.crossover_fraction, 0, 1);
  ERO_FIELD(mutation_after_mating, g.mutation_after_mating, 0, 1);
}

void Bind(const Io<v1::CreatureGenerationSpec>& io, CreatureGenerationParameters& c) {
  using P = v1::CreatureGenerationSpec;
  ERO_FIELD(node_count, c.node_count, 1, 64);
  ERO_FIELD(connection_count, c.connection_count, 0, 256);
  ERO_FIELD(terminal_probability, c.terminal_probability, 0, 1);
  ERO_FIELD(reflections_per_connection, c.reflections_per_connection, 0, 3);
  ERO_FIELD(min_side, c.min_side, 1e-3, 100);
  ERO_FIELD(max_side, c.max_side, 1e-3, 100);
  ERO_FIELD(max_initial_recursive_limit, c.max_initial_recursive_limit, 1, 100);
  ERO_FIELD(max_initial_tilt, c.max_initial_tilt, 0, std::numbers::pi);
  ERO_FIELD(min_initial_scale, c.min_initial_scale, 0.01, 100);
  ERO_FIELD(max_initial_scale, c.max_initial_scale, 0.01, 100);
}

void Bind(const Io<v1::MorphologyMutationSpec>& io, MorphologyMutationParameters& m) {
  using P = v1::MorphologyMutationSpec;
  ERO_FIELD(value_replacement_probability, m.value_replacement_probability, 0, 1);
  ERO_FIELD(value_perturbation, m.value_perturbation, 0, 10);
  ERO_FIELD(add_node_probability, m.add_node_probability, 0, 1);
  ERO_FIELD(add_connection_probability, m.add_connection_probability, 0, 1);
  ERO_FIELD(morphology_amount, m.morphology_amount, 0, 1e6);
  ERO_FIELD(structure_amount, m.structure_amount, 0, 1e6);
  ERO_FIELD(controller_amount, m.controller_amount, 0, 1e6);
}

void Bind(const Io<v1::DistanceSpec>& io, DistanceParameters& d) {
  using P = v1::DistanceSpec;
  ERO_FIELD(network_t, d.network_t, 0, 1);
  ERO_FIELD(network_s, d.network_s, 0, 1);
  ERO_FIELD(network_n_max, d.network_n_max, 1, 1e6);
  ERO_FIELD(network_c_max, d.network_c_max, 1, 1e6);
  ERO_FIELD(w_p, d.w_p, 0, 1e6);
  ERO_FIELD(w_m, d.w_m, 0, 1e6);
  ERO_FIELD(w_c, d.w_c, 0, 1e6);
  ERO_FIELD(creature_t, d.creature_t, 0, 1);
  ERO_FIELD(creature_n_max, d.creature_n_max, 1, 1e6);
  ERO_FIELD(creature_c_max, d.creature_c_max, 1, 1e6);
}

void Bind(const Io<v1::GenomeLimitsSpec>& io, GenomeLimits& l) {
  using P = v1::GenomeLimitsSpec;
  // The widest bounds are also what workers accept (WidestGenomeLimits); the size bounds keep a
  // hostile spec from making genomes too large to handle in time.
  const GenomeLimits w = WidestGenomeLimits();
  ERO_FIELD(max_side, l.max_side, 1e-3, w.max_side);
  ERO_FIELD(min_volume, l.min_volume, w.min_volume, 1e6);
  ERO_FIELD(max_recursive_limit, l.max_recursive_limit, 1, w.max_recursive_limit);
  ERO_FIELD(min_scale, l.min_scale, w.min_scale, w.max_scale);
  ERO_FIELD(max_scale, l.max_scale, w.min_scale, w.max_scale);
  ERO_FIELD(max_weight, l.max_weight, 1e-6, w.max_weight);
  ERO_FIELD(max_bias, l.max_bias, 0, w.max_bias);
  ERO_FIELD(max_nodes, l.max_nodes, 1, w.max_nodes);
  ERO_FIELD(max_connections, l.max_connections, 0, w.max_connections);
  ERO_FIELD(max_neurons, l.max_neurons, 0, w.max_neurons);
  ERO_FIELD(max_neural_connections, l.max_neural_connections, 0, w.max_neural_connections);
}

// The transfer-function lists, which have no presence bit: empty means the default.
template <typename P>
void BindFunctions(const Io<P>& io, std::vector<TransferFunction>& functions) {
  if (io.out) {
    for (TransferFunction f : functions) io.out->add_functions(static_cast<v1::Neuron::Function>(static_cast<int>(f) + 1));
    return;
  }
  if (io.in->functions_size() == 0) return;
  std::vector<TransferFunction> read;
  for (int i = 0; i < io.in->functions_size(); ++i) {
    const int value = io.in->functions(i);
    if (value < 1 || value > kTransferFunctionCount) {
      io.Fail(fmt::format("{}.functions[{}]: not a transfer function: {}", io.path, i, value));
      return;
    }
    read.push_back(static_cast<TransferFunction>(value - 1));
  }
  functions = read;
}

void Bind(const Io<v1::NetworkGenerationSpec>& io, NetworkGenerationParameters& n) {
  using P = v1::NetworkGenerationSpec;
  ERO_FIELD(neuron_count, n.neuron_count, 0, 512);
  ERO_FIELD(saturation, n.saturation, 0, 10);
  ERO_FLAG(garbage_collection, n.garbage_collection);
  BindFunctions(io, n.functions);
  ERO_FIELD(connection_trials, n.connection_trials, 1, 1000);
}

void Bind(const Io<v1::NetworkMutationSpec>& io, NetworkMutationParameters& n) {
  using P = v1::NetworkMutationSpec;
  ERO_FIELD(add_neuron_probability, n.add_neuron_probability, 0, 1);
  ERO_FIELD(add_connection_probability, n.add_connection_probability, 0, 1);
  ERO_FIELD(connection_trials, n.connection_trials, 1, 1000);
  ERO_FIELD(function_change_probability, n.function_change_probability, 0, 1);
  ERO_FIELD(disable_flip_probability, n.disable_flip_probability, 0, 1);
  ERO_FIELD(weight_mutation_probability, n.weight_mutation_probability, 0, 1);
  ERO_FIELD(weight_replacement_probability, n.weight_replacement_probability, 0, 1);
  ERO_FIELD(weight_perturbation, n.weight_perturbation, 0, 100);
  ERO_FIELD(bias_mutation_probability, n.bias_mutation_probability, 0, 1);
  ERO_FIELD(bias_perturbation, n.bias_perturbation, 0, 100);
  BindFunctions(io, n.functions);
}

// The spec's top-level numbers (the seed, unbounded, aside).
void Bind(const Io<v1::ProjectSpec>& io, ProjectOptions& o) {
  using P = v1::ProjectSpec;
  ERO_FIELD(population_size, o.evolution.population_size, 2, 100000);
  ERO_FIELD(generations, o.generations, 1, 1000000);
  ERO_FIELD(validity_attempts, o.evolution.neat.validity_attempts, 1, 1000);  // 2.2.5
}

// Novelty search's numbers (4.2.3).
void Bind(const Io<v1::SearchSpec>& io, SearchOptions& s) {
  using P = v1::SearchSpec;
  ERO_FIELD(novelty_k, s.k, 1, 1000);
  ERO_FIELD(novelty_threshold, s.threshold, 0, 1e6);
  ERO_FIELD(archive_limit, s.archive_limit, 0, 10000000);
}

#undef ERO_FIELD
#undef ERO_FLAG

}  // namespace

namespace {

// The spec's enums and the options' own, each pair written once for both directions.
constexpr std::pair<v1::ProjectSpec::Algorithm, Algorithm> kAlgorithms[] = {
    {v1::ProjectSpec::HIERARCHICAL_NEAT, Algorithm::kHierarchicalNeat},
    {v1::ProjectSpec::STANDARD_GA, Algorithm::kStandardGa},
    {v1::ProjectSpec::RANDOM_SEARCH, Algorithm::kRandomSearch},
};
constexpr std::pair<v1::ProjectSpec::InitialPopulation, InitialPopulation> kInitialPopulations[] = {
    {v1::ProjectSpec::MINIMAL, InitialPopulation::kMinimal},
    {v1::ProjectSpec::RANDOM, InitialPopulation::kRandom},
};

template <typename P, typename C, std::size_t N>
bool FromSpecEnum(const std::pair<P, C> (&table)[N], P value, C& out) {
  for (const auto& [spec, own] : table) {
    if (spec == value) {
      out = own;
      return true;
    }
  }
  return false;
}

template <typename P, typename C, std::size_t N>
P ToSpecEnum(const std::pair<P, C> (&table)[N], C value) {
  for (const auto& [spec, own] : table) {
    if (own == value) return spec;
  }
  return table[0].first;
}

// The top-level fields: name, seed, sizes, algorithm, initial population, validity attempts.
Status ReadTopLevel(const v1::ProjectSpec& spec, ProjectOptions& o) {
  if (!spec.name().empty()) o.name = spec.name();
  // The name becomes a folder name.
  const bool bad_char = std::any_of(o.name.begin(), o.name.end(), [](char c) {
    return c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20;
  });
  if (o.name.size() > 200 || bad_char || o.name == "." || o.name == "..") {
    return InvalidArgumentError(fmt::format(
        "name: at most 200 characters, no '/', '\\' or control characters, not '.' or '..'; "
        "got '{}'",
        o.name.substr(0, 200)));
  }
  if (spec.has_seed()) o.seed = spec.seed();
  Status status;
  Bind(Reading(spec, "", &status), o);
  ERO_RETURN_IF_ERROR(status);
  const v1::ProjectSpec::Algorithm algorithm =
      spec.algorithm() == v1::ProjectSpec::ALGORITHM_UNSPECIFIED ? v1::ProjectSpec::HIERARCHICAL_NEAT
                                                                 : spec.algorithm();
  if (!FromSpecEnum(kAlgorithms, algorithm, o.evolution.algorithm)) {
    return InvalidArgumentError(
        fmt::format("algorithm: unknown value {}", static_cast<int>(spec.algorithm())));
  }
  const v1::ProjectSpec::InitialPopulation initial =
      spec.initial_population() == v1::ProjectSpec::INITIAL_POPULATION_UNSPECIFIED
          ? v1::ProjectSpec::MINIMAL
          : spec.initial_population();
  if (!FromSpecEnum(kInitialPopulations, initial, o.evolution.initial)) {
    return InvalidArgumentError(fmt::format("initial_population: unknown value {}",
                                            static_cast<int>(spec.initial_population())));
  }
  return Status::Ok();
}

// Search: fitness or novelty (4.1, 4.3.2).
Status ReadSearch(const v1::SearchSpec& search, SearchOptions& s) {
  switch (search.objective()) {
    case v1::SearchSpec::OBJECTIVE_UNSPECIFIED:
    case v1::SearchSpec::FITNESS:
      s.novelty = false;
      break;
    case v1::SearchSpec::NOVELTY:
      s.novelty = true;
      break;
    default:
      return InvalidArgumentError(
          fmt::format("search.objective: unknown value {}", static_cast<int>(search.objective())));
  }
  Status status;
  Bind(Reading(search, "search", &status), s);
  ERO_RETURN_IF_ERROR(status);
  if (search.has_switch_to_fitness_at()) {
    if (search.switch_to_fitness_at() < 0) {
      return InvalidArgumentError("search.switch_to_fitness_at: must be at least 0");
    }
    if (!s.novelty) {
      return InvalidArgumentError("search.switch_to_fitness_at: needs objective NOVELTY");
    }
    s.switch_generation = search.switch_to_fitness_at();
  }
  return Status::Ok();
}

// The evolution's parameters that must agree with each other.
Status CheckAgreement(const NeatParameters& neat) {
  const CreatureGenerationParameters& c = neat.creature;
  if (c.min_side > c.max_side) {
    return InvalidArgumentError("creature_generation.min_side: must not exceed max_side");
  }
  if (c.max_side > neat.limits.max_side) {
    return InvalidArgumentError("creature_generation.max_side: must not exceed limits.max_side");
  }
  if (c.min_initial_scale > c.max_initial_scale) {
    return InvalidArgumentError(
        "creature_generation.min_initial_scale: must not exceed max_initial_scale");
  }
  if (neat.limits.min_scale > 1.0 || neat.limits.max_scale < 1.0 ||
      neat.limits.min_scale > neat.limits.max_scale) {
    return InvalidArgumentError("limits.min_scale, limits.max_scale: must enclose 1");
  }
  if (neat.limits.min_volume > std::pow(neat.limits.max_side, 3)) {
    return InvalidArgumentError("limits.min_volume: no box with sides up to max_side reaches it");
  }
  const DistanceParameters& d = neat.distance;
  if (!(d.w_p + 2.0 * d.w_m + d.w_c > 0.0) || !(8.0 * d.w_m + 5.0 * d.w_p > 0.0)) {
    return InvalidArgumentError(
        "distance.w_p, distance.w_m, distance.w_c: the node terms (w_p + 2 w_m + w_c) and the "
        "connection terms (8 w_m + 5 w_p) each need a positive weight");
  }
  if (neat.standard_ga.mutation_fraction + neat.standard_ga.crossover_fraction > 1.0) {
    return InvalidArgumentError(
        "standard_ga.crossover_fraction: with mutation_fraction must not exceed 1");
  }
  return Status::Ok();
}

}  // namespace

StatusOr<ProjectOptions> ProjectFromSpec(const v1::ProjectSpec& spec) {
  ProjectOptions o;
  Status status;
  ERO_RETURN_IF_ERROR(ReadTopLevel(spec, o));

  // Evaluation.
  ERO_ASSIGN_OR_RETURN(EvaluationPlan evaluation, EvaluationFromSpec(spec.evaluation()));
  o.evaluation = std::move(evaluation);
  o.evolution.validity = o.evaluation.base.validity;

  ERO_RETURN_IF_ERROR(ReadSearch(spec.search(), o.search));

  // Evolution.
  NeatParameters& neat = o.evolution.neat;
  Bind(Reading(spec.speciation(), "speciation", &status), neat.speciation);
  Bind(Reading(spec.standard_ga(), "standard_ga", &status), neat.standard_ga);
  Bind(Reading(spec.creature_generation(), "creature_generation", &status), neat.creature);
  Bind(Reading(spec.network_generation(), "network_generation", &status), neat.network);
  Bind(Reading(spec.morphology_mutation(), "morphology_mutation", &status),
       neat.morphology_mutation);
  Bind(Reading(spec.network_mutation(), "network_mutation", &status), neat.network_mutation);
  Bind(Reading(spec.distance(), "distance", &status), neat.distance);
  Bind(Reading(spec.limits(), "limits", &status), neat.limits);
  ERO_RETURN_IF_ERROR(status);

  ERO_RETURN_IF_ERROR(CheckAgreement(neat));
  return o;
}

v1::ProjectSpec SpecFromProject(const ProjectOptions& options) {
  ProjectOptions o = options;  // Bind writes from mutable references
  Status unused;
  v1::ProjectSpec spec;
  spec.set_name(o.name);
  spec.set_seed(o.seed);
  Bind(Writing(&spec, "", &unused), o);
  spec.set_algorithm(ToSpecEnum(kAlgorithms, o.evolution.algorithm));
  spec.set_initial_population(ToSpecEnum(kInitialPopulations, o.evolution.initial));

  *spec.mutable_evaluation() = SpecFromEvaluation(o.evaluation);

  v1::SearchSpec* search = spec.mutable_search();
  search->set_objective(o.search.novelty ? v1::SearchSpec::NOVELTY : v1::SearchSpec::FITNESS);
  Bind(Writing(search, "search", &unused), o.search);
  if (o.search.switch_generation >= 0) search->set_switch_to_fitness_at(o.search.switch_generation);

  NeatParameters& neat = o.evolution.neat;
  Bind(Writing(spec.mutable_speciation(), "", &unused), neat.speciation);
  Bind(Writing(spec.mutable_standard_ga(), "", &unused), neat.standard_ga);
  Bind(Writing(spec.mutable_creature_generation(), "", &unused), neat.creature);
  Bind(Writing(spec.mutable_network_generation(), "", &unused), neat.network);
  Bind(Writing(spec.mutable_morphology_mutation(), "", &unused), neat.morphology_mutation);
  Bind(Writing(spec.mutable_network_mutation(), "", &unused), neat.network_mutation);
  Bind(Writing(spec.mutable_distance(), "", &unused), neat.distance);
  Bind(Writing(spec.mutable_limits(), "", &unused), neat.limits);
  return spec;
}

bool CarriesElites(const ProjectOptions& options) {
  if (!options.carry_elites) return false;
  for (std::size_t e = 0; e < options.evaluation.environments.size(); ++e) {
    const LearningOptions& learning = options.evaluation.For(e).learning;
    if (learning.enabled && learning.steps > 0) return false;
  }
  return true;
}

}  // namespace ero

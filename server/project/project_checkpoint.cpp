#include "server/project/project_checkpoint.h"

#include <cmath>

#include <fmt/format.h>

#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome_proto.h"

namespace ero {
namespace {

constexpr int kLastOrigin = static_cast<int>(Origin::kGrafting);

StatusOr<Genome> GenomeFrom(const v1::Genome& proto, const GenomeLimits& limits,
                            const std::string& where) {
  // The standard GA's one species has no representative: an empty genome.
  if (proto.nodes_size() == 0 && proto.connections_size() == 0) return Genome{};
  StatusOr<Genome> genome = FromProto(proto, limits);
  if (!genome.ok()) {
    return DataLossError(fmt::format("{}: {}", where, genome.status().message()));
  }
  return genome;
}

}  // namespace

v1::SavedProject ToProto(const ProjectState& state) {
  v1::SavedProject out;
  const EvolutionState& e = state.evolution;
  v1::EvolutionState& evolution = *out.mutable_evolution();
  evolution.set_generation(e.generation);
  evolution.set_next_id(e.next_id);
  evolution.set_next_species_id(e.next_species_id);
  evolution.set_threshold(e.threshold);
  evolution.set_split_threshold(e.split_threshold);
  evolution.set_marking_node(e.markings.node);
  evolution.set_marking_connection(e.markings.connection);
  evolution.set_marking_neuron(e.markings.neuron);
  for (const Individual& i : e.population) {
    v1::IndividualState& p = *evolution.add_population();
    p.set_id(i.id);
    p.set_parent_a(i.parents[0]);
    p.set_parent_b(i.parents[1]);
    p.set_origin(static_cast<std::uint32_t>(i.origin));
    p.set_valid(i.valid);
    p.set_species(i.species);
    *p.mutable_genome() = ToProto(i.genome);
  }
  for (const Species& s : e.species) {
    v1::SpeciesState& p = *evolution.add_species();
    p.set_id(s.id);
    p.set_age(s.age);
    p.set_best_score(s.best_score);
    p.set_stagnation(s.stagnation);
    if (!s.representative.nodes.empty()) *p.mutable_representative() = ToProto(s.representative);
    for (int m : s.members) p.add_members(m);
  }
  out.set_finished(state.finished);
  for (const Eigen::Vector3d& a : state.archive) *out.add_archive() = ToProto(a);
  for (const auto& c : state.visited) {
    v1::Cell& cell = *out.add_visited();
    cell.set_x(c[0]);
    cell.set_y(c[1]);
    cell.set_z(c[2]);
  }
  out.set_best_so_far(state.best_so_far);
  for (const CarriedResult& c : state.carried) {
    v1::PartialGeneration::Result& r = *out.add_carried();
    r.set_individual(static_cast<std::uint32_t>(c.individual));
    r.set_environment(static_cast<std::uint32_t>(c.environment));
    *r.mutable_result() = ToProto(c.result);
  }
  return out;
}

StatusOr<ProjectState> FromProto(const v1::SavedProject& proto, const GenomeLimits& limits) {
  ProjectState state;
  const v1::EvolutionState& evolution = proto.evolution();
  EvolutionState& e = state.evolution;
  if (evolution.generation() < 0 || evolution.next_id() < 1 || evolution.population_size() == 0) {
    return DataLossError(fmt::format("evolution: generation {}, next id {}, {} individuals",
                                     evolution.generation(), evolution.next_id(),
                                     evolution.population_size()));
  }
  e.generation = evolution.generation();
  e.next_id = evolution.next_id();
  e.next_species_id = evolution.next_species_id();
  e.threshold = evolution.threshold();
  e.split_threshold = evolution.split_threshold();
  e.markings = MarkingCounters{evolution.marking_node(), evolution.marking_connection(),
                               evolution.marking_neuron()};
  for (int i = 0; i < evolution.population_size(); ++i) {
    const v1::IndividualState& p = evolution.population(i);
    if (p.origin() > static_cast<std::uint32_t>(kLastOrigin)) {
      return DataLossError(fmt::format("population[{}].origin: {} is no origin", i, p.origin()));
    }
    Individual individual;
    individual.id = p.id();
    individual.parents[0] = p.parent_a();
    individual.parents[1] = p.parent_b();
    individual.origin = static_cast<Origin>(p.origin());
    individual.valid = p.valid();
    individual.species = p.species();
    ERO_ASSIGN_OR_RETURN(Genome genome,
                         GenomeFrom(p.genome(), limits, fmt::format("population[{}].genome", i)));
    individual.genome = std::move(genome);
    if (individual.genome.nodes.empty()) {
      return DataLossError(fmt::format("population[{}].genome: no nodes", i));
    }
    e.population.push_back(std::move(individual));
  }
  for (int i = 0; i < evolution.species_size(); ++i) {
    const v1::SpeciesState& p = evolution.species(i);
    Species s;
    s.id = p.id();
    s.age = p.age();
    s.best_score = p.best_score();
    s.stagnation = p.stagnation();
    ERO_ASSIGN_OR_RETURN(
        Genome representative,
        GenomeFrom(p.representative(), limits, fmt::format("species[{}].representative", i)));
    s.representative = std::move(representative);
    for (int m : p.members()) {
      if (m < 0 || m >= evolution.population_size()) {
        return DataLossError(fmt::format("species[{}].members: {} is out of range", i, m));
      }
      s.members.push_back(m);
    }
    e.species.push_back(std::move(s));
  }
  state.finished = proto.finished();
  for (const v1::Vec3& a : proto.archive()) state.archive.push_back(FromProto(a));
  for (const v1::Cell& c : proto.visited()) {
    state.visited.insert({static_cast<long>(c.x()), static_cast<long>(c.y()),
                          static_cast<long>(c.z())});
  }
  if (!std::isfinite(proto.best_so_far()) || proto.best_so_far() < 0.0) {
    return DataLossError(fmt::format("best_so_far: {} is not a fitness", proto.best_so_far()));
  }
  state.best_so_far = proto.best_so_far();
  for (const v1::PartialGeneration::Result& r : proto.carried()) {
    state.carried.push_back({static_cast<int>(r.individual()), static_cast<int>(r.environment()),
                             FromProto(r.result())});
  }
  return state;
}

}  // namespace ero

// Genetic operators on whole creatures (thesis 2.4.4, Appendix A.1): random and minimal
// creatures, morphology mutation, HierarchicalNEAT recombination (the compatibility distance is
// in compatibility.h), and Sims's crossover and grafting for the standard GA baseline (2.4.1). Every
// operator returns a genome that passes ValidateGenome and takes its random stream explicitly.
#pragma once

#include "common/genome/genome.h"
#include "common/random/random.h"
#include "server/neat/markings.h"
#include "server/neat/parameters.h"

namespace ero {

// A node with random size, joint type and recursive limit, and a random network (A.2.1).
MorphNode RandomNode(const NeatParameters& params, MarkingCounters& markings, Random& rng);

// A connection between two existing nodes with random anchors, rotation, scale, terminal flag
// (Table A.1) and reflection flags (Table A.1: `reflections_per_connection` on average).
MorphConnection RandomConnection(std::uint32_t source, std::uint32_t target,
                                 const NeatParameters& params, MarkingCounters& markings,
                                 Random& rng);

// Algorithm A.1.1: a root, a brain, new nodes each hung from a random existing node until
// `node_count`, then random connections until `connection_count`.
Genome RandomCreature(const NeatParameters& params, MarkingCounters& markings, Random& rng);

// The minimal start of 4.2.3: one box with no neurons (its network only has its ports).
Genome MinimalCreature(MarkingCounters& markings);

// Algorithm A.1.2: maybe a new node (with one incoming, or one incoming and one outgoing
// connection), maybe a new connection, then on average k_p structural parameters, k_m
// morphological parameters and k_c controllers mutated.
void MutateCreature(Genome& genome, const NeatParameters& params, MarkingCounters& markings,
                    Random& rng);

// 2.4.4: a copy of `fitter` whose nodes and connections that match `other`'s by marking take
// each internal property from either parent, and whose matching networks (and brains) are
// recombined neuron by neuron (RecombineNetworkInto).
Genome RecombineCreatures(const Genome& fitter, const Genome& other, Random& rng);

// Sims's crossover (2.4.1): the nodes of both parents in a row, the child taking the first
// parent's up to a random point and the second's after it; connections come with their
// source node and keep their target's position, reassigned at random when it is gone. Fresh
// markings throughout: the standard GA does not use them.
// A child that would break `limits` is replaced by a copy of `a`.
Genome SimsCrossover(const Genome& a, const Genome& b, const GenomeLimits& limits,
                     MarkingCounters& markings, Random& rng);

// Sims's grafting (2.4.1): a random connection of the first parent is redirected to a random
// node of the second, whose reachable subgraph is appended; nodes no longer reachable go.
// A child that would break `limits` is replaced by a copy of `a`.
Genome SimsGrafting(const Genome& a, const Genome& b, const GenomeLimits& limits,
                    MarkingCounters& markings, Random& rng);

}  // namespace ero

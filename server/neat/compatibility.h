// The compatibility distance of networks (thesis 2.4.3) and creatures (2.4.4), in [0, 1].
//
// Speciation compares every genome with many representatives, so a genome is first reduced to
// a signature (its elements sorted by historical marking or connection identity); two
// signatures are compared by walking them side by side, without allocating.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "common/genome/genome.h"
#include "common/genome/genome_limits.h"
#include "server/neat/parameters.h"

namespace ero {

// A network's neurons and connections sorted by identity, in storage of its own or of the
// creature signature it is part of.
struct NetworkSignature {
  struct Connection {
    std::pair<std::uint64_t, std::uint64_t> key;  // (source, target and input), packed
    double weight;
    bool enabled;
  };
  using Neuron = std::pair<std::uint32_t, TransferFunction>;
  std::span<const Neuron> neurons;          // by marking
  std::span<const Connection> connections;  // by key
};

// A network's signature with its own storage.
class OwnNetworkSignature {
 public:
  explicit OwnNetworkSignature(const NeuralNetwork& network);
  NetworkSignature view() const { return {neurons_, connections_}; }

 private:
  std::vector<NetworkSignature::Neuron> neurons_;
  std::vector<NetworkSignature::Connection> connections_;
};

// A creature's nodes and connections sorted by marking, with what the distance needs; its
// networks' signatures in two arrays (one allocation each, not two per network).
struct CreatureSignature {
  struct Range {  // a network's entries in `neurons` and `neural_connections`
    std::uint32_t neuron_begin, neuron_end, connection_begin, connection_end;
  };
  struct Node {
    std::uint32_t marking;
    double volume;
    JointType joint;
    int recursive_limit;
    Range network;
  };
  struct Connection {
    MorphConnection connection;
    int target_recursive_limit;  // of the node it leads to
  };
  std::vector<Node> nodes;
  std::vector<Connection> connections;
  Range brain;
  std::vector<NetworkSignature::Neuron> neurons;
  std::vector<NetworkSignature::Connection> neural_connections;

  explicit CreatureSignature(const Genome& genome);
  NetworkSignature Network(const Range& range) const;
};

// 2.4.3: (t D_n + (1 - t) D_c) / (t max(N, N_max) + (1 - t) max(C, C_max)).
double NetworkDistance(const NetworkSignature& a, const NetworkSignature& b,
                       const DistanceParameters& params, double max_weight);
double NetworkDistance(const NeuralNetwork& a, const NeuralNetwork& b,
                       const DistanceParameters& params, double max_weight);

// 2.4.4: the same formula over nodes (delta_n) and connections (delta_c); docs/evolution.md.
double CreatureDistance(const CreatureSignature& a, const CreatureSignature& b,
                        const DistanceParameters& params, const GenomeLimits& limits);
double CreatureDistance(const Genome& a, const Genome& b, const DistanceParameters& params,
                        const GenomeLimits& limits);

// Fig. 2.16, the compatibility map: the distances among a population's individuals, ordered by
// species (in the order species first appear), so that a species is a dark square on the
// diagonal. With more than `max_individuals`, that many are drawn evenly from the ordered
// population, every species keeping at least one row while there is room.
struct CompatibilityMap {
  int population = 0;             // individuals it was drawn from
  std::vector<int> individual;    // per row: the index in the population
  std::vector<int> species;       // per row: the species id
  std::vector<double> distance;   // rows x rows, row-major, in [0, 1]; symmetric, 0 diagonal
};
CompatibilityMap MapCompatibility(const std::vector<Genome>& genomes,
                                  const std::vector<int>& species,
                                  const DistanceParameters& params, const GenomeLimits& limits,
                                  int max_individuals);

}  // namespace ero

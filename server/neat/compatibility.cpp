#include "server/neat/compatibility.h"

#include <algorithm>
#include <map>
#include <cmath>
#include <numbers>

namespace ero {
namespace {

constexpr double kPi = std::numbers::pi;

// Walks two ranges sorted by `key`: `only_a` / `only_b` for elements one side lacks, `both` for
// pairs with equal keys.
template <typename A, typename B, typename Key, typename OnlyA, typename OnlyB, typename Both>
void Walk(const A& a, const B& b, Key key, OnlyA only_a, OnlyB only_b, Both both) {
  std::size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && key(a[i]) < key(b[j]))) {
      only_a(a[i++]);
    } else if (i == a.size() || key(b[j]) < key(a[i])) {
      only_b(b[j++]);
    } else {
      both(a[i++], b[j++]);
    }
  }
}

// The smallest angle between two directions, in [0, pi].
double AngleDifference(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2.0 * kPi);
  return std::min(d, 2.0 * kPi - d);
}

// Appends `network`'s neurons and connections, each range sorted.
CreatureSignature::Range AppendNetwork(const NeuralNetwork& network,
                                       std::vector<NetworkSignature::Neuron>& neurons,
                                       std::vector<NetworkSignature::Connection>& connections) {
  CreatureSignature::Range range;
  range.neuron_begin = static_cast<std::uint32_t>(neurons.size());
  for (const Neuron& n : network.neurons) neurons.emplace_back(n.marking, n.function);
  range.neuron_end = static_cast<std::uint32_t>(neurons.size());
  std::sort(neurons.begin() + range.neuron_begin, neurons.end());
  range.connection_begin = static_cast<std::uint32_t>(connections.size());
  for (const NeuralConnection& c : network.connections) {
    connections.push_back(NetworkSignature::Connection{
        {Packed(c.source), Packed(c.target) | (static_cast<std::uint64_t>(c.input) << 40)},
        c.weight,
        c.enabled});
  }
  range.connection_end = static_cast<std::uint32_t>(connections.size());
  std::sort(connections.begin() + range.connection_begin, connections.end(),
            [](const auto& x, const auto& y) { return x.key < y.key; });
  return range;
}

}  // namespace

OwnNetworkSignature::OwnNetworkSignature(const NeuralNetwork& network) {
  neurons_.reserve(network.neurons.size());
  connections_.reserve(network.connections.size());
  AppendNetwork(network, neurons_, connections_);
}

CreatureSignature::CreatureSignature(const Genome& genome) {
  std::size_t neuron_count = genome.brain.neurons.size();
  std::size_t connection_count = genome.brain.connections.size();
  for (const MorphNode& n : genome.nodes) {
    neuron_count += n.network.neurons.size();
    connection_count += n.network.connections.size();
  }
  neurons.reserve(neuron_count);
  neural_connections.reserve(connection_count);
  brain = AppendNetwork(genome.brain, neurons, neural_connections);
  nodes.reserve(genome.nodes.size());
  for (const MorphNode& n : genome.nodes) {
    nodes.push_back(Node{n.marking, n.size.prod(), n.joint, n.recursive_limit,
                         AppendNetwork(n.network, neurons, neural_connections)});
  }
  std::sort(nodes.begin(), nodes.end(),
            [](const Node& x, const Node& y) { return x.marking < y.marking; });
  connections.reserve(genome.connections.size());
  for (const MorphConnection& c : genome.connections) {
    const int target = genome.FindNode(c.target);
    connections.push_back(Connection{c, target >= 0 ? genome.nodes[target].recursive_limit : 1});
  }
  std::sort(connections.begin(), connections.end(), [](const Connection& x, const Connection& y) {
    return x.connection.marking < y.connection.marking;
  });
}

NetworkSignature CreatureSignature::Network(const Range& range) const {
  return {std::span(neurons).subspan(range.neuron_begin, range.neuron_end - range.neuron_begin),
          std::span(neural_connections)
              .subspan(range.connection_begin, range.connection_end - range.connection_begin)};
}

double NetworkDistance(const NetworkSignature& a, const NetworkSignature& b,
                       const DistanceParameters& params, double max_weight) {
  // Neurons: unmatched count 1, matched pairs 1 when their transfer functions differ.
  double node_sum = 0.0;
  int nodes = 0;
  Walk(
      a.neurons, b.neurons, [](const auto& n) { return n.first; },
      [&](const auto&) { node_sum += 1.0, ++nodes; }, [&](const auto&) { node_sum += 1.0, ++nodes; },
      [&](const auto& x, const auto& y) {
        node_sum += x.second != y.second ? 1.0 : 0.0;
        ++nodes;
      });
  // Connections: unmatched count 1; matched pairs by weight, and by disabled flag with 1 - s.
  const double s = params.network_s;
  double connection_sum = 0.0;
  int connections = 0;
  Walk(
      a.connections, b.connections, [](const auto& c) { return c.key; },
      [&](const auto&) { connection_sum += 1.0, ++connections; },
      [&](const auto&) { connection_sum += 1.0, ++connections; },
      [&](const auto& x, const auto& y) {
        connection_sum += (x.enabled == y.enabled ? 0.0 : 1.0 - s) +
                          s * std::abs(x.weight - y.weight) / (2.0 * max_weight);
        ++connections;
      });
  // Small networks are measured against N_max and C_max.
  const double t = params.network_t;
  const double denominator = t * std::max(nodes, params.network_n_max) +
                             (1.0 - t) * std::max(connections, params.network_c_max);
  if (denominator <= 0.0) return 0.0;
  return std::min(1.0, (t * node_sum + (1.0 - t) * connection_sum) / denominator);
}

double NetworkDistance(const NeuralNetwork& a, const NeuralNetwork& b,
                       const DistanceParameters& params, double max_weight) {
  return NetworkDistance(OwnNetworkSignature(a).view(), OwnNetworkSignature(b).view(), params,
                         max_weight);
}

double CreatureDistance(const CreatureSignature& a, const CreatureSignature& b,
                        const DistanceParameters& params, const GenomeLimits& limits) {
  const double max_weight = limits.max_weight;
  const double r_max = std::max(1, limits.max_recursive_limit - 1);
  const double scale_range = std::max(1e-12, limits.max_scale - limits.min_scale);

  // delta_n of matched nodes; the brains are one more matched pair, by their networks alone.
  double node_sum = NetworkDistance(a.Network(a.brain), b.Network(b.brain), params, max_weight);
  int nodes = 1;
  Walk(
      a.nodes, b.nodes, [](const auto& n) { return n.marking; },
      [&](const auto&) { node_sum += 1.0, ++nodes; }, [&](const auto&) { node_sum += 1.0, ++nodes; },
      [&](const CreatureSignature::Node& x, const CreatureSignature::Node& y) {
        const double shape = std::abs(x.volume - y.volume) / std::max(x.volume, y.volume);
        const double joint = x.joint == y.joint ? 0.0 : 1.0;
        const double structure = std::abs(x.recursive_limit - y.recursive_limit) / r_max;
        const double controller =
            NetworkDistance(a.Network(x.network), b.Network(y.network), params, max_weight);
        node_sum += (params.w_p * structure + params.w_m * shape + params.w_m * joint +
                     params.w_c * controller) /
                    (params.w_p + 2.0 * params.w_m + params.w_c);
        ++nodes;
      });
  // delta_c of matched connections: eight morphological terms (both anchors, three rotation
  // angles, scale) and five structural ones (terminal flag, the child node's recursive limit,
  // three reflection flags), each in [0, 1].
  double connection_sum = 0.0;
  int connections = 0;
  Walk(
      a.connections, b.connections, [](const auto& c) { return c.connection.marking; },
      [&](const auto&) { connection_sum += 1.0, ++connections; },
      [&](const auto&) { connection_sum += 1.0, ++connections; },
      [&](const CreatureSignature::Connection& cx, const CreatureSignature::Connection& cy) {
        const MorphConnection& x = cx.connection;
        const MorphConnection& y = cy.connection;
        double morph = AngleDifference(x.parent_anchor.alpha, y.parent_anchor.alpha) / kPi +
                       std::abs(x.parent_anchor.beta - y.parent_anchor.beta) / kPi +
                       AngleDifference(x.child_anchor.alpha, y.child_anchor.alpha) / kPi +
                       std::abs(x.child_anchor.beta - y.child_anchor.beta) / kPi +
                       std::abs(x.scale - y.scale) / scale_range;
        for (int i = 0; i < 3; ++i) morph += AngleDifference(x.rotation[i], y.rotation[i]) / kPi;
        double structure = (x.terminal != y.terminal ? 1.0 : 0.0) +
                           std::abs(cx.target_recursive_limit - cy.target_recursive_limit) / r_max;
        for (int i = 0; i < 3; ++i) structure += x.reflect[i] != y.reflect[i] ? 1.0 : 0.0;
        connection_sum += (params.w_m * morph + params.w_p * structure) /
                          (8.0 * params.w_m + 5.0 * params.w_p);
        ++connections;
      });
  const double t = params.creature_t;
  const double denominator = t * std::max(nodes, params.creature_n_max) +
                             (1.0 - t) * std::max(connections, params.creature_c_max);
  if (denominator <= 0.0) return 0.0;
  return std::min(1.0, (t * node_sum + (1.0 - t) * connection_sum) / denominator);
}

double CreatureDistance(const Genome& a, const Genome& b, const DistanceParameters& params,
                        const GenomeLimits& limits) {
  return CreatureDistance(CreatureSignature(a), CreatureSignature(b), params, limits);
}

CompatibilityMap MapCompatibility(const std::vector<Genome>& genomes,
                                  const std::vector<int>& species,
                                  const DistanceParameters& params, const GenomeLimits& limits,
                                  int max_individuals) {
  CompatibilityMap map;
  const int n = static_cast<int>(std::min(genomes.size(), species.size()));
  map.population = n;
  // Species in the order they first appear; members in population order.
  std::vector<int> first_seen;
  for (int i = 0; i < n; ++i) {
    if (std::find(first_seen.begin(), first_seen.end(), species[i]) == first_seen.end()) {
      first_seen.push_back(species[i]);
    }
  }
  std::vector<int> ordered;
  for (const int s : first_seen) {
    for (int i = 0; i < n; ++i) {
      if (species[i] == s) ordered.push_back(i);
    }
  }
  const int rows = std::clamp(max_individuals, 0, n);
  if (rows < n) {
    // Evenly spaced rows; then every species without one takes a row of the species with the
    // most (while that one keeps two or more), for its first member.
    std::vector<int> chosen;
    for (int r = 0; r < rows; ++r) chosen.push_back(static_cast<int>((static_cast<long>(r) * n) / rows));
    for (const int s : first_seen) {
      const auto has = [&](int row) { return species[ordered[row]] == s; };
      if (std::any_of(chosen.begin(), chosen.end(), has)) continue;
      std::map<int, int> count;
      for (const int row : chosen) ++count[species[ordered[row]]];
      int give = -1;
      for (int k = 0; k < rows; ++k) {
        if (count[species[ordered[chosen[k]]]] < 2) continue;
        if (give < 0 || count[species[ordered[chosen[k]]]] > count[species[ordered[chosen[give]]]]) give = k;
      }
      if (give < 0) break;
      int row = 0;
      while (!has(row)) ++row;
      chosen[give] = row;
      std::sort(chosen.begin(), chosen.end());
    }
    std::vector<int> sampled;
    for (const int row : chosen) sampled.push_back(ordered[row]);
    ordered = std::move(sampled);
  }
  std::vector<CreatureSignature> signatures;
  for (const int i : ordered) {
    map.individual.push_back(i);
    map.species.push_back(species[i]);
    signatures.emplace_back(genomes[i]);
  }
  const std::size_t m = ordered.size();
  map.distance.assign(m * m, 0.0);
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = a + 1; b < m; ++b) {
      const double d = CreatureDistance(signatures[a], signatures[b], params, limits);
      map.distance[a * m + b] = map.distance[b * m + a] = d;
    }
  }
  return map;
}

}  // namespace ero

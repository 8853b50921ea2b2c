#include "common/genome/genome_validation.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>

namespace ero {
namespace {

// Paths are only formatted when a rule is broken: validation runs on every new genotype.
Status Invalid(std::string_view path, std::string_view message) {
  return InvalidArgumentError(fmt::format("{}: {}", path, message));
}

bool InRange(double value, double lo, double hi) { return value >= lo && value <= hi; }

std::string RangeError(double lo, double hi, double value) {
  return fmt::format("must be in [{:g}, {:g}], got {:g}", lo, hi, value);
}

std::string EndpointText(const Endpoint& e) {
  if (e.kind == EndpointKind::kNeuron) return fmt::format("neuron {}", e.index);
  return fmt::format("{}[{}]", EndpointKindName(e.kind), e.index);
}

// The vectors one network's validation needs, kept from one network to the next: a genome's
// networks are validated with one set, so that validating every new genotype allocates little.
// A connection's (source, target, input): two connections with the same are one too many.
using ConnectionKey = std::tuple<Endpoint, Endpoint, std::uint32_t>;

struct Scratch {
  std::vector<std::pair<std::uint32_t, int>> neurons;  // (marking, index), sorted
  std::vector<std::pair<ConnectionKey, std::size_t>> keys;  // with the connection's index
  std::vector<int> enabled_in, enabled_out, indegree, ready;
  std::vector<std::pair<int, int>> edges;
  std::vector<std::size_t> first;
};

// Neuron index by marking, sorted for lookup (in the scratch's storage).
class NeuronIndex {
 public:
  NeuronIndex(const NeuralNetwork& network, std::vector<std::pair<std::uint32_t, int>>& storage)
      : entries_(storage) {
    entries_.clear();
    for (std::size_t i = 0; i < network.neurons.size(); ++i) {
      entries_.emplace_back(network.neurons[i].marking, static_cast<int>(i));
    }
    std::sort(entries_.begin(), entries_.end());
  }
  // The first marking used twice, if any.
  const std::pair<std::uint32_t, int>* Duplicate() const {
    for (std::size_t i = 1; i < entries_.size(); ++i) {
      if (entries_[i].first == entries_[i - 1].first) {
        return entries_[i].second > entries_[i - 1].second ? &entries_[i] : &entries_[i - 1];
      }
    }
    return nullptr;
  }
  // Index of the neuron with `marking`, or -1.
  int Find(std::uint32_t marking) const {
    const auto it = std::lower_bound(entries_.begin(), entries_.end(),
                                     std::pair<std::uint32_t, int>{marking, -1});
    return it != entries_.end() && it->first == marking ? it->second : -1;
  }

 private:
  std::vector<std::pair<std::uint32_t, int>>& entries_;
};

// A network's path in the genome, made only when a rule is broken (a lambda of one index fits
// std::function's own storage: no allocation either).
using PathOf = std::function<std::string()>;

// The problem with one end of a connection, or an empty string: a port valid for this
// network, or an existing neuron.
std::string EndpointProblem(const NeuronIndex& neurons, const Endpoint& e, bool is_source,
                            bool brain, bool* index_field) {
  *index_field = false;
  if (e.kind == EndpointKind::kNeuron) {
    if (neurons.Find(e.index) < 0) {
      return fmt::format("refers to neuron {}, which this network lacks", e.index);
    }
    return {};
  }
  const bool allowed = is_source ? IsInputPort(e.kind, brain) : IsOutputPort(e.kind, brain);
  if (!allowed) {
    return fmt::format("{} cannot be a connection {} in {}", EndpointKindName(e.kind),
                       is_source ? "source" : "target", brain ? "the brain" : "a local network");
  }
  const int count = PortCount(e.kind);
  if (e.index >= static_cast<std::uint32_t>(count)) {
    *index_field = true;
    return fmt::format("must be below {} for {}, got {}", count, EndpointKindName(e.kind), e.index);
  }
  return {};
}

// Feed-forward check (2.2.2): Kahn's algorithm over the neuron-to-neuron connections.
Status CheckAcyclic(const NeuralNetwork& network, const NeuronIndex& index, const PathOf& path,
                    Scratch& scratch) {
  const std::size_t n = network.neurons.size();
  std::vector<int>& indegree = scratch.indegree;
  indegree.assign(n, 0);
  // The neuron-to-neuron edges by source, in one array (first[s] .. first[s + 1]).
  std::vector<std::pair<int, int>>& edges = scratch.edges;
  edges.clear();
  for (const auto& c : network.connections) {
    if (c.source.kind != EndpointKind::kNeuron || c.target.kind != EndpointKind::kNeuron) continue;
    edges.emplace_back(index.Find(c.source.index), index.Find(c.target.index));
    ++indegree[static_cast<std::size_t>(edges.back().second)];
  }
  std::sort(edges.begin(), edges.end());
  std::vector<std::size_t>& first = scratch.first;
  first.assign(n + 1, 0);
  for (const auto& [s, t] : edges) ++first[static_cast<std::size_t>(s) + 1];
  for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  std::vector<int>& ready = scratch.ready;
  ready.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (indegree[i] == 0) ready.push_back(static_cast<int>(i));
  }
  std::size_t visited = 0;
  while (!ready.empty()) {
    const int i = ready.back();
    ready.pop_back();
    ++visited;
    const std::size_t from = static_cast<std::size_t>(i);
    for (std::size_t k = first[from]; k < first[from + 1]; ++k) {
      const int t = edges[k].second;
      if (--indegree[static_cast<std::size_t>(t)] == 0) ready.push_back(t);
    }
  }
  if (visited == n) return Status::Ok();
  for (std::size_t i = 0; i < n; ++i) {
    if (indegree[i] > 0) {
      return Invalid(path(), fmt::format("neuron {} is on a cycle; only feed-forward networks are "
                                       "allowed",
                                       network.neurons[i].marking));
    }
  }
  return Status::Ok();
}

Status CheckNetwork(const NeuralNetwork& network, bool brain, const GenomeLimits& limits,
                    const PathOf& path, Scratch& scratch) {
  if (network.neurons.size() > static_cast<std::size_t>(limits.max_neurons)) {
    return Invalid(fmt::format("{}.neurons", path()), fmt::format("at most {} neurons, got {}",
                                                                limits.max_neurons,
                                                                network.neurons.size()));
  }
  if (network.connections.size() > static_cast<std::size_t>(limits.max_neural_connections)) {
    return Invalid(fmt::format("{}.connections", path()),
                   fmt::format("at most {} connections, got {}", limits.max_neural_connections,
                               network.connections.size()));
  }

  // Neurons: unique markings, biases in range.
  const NeuronIndex index(network, scratch.neurons);
  if (const auto* dup = index.Duplicate()) {
    return Invalid(fmt::format("{}.neurons[{}].marking", path(), dup->second),
                   fmt::format("marking {} is used twice in this network", dup->first));
  }
  for (std::size_t i = 0; i < network.neurons.size(); ++i) {
    const double bias = network.neurons[i].bias;
    if (!InRange(bias, -limits.max_bias, limits.max_bias)) {
      return Invalid(fmt::format("{}.neurons[{}].bias", path(), i),
                     RangeError(-limits.max_bias, limits.max_bias, bias));
    }
  }

  // Connections: valid ends, one input per function, weights in range, no duplicates.
  auto& keys = scratch.keys;
  keys.clear();
  std::vector<int>& enabled_in = scratch.enabled_in;
  std::vector<int>& enabled_out = scratch.enabled_out;
  enabled_in.assign(network.neurons.size(), 0);
  enabled_out.assign(network.neurons.size(), 0);
  for (std::size_t i = 0; i < network.connections.size(); ++i) {
    const NeuralConnection& c = network.connections[i];
    auto at = [&](std::string_view field) {
      return fmt::format("{}.connections[{}]{}", path(), i, field);
    };
    bool index_field = false;
    std::string problem = EndpointProblem(index, c.source, true, brain, &index_field);
    if (!problem.empty()) return Invalid(at(index_field ? ".source.index" : ".source"), problem);
    problem = EndpointProblem(index, c.target, false, brain, &index_field);
    if (!problem.empty()) return Invalid(at(index_field ? ".target.index" : ".target"), problem);
    if (c.input != 0) {
      return Invalid(at(".input"), fmt::format("must be 0 (every transfer function has one "
                                               "input), got {}",
                                               c.input));
    }
    if (c.source == c.target) {
      return Invalid(at(""), fmt::format("connects {} to itself", EndpointText(c.source)));
    }
    if (!InRange(c.weight, -limits.max_weight, limits.max_weight)) {
      return Invalid(at(".weight"), RangeError(-limits.max_weight, limits.max_weight, c.weight));
    }
    keys.emplace_back(ConnectionKey{c.source, c.target, c.input}, i);
    if (c.enabled) {
      if (c.source.kind == EndpointKind::kNeuron) ++enabled_out[index.Find(c.source.index)];
      if (c.target.kind == EndpointKind::kNeuron) ++enabled_in[index.Find(c.target.index)];
    }
  }
  // Most networks have a few connections: compared pairwise, they are sorted (for the error's
  // choice of connection) only when two are the same.
  constexpr std::size_t kPairwise = 32;
  bool twice = keys.size() > kPairwise;
  for (std::size_t k = 1; k < keys.size() && !twice; ++k) {
    for (std::size_t j = 0; j < k && !twice; ++j) twice = keys[j].first == keys[k].first;
  }
  if (twice) std::sort(keys.begin(), keys.end());
  for (std::size_t k = 1; twice && k < keys.size(); ++k) {
    if (keys[k].first == keys[k - 1].first) {
      const std::size_t i = std::max(keys[k].second, keys[k - 1].second);
      const NeuralConnection& c = network.connections[i];
      return Invalid(fmt::format("{}.connections[{}]", path(), i),
                     fmt::format("a second connection from {} to {}", EndpointText(c.source),
                                 EndpointText(c.target)));
    }
  }

  ERO_RETURN_IF_ERROR(CheckAcyclic(network, index, path, scratch));

  // Every neuron keeps the signal flowing: one enabled connection in and one out (2.2.2).
  for (std::size_t i = 0; i < network.neurons.size(); ++i) {
    const std::uint32_t m = network.neurons[i].marking;
    if (enabled_in[i] == 0) {
      return Invalid(fmt::format("{}.neurons[{}]", path(), i),
                     fmt::format("neuron {} has no enabled incoming connection", m));
    }
    if (enabled_out[i] == 0) {
      return Invalid(fmt::format("{}.neurons[{}]", path(), i),
                     fmt::format("neuron {} has no enabled outgoing connection", m));
    }
  }
  return Status::Ok();
}

}  // namespace

Status ValidateNetwork(const NeuralNetwork& network, bool brain, const GenomeLimits& limits,
                       std::string_view path) {
  Scratch scratch;
  return CheckNetwork(network, brain, limits, [path] { return std::string(path); }, scratch);
}

Status ValidateGenome(const Genome& genome, const GenomeLimits& limits) {
  if (genome.nodes.empty()) return Invalid("nodes", "a genome needs at least one node");
  if (genome.nodes.size() > static_cast<std::size_t>(limits.max_nodes)) {
    return Invalid("nodes", fmt::format("at most {} nodes, got {}", limits.max_nodes,
                                        genome.nodes.size()));
  }
  if (genome.connections.size() > static_cast<std::size_t>(limits.max_connections)) {
    return Invalid("connections", fmt::format("at most {} connections, got {}",
                                              limits.max_connections, genome.connections.size()));
  }

  // Nodes.
  std::vector<std::uint32_t> node_markings;
  static constexpr const char* kAxes[] = {"x", "y", "z"};
  for (std::size_t i = 0; i < genome.nodes.size(); ++i) {
    const MorphNode& node = genome.nodes[i];
    if (std::find(node_markings.begin(), node_markings.end(), node.marking) !=
        node_markings.end()) {
      return Invalid(fmt::format("nodes[{}].marking", i),
                     fmt::format("node marking {} is used twice", node.marking));
    }
    node_markings.push_back(node.marking);
    for (int a = 0; a < 3; ++a) {
      const double side = node.size[a];
      if (!(side > 0.0 && side <= limits.max_side)) {
        return Invalid(fmt::format("nodes[{}].size.{}", i, kAxes[a]),
                       fmt::format("must be in (0, {:g}], got {:g}", limits.max_side, side));
      }
    }
    const double volume = node.size.prod();
    if (volume < limits.min_volume) {
      return Invalid(fmt::format("nodes[{}].size", i),
                     fmt::format("volume must be at least {:g}, got {:g}", limits.min_volume,
                                 volume));
    }
    if (node.recursive_limit < 1 || node.recursive_limit > limits.max_recursive_limit) {
      return Invalid(fmt::format("nodes[{}].recursive_limit", i),
                     fmt::format("must be in [1, {}], got {}", limits.max_recursive_limit,
                                 node.recursive_limit));
    }
  }
  Scratch scratch;
  for (std::size_t i = 0; i < genome.nodes.size(); ++i) {
    ERO_RETURN_IF_ERROR(CheckNetwork(genome.nodes[i].network, false, limits,
                                     [i] { return fmt::format("nodes[{}].network", i); }, scratch));
  }
  if (genome.FindNode(genome.root) < 0) {
    return Invalid("root", fmt::format("no node has marking {}", genome.root));
  }

  // Connections.
  std::vector<std::uint32_t> connection_markings;
  for (std::size_t i = 0; i < genome.connections.size(); ++i) {
    const MorphConnection& c = genome.connections[i];
    auto at = [&](std::string_view field) { return fmt::format("connections[{}]{}", i, field); };
    if (std::find(connection_markings.begin(), connection_markings.end(), c.marking) !=
        connection_markings.end()) {
      return Invalid(at(".marking"), fmt::format("connection marking {} is used twice", c.marking));
    }
    connection_markings.push_back(c.marking);
    if (genome.FindNode(c.source) < 0) {
      return Invalid(at(".source"), fmt::format("no node has marking {}", c.source));
    }
    if (genome.FindNode(c.target) < 0) {
      return Invalid(at(".target"), fmt::format("no node has marking {}", c.target));
    }
    const std::pair<const AnchorAngles*, const char*> anchors[] = {
        {&c.parent_anchor, ".parent_anchor"}, {&c.child_anchor, ".child_anchor"}};
    for (const auto& [anchor, name] : anchors) {
      if (!InRange(anchor->alpha, 0.0, 2.0 * std::numbers::pi)) {
        return Invalid(at(fmt::format("{}.alpha", name)),
                       RangeError(0.0, 2.0 * std::numbers::pi, anchor->alpha));
      }
      if (!InRange(anchor->beta, -std::numbers::pi / 2.0, std::numbers::pi / 2.0)) {
        return Invalid(at(fmt::format("{}.beta", name)),
                       RangeError(-std::numbers::pi / 2.0, std::numbers::pi / 2.0, anchor->beta));
      }
    }
    for (int a = 0; a < 3; ++a) {
      if (!InRange(c.rotation[a], -limits.max_rotation, limits.max_rotation)) {
        return Invalid(at(fmt::format(".rotation.{}", kAxes[a])),
                       RangeError(-limits.max_rotation, limits.max_rotation, c.rotation[a]));
      }
    }
    if (!InRange(c.scale, limits.min_scale, limits.max_scale)) {
      return Invalid(at(".scale"), RangeError(limits.min_scale, limits.max_scale, c.scale));
    }
  }

  return CheckNetwork(genome.brain, true, limits, [] { return std::string("brain"); }, scratch);
}

}  // namespace ero

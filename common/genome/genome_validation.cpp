#include "genome/genome_validation.h"

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <tuple>

#include <fmt/format.h>

namespace ero {
namespace {

Status Invalid(std::string_view path, std::string_view message) {
  return InvalidArgumentError(fmt::format("{}: {}", path, message));
}

// OK when lo <= value <= hi and value is finite.
Status CheckRange(std::string_view path, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    return Invalid(path, fmt::format("must be in [{:g}, {:g}], got {:g}", lo, hi, value));
  }
  return Status::Ok();
}

std::string EndpointText(const Endpoint& e) {
  if (e.kind == EndpointKind::kNeuron) return fmt::format("neuron {}", e.index);
  return fmt::format("{}[{}]", EndpointKindName(e.kind), e.index);
}

// Checks one end of a connection: a port valid for this network, or an existing neuron.
Status CheckEndpoint(const NeuralNetwork& network, const Endpoint& e, bool is_source,
                           bool brain, std::string_view path) {
  if (e.kind == EndpointKind::kNeuron) {
    if (network.FindNeuron(e.index) < 0) {
      return Invalid(path, fmt::format("refers to neuron {}, which this network lacks", e.index));
    }
    return Status::Ok();
  }
  const bool allowed = is_source ? IsInputPort(e.kind, brain) : IsOutputPort(e.kind, brain);
  if (!allowed) {
    return Invalid(path, fmt::format("{} cannot be a connection {} in {}", EndpointKindName(e.kind), is_source ? "source" : "target", brain ? "the brain" : "a local network"));
  }
  const int count = PortCount(e.kind);
  if (e.index >= static_cast<std::uint32_t>(count)) {
    return Invalid(fmt::format("{}.index", path),
                   fmt::format("must be below {} for {}, got {}", count,
                                   EndpointKindName(e.kind), e.index));
  }
  return Status::Ok();
}

// Feed-forward check (2.2.2): Kahn's algorithm over the neuron-to-neuron connections.
Status CheckAcyclic(const NeuralNetwork& network, std::string_view path) {
  const std::size_t n = network.neurons.size();
  std::vector<int> indegree(n, 0);
  std::vector<std::vector<int>> out(n);
  for (const auto& c : network.connections) {
    if (c.source.kind != EndpointKind::kNeuron || c.target.kind != EndpointKind::kNeuron) continue;
    const int s = network.FindNeuron(c.source.index);
    const int t = network.FindNeuron(c.target.index);
    out[s].push_back(t);
    ++indegree[t];
  }
  std::vector<int> ready;
  for (std::size_t i = 0; i < n; ++i) {
    if (indegree[i] == 0) ready.push_back(static_cast<int>(i));
  }
  std::size_t visited = 0;
  while (!ready.empty()) {
    const int i = ready.back();
    ready.pop_back();
    ++visited;
    for (int t : out[i]) {
      if (--indegree[t] == 0) ready.push_back(t);
    }
  }
  if (visited != n) {
    for (std::size_t i = 0; i < n; ++i) {
      if (indegree[i] > 0) {
        return Invalid(path, fmt::format("neuron {} is on a cycle; only feed-forward networks are allowed", network.neurons[i].marking));
      }
    }
  }
  return Status::Ok();
}

}  // namespace

Status ValidateNetwork(const NeuralNetwork& network, bool brain, const GenomeLimits& limits,
                             std::string_view path) {
  if (network.neurons.size() > static_cast<std::size_t>(limits.max_neurons)) {
    return Invalid(fmt::format("{}.neurons", path),
                   fmt::format("at most {} neurons, got {}", limits.max_neurons,
                                   network.neurons.size()));
  }
  if (network.connections.size() > static_cast<std::size_t>(limits.max_neural_connections)) {
    return Invalid(fmt::format("{}.connections", path),
                   fmt::format("at most {} connections, got {}", limits.max_neural_connections,
                                   network.connections.size()));
  }

  // Neurons: unique markings, biases in range.
  std::set<std::uint32_t> markings;
  for (std::size_t i = 0; i < network.neurons.size(); ++i) {
    const Neuron& neuron = network.neurons[i];
    const std::string neuron_path = fmt::format("{}.neurons[{}]", path, i);
    if (!markings.insert(neuron.marking).second) {
      return Invalid(fmt::format("{}.marking", neuron_path),
                     fmt::format("marking {} is used twice in this network", neuron.marking));
    }
    if (Status s = CheckRange(fmt::format("{}.bias", neuron_path), neuron.bias,
                                    -limits.max_bias, limits.max_bias);
        !s.ok()) {
      return s;
    }
  }

  // Connections: valid ends, one input per function, weights in range, no duplicates.
  std::set<std::tuple<Endpoint, Endpoint, std::uint32_t>> seen;
  std::map<std::uint32_t, int> enabled_in;
  std::map<std::uint32_t, int> enabled_out;
  for (std::size_t i = 0; i < network.connections.size(); ++i) {
    const NeuralConnection& c = network.connections[i];
    const std::string conn_path = fmt::format("{}.connections[{}]", path, i);
    if (Status s =
            CheckEndpoint(network, c.source, true, brain, fmt::format("{}.source", conn_path));
        !s.ok()) {
      return s;
    }
    if (Status s =
            CheckEndpoint(network, c.target, false, brain, fmt::format("{}.target", conn_path));
        !s.ok()) {
      return s;
    }
    if (c.input != 0) {
      return Invalid(fmt::format("{}.input", conn_path),
                     fmt::format("must be 0 (every transfer function has one input), got {}",
                                     c.input));
    }
    if (c.source == c.target) {
      return Invalid(conn_path, fmt::format("connects {} to itself", EndpointText(c.source)));
    }
    if (Status s = CheckRange(fmt::format("{}.weight", conn_path), c.weight,
                                    -limits.max_weight, limits.max_weight);
        !s.ok()) {
      return s;
    }
    if (!seen.emplace(c.source, c.target, c.input).second) {
      return Invalid(conn_path, fmt::format("a second connection from {} to {}", EndpointText(c.source), EndpointText(c.target)));
    }
    if (c.enabled) {
      if (c.source.kind == EndpointKind::kNeuron) ++enabled_out[c.source.index];
      if (c.target.kind == EndpointKind::kNeuron) ++enabled_in[c.target.index];
    }
  }

  if (Status s = CheckAcyclic(network, path); !s.ok()) return s;

  // Every neuron keeps the signal flowing: one enabled connection in and one out (2.2.2).
  for (std::size_t i = 0; i < network.neurons.size(); ++i) {
    const std::uint32_t m = network.neurons[i].marking;
    const std::string neuron_path = fmt::format("{}.neurons[{}]", path, i);
    if (enabled_in[m] == 0) {
      return Invalid(neuron_path, fmt::format("neuron {} has no enabled incoming connection", m));
    }
    if (enabled_out[m] == 0) {
      return Invalid(neuron_path, fmt::format("neuron {} has no enabled outgoing connection", m));
    }
  }
  return Status::Ok();
}

Status ValidateGenome(const Genome& genome, const GenomeLimits& limits) {
  if (genome.nodes.empty()) return Invalid("nodes", "a genome needs at least one node");
  if (genome.nodes.size() > static_cast<std::size_t>(limits.max_nodes)) {
    return Invalid("nodes", fmt::format("at most {} nodes, got {}", limits.max_nodes,
                                            genome.nodes.size()));
  }
  if (genome.connections.size() > static_cast<std::size_t>(limits.max_connections)) {
    return Invalid("connections", fmt::format("at most {} connections, got {}",
                                                  limits.max_connections,
                                                  genome.connections.size()));
  }

  // Nodes.
  std::set<std::uint32_t> node_markings;
  for (std::size_t i = 0; i < genome.nodes.size(); ++i) {
    const MorphNode& node = genome.nodes[i];
    const std::string path = fmt::format("nodes[{}]", i);
    if (!node_markings.insert(node.marking).second) {
      return Invalid(fmt::format("{}.marking", path),
                     fmt::format("node marking {} is used twice", node.marking));
    }
    static constexpr const char* kAxes[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      const double side = node.size[a];
      if (!std::isfinite(side) || side <= 0.0 || side > limits.max_side) {
        return Invalid(fmt::format("{}.size.{}", path, kAxes[a]),
                       fmt::format("must be in (0, {:g}], got {:g}", limits.max_side, side));
      }
    }
    const double volume = node.size.prod();
    if (volume < limits.min_volume) {
      return Invalid(fmt::format("{}.size", path),
                     fmt::format("volume must be at least {:g}, got {:g}", limits.min_volume,
                                     volume));
    }
    if (node.recursive_limit < 1 || node.recursive_limit > limits.max_recursive_limit) {
      return Invalid(fmt::format("{}.recursive_limit", path),
                     fmt::format("must be in [1, {}], got {}", limits.max_recursive_limit,
                                     node.recursive_limit));
    }
    if (Status s =
            ValidateNetwork(node.network, false, limits, fmt::format("{}.network", path));
        !s.ok()) {
      return s;
    }
  }
  if (genome.FindNode(genome.root) < 0) {
    return Invalid("root", fmt::format("no node has marking {}", genome.root));
  }

  // Connections.
  std::set<std::uint32_t> connection_markings;
  for (std::size_t i = 0; i < genome.connections.size(); ++i) {
    const MorphConnection& c = genome.connections[i];
    const std::string path = fmt::format("connections[{}]", i);
    if (!connection_markings.insert(c.marking).second) {
      return Invalid(fmt::format("{}.marking", path),
                     fmt::format("connection marking {} is used twice", c.marking));
    }
    if (genome.FindNode(c.source) < 0) {
      return Invalid(fmt::format("{}.source", path), fmt::format("no node has marking {}", c.source));
    }
    if (genome.FindNode(c.target) < 0) {
      return Invalid(fmt::format("{}.target", path), fmt::format("no node has marking {}", c.target));
    }
    const std::pair<const AnchorAngles*, const char*> anchors[] = {
        {&c.parent_anchor, "parent_anchor"}, {&c.child_anchor, "child_anchor"}};
    for (const auto& [anchor, name] : anchors) {
      if (Status s = CheckRange(fmt::format("{}.{}.alpha", path, name), anchor->alpha, 0.0,
                                      2.0 * std::numbers::pi);
          !s.ok()) {
        return s;
      }
      if (Status s = CheckRange(fmt::format("{}.{}.beta", path, name), anchor->beta,
                                      -std::numbers::pi / 2.0, std::numbers::pi / 2.0);
          !s.ok()) {
        return s;
      }
    }
    static constexpr const char* kAxes[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      if (Status s = CheckRange(fmt::format("{}.rotation.{}", path, kAxes[a]), c.rotation[a],
                                      -limits.max_rotation, limits.max_rotation);
          !s.ok()) {
        return s;
      }
    }
    if (Status s =
            CheckRange(fmt::format("{}.scale", path), c.scale, limits.min_scale, limits.max_scale);
        !s.ok()) {
      return s;
    }
  }

  return ValidateNetwork(genome.brain, true, limits, "brain");
}

}  // namespace ero

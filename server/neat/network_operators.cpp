#include "server/neat/network_operators.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <span>
#include <tuple>
#include <utility>
#include <vector>

namespace ero {
namespace {

// A connection's (source, target, input), each end packed into one word (its kind above its
// index): equal when the connections' ends and inputs are, and ordered as the tuple would be.
struct ConnectionKey {
  std::uint64_t source = 0, target = 0;
  std::uint32_t input = 0;
  friend auto operator<=>(const ConnectionKey&, const ConnectionKey&) = default;
};

ConnectionKey KeyOf(const NeuralConnection& c) {
  return {Packed(c.source), Packed(c.target), c.input};
}

bool HasConnection(const NeuralNetwork& network, const Endpoint& source, const Endpoint& target) {
  for (const NeuralConnection& c : network.connections) {
    if (c.source == source && c.target == target && c.input == 0) return true;
  }
  return false;
}

int EnabledInto(const NeuralNetwork& network, const Endpoint& target) {
  int n = 0;
  for (const NeuralConnection& c : network.connections) n += c.enabled && c.target == target;
  return n;
}

int EnabledOutOf(const NeuralNetwork& network, const Endpoint& source) {
  int n = 0;
  for (const NeuralConnection& c : network.connections) n += c.enabled && c.source == source;
  return n;
}

Endpoint NeuronEndpoint(const Neuron& n) { return {EndpointKind::kNeuron, n.marking}; }

// Connection sources: the input ports, then the neurons.
std::vector<Endpoint> Sources(const NeuralNetwork& network, bool brain) {
  std::vector<Endpoint> out = InputPorts(brain);
  for (const Neuron& n : network.neurons) out.push_back(NeuronEndpoint(n));
  return out;
}

// Connection targets: the neurons, then the output ports.
std::vector<Endpoint> Targets(const NeuralNetwork& network, bool brain) {
  std::vector<Endpoint> out;
  for (const Neuron& n : network.neurons) out.push_back(NeuronEndpoint(n));
  const std::vector<Endpoint> outputs = OutputPorts(brain);
  out.insert(out.end(), outputs.begin(), outputs.end());
  return out;
}

double RandomWeight(const GenomeLimits& limits, Random& rng) {
  return rng.Uniform(-limits.max_weight, limits.max_weight);
}

// Tries `trials` times to add a connection from a random source to `target` (or a random target
// when `target` is null) that is new and keeps the network feed-forward.
bool AddRandomConnection(NeuralNetwork& network, const std::vector<Endpoint>& sources,
                         const std::vector<Endpoint>& targets, const Endpoint* target,
                         int trials, const GenomeLimits& limits, Random& rng) {
  if (sources.empty() || (target == nullptr && targets.empty())) return false;
  if (network.connections.size() >= static_cast<std::size_t>(limits.max_neural_connections)) {
    return false;
  }
  for (int trial = 0; trial < trials; ++trial) {
    const Endpoint source = sources[rng.Index(sources.size())];
    const Endpoint to = target ? *target : targets[rng.Index(targets.size())];
    if (source == to || HasConnection(network, source, to) ||
        WouldCreateCycle(network, source, to)) {
      continue;
    }
    network.connections.push_back(NeuralConnection{source, to, 0, RandomWeight(limits, rng), true});
    return true;
  }
  return false;
}

TransferFunction RandomFunction(const std::vector<TransferFunction>& functions, Random& rng) {
  return functions.empty() ? TransferFunction::kSigmoid : functions[rng.Index(functions.size())];
}

}  // namespace

std::vector<Endpoint> InputPorts(bool brain) {
  std::vector<Endpoint> out = {{EndpointKind::kConstant, 0}};
  const EndpointKind local[] = {EndpointKind::kJointAngle, EndpointKind::kFromParent,
                                EndpointKind::kFromChildren, EndpointKind::kFromBrain};
  const EndpointKind central[] = {EndpointKind::kFromParts};
  for (EndpointKind kind : brain ? std::span<const EndpointKind>(central)
                                 : std::span<const EndpointKind>(local)) {
    for (int i = 0; i < PortCount(kind); ++i) out.push_back({kind, static_cast<std::uint32_t>(i)});
  }
  return out;
}

std::vector<Endpoint> OutputPorts(bool brain) {
  std::vector<Endpoint> out;
  const EndpointKind local[] = {EndpointKind::kEffector, EndpointKind::kToParent,
                                EndpointKind::kToChildren, EndpointKind::kToBrain};
  const EndpointKind central[] = {EndpointKind::kToParts};
  for (EndpointKind kind : brain ? std::span<const EndpointKind>(central)
                                 : std::span<const EndpointKind>(local)) {
    for (int i = 0; i < PortCount(kind); ++i) out.push_back({kind, static_cast<std::uint32_t>(i)});
  }
  return out;
}

bool WouldCreateCycle(const NeuralNetwork& network, const Endpoint& source, const Endpoint& target) {
  if (source.kind != EndpointKind::kNeuron || target.kind != EndpointKind::kNeuron) return false;
  if (source.index == target.index) return true;
  // A cycle closes when `source` is reachable from `target`.
  std::vector<std::uint32_t> stack = {target.index};
  std::set<std::uint32_t> seen = {target.index};
  while (!stack.empty()) {
    const std::uint32_t at = stack.back();
    stack.pop_back();
    for (const NeuralConnection& c : network.connections) {
      if (c.source.kind != EndpointKind::kNeuron || c.target.kind != EndpointKind::kNeuron ||
          c.source.index != at) {
        continue;
      }
      if (c.target.index == source.index) return true;
      if (seen.insert(c.target.index).second) stack.push_back(c.target.index);
    }
  }
  return false;
}

void PruneNetwork(NeuralNetwork& network, bool unreachable) {
  std::set<std::uint32_t> doomed;
  if (unreachable) {
    // Neurons reached from an input port through enabled connections.
    std::set<std::uint32_t> reached;
    bool grew = true;
    while (grew) {
      grew = false;
      for (const NeuralConnection& c : network.connections) {
        if (!c.enabled || c.target.kind != EndpointKind::kNeuron) continue;
        const bool from_reached =
            c.source.kind != EndpointKind::kNeuron || reached.count(c.source.index) > 0;
        if (from_reached && reached.insert(c.target.index).second) grew = true;
      }
    }
    for (const Neuron& n : network.neurons) {
      if (!reached.count(n.marking)) doomed.insert(n.marking);
    }
  }
  // Remove the doomed, then any neuron left without an enabled connection in or out; repeat.
  while (true) {
    if (!doomed.empty()) {
      std::erase_if(network.neurons, [&](const Neuron& n) { return doomed.count(n.marking) > 0; });
      std::erase_if(network.connections, [&](const NeuralConnection& c) {
        return (c.source.kind == EndpointKind::kNeuron && doomed.count(c.source.index)) ||
               (c.target.kind == EndpointKind::kNeuron && doomed.count(c.target.index));
      });
      doomed.clear();
    }
    for (const Neuron& n : network.neurons) {
      const Endpoint e = NeuronEndpoint(n);
      if (EnabledInto(network, e) == 0 || EnabledOutOf(network, e) == 0) doomed.insert(n.marking);
    }
    if (doomed.empty()) return;
  }
}

NeuralNetwork RandomNetwork(const NetworkGenerationParameters& params, const GenomeLimits& limits,
                            bool brain, MarkingCounters& markings, Random& rng) {
  NeuralNetwork network;
  // A.2.1 (1): neurons with functions from the given set.
  const int neurons = std::min(params.neuron_count, limits.max_neurons);
  for (int i = 0; i < neurons; ++i) {
    const double bias_range = std::min(1.0, limits.max_bias);
    network.neurons.push_back(Neuron{markings.NextNeuron(), RandomFunction(params.functions, rng),
                                     rng.Uniform(-bias_range, bias_range)});
  }
  // A.2.1 (2-10): every neuron and output gets, on average, `saturation` new connections.
  const std::vector<Endpoint> sources = Sources(network, brain);
  const std::vector<Endpoint> targets = Targets(network, brain);
  const double whole = std::floor(params.saturation);
  for (const Endpoint& target : targets) {
    const int count =
        static_cast<int>(whole) + (rng.Chance(params.saturation - whole) ? 1 : 0);
    for (int k = 0; k < count; ++k) {
      AddRandomConnection(network, sources, targets, &target, params.connection_trials, limits,
                          rng);
    }
  }
  // A.2.1 (11), and the invariants of 2.2.2.
  PruneNetwork(network, params.garbage_collection);
  return network;
}

void MutateNetwork(NeuralNetwork& network, const NetworkMutationParameters& params,
                   const GenomeLimits& limits, bool brain, MarkingCounters& markings,
                   Random& rng) {
  // A.2.2 (1-4): transfer functions, and biases of sigmoid neurons.
  for (Neuron& neuron : network.neurons) {
    if (rng.Chance(params.function_change_probability)) {
      neuron.function = RandomFunction(params.functions, rng);
    }
    if (neuron.function == TransferFunction::kSigmoid &&
        rng.Chance(params.bias_mutation_probability)) {
      neuron.bias = std::clamp(neuron.bias + rng.Normal(0.0, params.bias_perturbation / 2.0),
                               -limits.max_bias, limits.max_bias);
    }
  }
  // A.2.2 (5-7): weights, perturbed or replaced.
  for (NeuralConnection& c : network.connections) {
    if (!rng.Chance(params.weight_mutation_probability)) continue;
    if (rng.Chance(params.weight_replacement_probability)) {
      c.weight = RandomWeight(limits, rng);
    } else {
      c.weight = std::clamp(c.weight + rng.Normal(0.0, params.weight_perturbation / 2.0),
                            -limits.max_weight, limits.max_weight);
    }
  }
  // A.2.2 (8-13): for every neuron and output input, flip a random incoming connection's
  // disabled flag unless that would leave a neuron without an enabled connection in or out.
  std::vector<int> incoming;
  for (const Endpoint& target : Targets(network, brain)) {
    if (!rng.Chance(params.disable_flip_probability)) continue;
    incoming.clear();
    for (std::size_t i = 0; i < network.connections.size(); ++i) {
      if (network.connections[i].target == target) incoming.push_back(static_cast<int>(i));
    }
    if (incoming.empty()) continue;
    NeuralConnection& c = network.connections[incoming[rng.Index(incoming.size())]];
    if (c.enabled) {
      const bool last_in =
          c.target.kind == EndpointKind::kNeuron && EnabledInto(network, c.target) == 1;
      const bool last_out =
          c.source.kind == EndpointKind::kNeuron && EnabledOutOf(network, c.source) == 1;
      if (last_in || last_out) continue;
    }
    c.enabled = !c.enabled;
  }
  // A.2.2 (14): split an enabled connection with a new neuron; the old one is disabled.
  if (rng.Chance(params.add_neuron_probability) &&
      network.neurons.size() < static_cast<std::size_t>(limits.max_neurons) &&
      network.connections.size() + 2 <= static_cast<std::size_t>(limits.max_neural_connections)) {
    std::vector<int> enabled;
    for (std::size_t i = 0; i < network.connections.size(); ++i) {
      if (network.connections[i].enabled) enabled.push_back(static_cast<int>(i));
    }
    if (!enabled.empty()) {
      NeuralConnection& old = network.connections[enabled[rng.Index(enabled.size())]];
      old.enabled = false;
      const Neuron neuron{markings.NextNeuron(), RandomFunction(params.functions, rng), 0.0};
      const NeuralConnection in{old.source, NeuronEndpoint(neuron), 0, 1.0, true};
      const NeuralConnection out{NeuronEndpoint(neuron), old.target, 0, old.weight, true};
      network.neurons.push_back(neuron);
      network.connections.push_back(in);
      network.connections.push_back(out);
    }
  }
  // A.2.2 (15): a new connection.
  if (rng.Chance(params.add_connection_probability)) {
    AddRandomConnection(network, Sources(network, brain), Targets(network, brain), nullptr,
                        params.connection_trials, limits, rng);
  }
}

void RecombineNetworkInto(NeuralNetwork& child, const NeuralNetwork& fitter,
                          const NeuralNetwork& other, Random& rng) {
  // Matching neurons: the transfer function (with its bias) of either parent.
  for (Neuron& neuron : child.neurons) {
    const int match = other.FindNeuron(neuron.marking);
    if (match >= 0 && rng.Chance(0.5)) {
      neuron.function = other.neurons[match].function;
      neuron.bias = other.neurons[match].bias;
    }
  }
  // Matching connections: weight and disabled flag of either parent, independently. A key twice
  // in `other` (never in a valid network) matches its last connection, as a map would. This
  // runs for every network of every offspring, and evolved networks have 5-20 connections: up to
  // 32, theirs are searched from the back (predictable compares beat sorting and halving); a
  // larger network's are sorted first.
  constexpr std::size_t kScanned = 32;
  std::vector<std::pair<ConnectionKey, std::size_t>> theirs;
  if (other.connections.size() > kScanned) {
    theirs.reserve(other.connections.size());
    for (std::size_t i = 0; i < other.connections.size(); ++i) {
      theirs.emplace_back(KeyOf(other.connections[i]), i);
    }
    std::sort(theirs.begin(), theirs.end());  // equal keys by index: the last is the last
  }
  const auto by_key = [](const auto& a, const auto& b) { return a.first < b.first; };
  auto find = [&](const NeuralConnection& c) -> const NeuralConnection* {
    const ConnectionKey key = KeyOf(c);
    if (theirs.empty()) {
      for (std::size_t i = other.connections.size(); i-- > 0;) {
        if (KeyOf(other.connections[i]) == key) return &other.connections[i];
      }
      return nullptr;
    }
    const auto end = std::upper_bound(theirs.begin(), theirs.end(), std::pair{key, 0}, by_key);
    if (end == theirs.begin() || (end - 1)->first != key) return nullptr;
    return &other.connections[(end - 1)->second];
  };
  for (NeuralConnection& c : child.connections) {
    const NeuralConnection* match = find(c);
    if (match == nullptr) continue;
    if (rng.Chance(0.5)) c.weight = match->weight;
    if (rng.Chance(0.5)) c.enabled = match->enabled;
  }
  // 2.4.3: a neuron left without an enabled connection in (or out) gets back the first one that
  // the fitter parent has enabled; it always has one (2.2.2).
  for (const Neuron& neuron : child.neurons) {
    const Endpoint e = NeuronEndpoint(neuron);
    for (const bool incoming : {true, false}) {
      if ((incoming ? EnabledInto(child, e) : EnabledOutOf(child, e)) > 0) continue;
      for (std::size_t i = 0; i < child.connections.size(); ++i) {
        const NeuralConnection& c = child.connections[i];
        if ((incoming ? c.target : c.source) == e && fitter.connections[i].enabled) {
          child.connections[i].enabled = true;
          break;
        }
      }
    }
  }
}

}  // namespace ero

#include "worker/control/controller.h"

#include <algorithm>
#include <cassert>
#include <map>

#include "worker/control/transfer_function.h"

namespace ero {
namespace {

// Neuron indices of `network` in a topological order of its enabled neuron-to-neuron
// connections; among ready neurons the lowest index goes first, so the order is deterministic.
std::vector<int> TopologicalOrder(const NeuralNetwork& network) {
  const int n = static_cast<int>(network.neurons.size());
  std::vector<int> indegree(n, 0);
  std::vector<std::vector<int>> out(n);
  for (const NeuralConnection& c : network.connections) {
    if (!c.enabled || c.source.kind != EndpointKind::kNeuron ||
        c.target.kind != EndpointKind::kNeuron) {
      continue;
    }
    const int s = network.FindNeuron(c.source.index);
    const int t = network.FindNeuron(c.target.index);
    out[s].push_back(t);
    ++indegree[t];
  }
  std::vector<int> order;
  std::vector<bool> done(n, false);
  order.reserve(n);
  while (static_cast<int>(order.size()) < n) {
    int next = -1;
    for (int i = 0; i < n; ++i) {
      if (!done[i] && indegree[i] == 0) {
        next = i;
        break;
      }
    }
    assert(next >= 0 && "networks are validated to be acyclic");
    if (next < 0) break;
    done[next] = true;
    order.push_back(next);
    for (int t : out[next]) --indegree[t];
  }
  return order;
}

// The slot of a port relative to its network's first slot, or -1 for a neuron.
int PortSlot(const Endpoint& e, int neuron_count, bool brain) {
  const int i = static_cast<int>(e.index);
  const int inputs = brain ? Controller::kBrainInputs : Controller::kLocalInputs;
  const int outputs = inputs + neuron_count;
  switch (e.kind) {
    case EndpointKind::kNeuron:
      return -1;
    case EndpointKind::kConstant:
      return 0;
    case EndpointKind::kJointAngle:
      return Controller::kAngleOffset + i;
    case EndpointKind::kFromParent:
      return Controller::kFromParentOffset + i;
    case EndpointKind::kFromChildren:
      return Controller::kFromChildrenOffset + i;
    case EndpointKind::kFromBrain:
      return Controller::kFromBrainOffset + i;
    case EndpointKind::kFromParts:
      return 1 + i;
    case EndpointKind::kEffector:
      return outputs + Controller::kEffectorOffset + i;
    case EndpointKind::kToParent:
      return outputs + Controller::kToParentOffset + i;
    case EndpointKind::kToChildren:
      return outputs + Controller::kToChildrenOffset + i;
    case EndpointKind::kToBrain:
      return outputs + Controller::kToBrainOffset + i;
    case EndpointKind::kToParts:
      return outputs + i;
  }
  return -1;
}

}  // namespace

Controller::CompiledNetwork Controller::CompileNetwork(const NeuralNetwork& network, bool brain) {
  CompiledNetwork out;
  const int neuron_count = static_cast<int>(network.neurons.size());
  out.inputs = brain ? kBrainInputs : kLocalInputs;
  out.size = out.inputs + neuron_count + (brain ? kBrainOutputs : kLocalOutputs);

  // Neurons take slots in topological order; markings are looked up, never used as indices.
  const std::vector<int> order = TopologicalOrder(network);
  std::map<std::uint32_t, int> slot_of_marking;
  for (int k = 0; k < neuron_count; ++k) {
    slot_of_marking[network.neurons[order[k]].marking] = out.inputs + k;
  }
  auto slot = [&](const Endpoint& e) {
    return e.kind == EndpointKind::kNeuron ? slot_of_marking.at(e.index)
                                           : PortSlot(e, neuron_count, brain);
  };

  // The enabled connections ending at each slot, in genome order.
  std::vector<std::vector<Edge>> incoming(out.size);
  for (const NeuralConnection& c : network.connections) {
    if (c.enabled) incoming[slot(c.target)].push_back(Edge{slot(c.source), c.weight});
  }
  auto add_op = [&](int target, OpKind kind, double bias) {
    const auto& edges = incoming[target];
    if (kind == OpKind::kOutput && edges.empty()) return;  // an unconnected output stays zero
    Op op{kind, target, static_cast<int>(out.edges.size()), 0, bias, -1};
    out.edges.insert(out.edges.end(), edges.begin(), edges.end());
    op.edge_end = static_cast<int>(out.edges.size());
    if (kind == OpKind::kOscSaw || kind == OpKind::kOscWave) op.phase = out.oscillators++;
    out.ops.push_back(op);
  };
  for (int k = 0; k < neuron_count; ++k) {
    const Neuron& neuron = network.neurons[order[k]];
    const OpKind kind = neuron.function == TransferFunction::kSigmoid  ? OpKind::kSigmoid
                        : neuron.function == TransferFunction::kOscSaw ? OpKind::kOscSaw
                                                                       : OpKind::kOscWave;
    add_op(out.inputs + k, kind, neuron.bias);
  }
  for (int target = out.inputs + neuron_count; target < out.size; ++target) {
    add_op(target, OpKind::kOutput, 0.0);
  }
  return out;
}

void Controller::Instantiate(const CompiledNetwork& network, int base) {
  const int edge_base = static_cast<int>(edges_.size());
  const int phase_base = static_cast<int>(phases_.size());
  for (const Edge& e : network.edges) edges_.push_back(Edge{e.source + base, e.weight});
  for (Op op : network.ops) {
    op.target += base;
    op.edge_begin += edge_base;
    op.edge_end += edge_base;
    if (op.phase >= 0) op.phase += phase_base;
    ops_.push_back(op);
  }
  phases_.resize(phases_.size() + network.oscillators, 0.0);
}

Controller::Controller(const Genome& genome, const Phenotype& phenotype) {
  // Every genome node's network is compiled once, then laid out for each of its copies.
  std::vector<CompiledNetwork> compiled;
  compiled.reserve(genome.nodes.size());
  for (const MorphNode& node : genome.nodes) compiled.push_back(CompileNetwork(node.network, false));
  const CompiledNetwork brain = CompileNetwork(genome.brain, true);

  int slot = 0;
  parts_.resize(phenotype.parts.size());
  for (std::size_t p = 0; p < phenotype.parts.size(); ++p) {
    const CompiledNetwork& network = compiled[phenotype.parts[p].node];
    Instance& instance = parts_[p];
    instance.inputs = slot;
    instance.outputs = slot + network.size - kLocalOutputs;
    slot += network.size;
    instance.parent = phenotype.parts[p].parent;
    if (instance.parent >= 0) parts_[instance.parent].children.push_back(static_cast<int>(p));
    Instantiate(network, instance.inputs);
  }
  brain_.inputs = slot;
  brain_.outputs = slot + brain.size - kBrainOutputs;
  slot += brain.size;
  Instantiate(brain, brain_.inputs);
  values_.assign(slot, 0.0);
  Reset();
}

void Controller::GatherLinks() {
  // Cross-network inputs come from the other networks' outputs of the previous step.
  for (Instance& part : parts_) {
    for (int k = 0; k < kLinkChannels; ++k) {
      values_[part.inputs + kFromParentOffset + k] =
          part.parent >= 0 ? values_[parts_[part.parent].outputs + kToChildrenOffset + k] : 0.0;
      double sum = 0.0;
      for (int child : part.children) sum += values_[parts_[child].outputs + kToParentOffset + k];
      values_[part.inputs + kFromChildrenOffset + k] =
          part.children.empty() ? 0.0 : sum / static_cast<double>(part.children.size());
      values_[part.inputs + kFromBrainOffset + k] = values_[brain_.outputs + k];
    }
  }
  for (int k = 0; k < kLinkChannels; ++k) {
    double sum = 0.0;
    for (const Instance& part : parts_) sum += values_[part.outputs + kToBrainOffset + k];
    values_[brain_.inputs + 1 + k] = parts_.empty() ? 0.0 : sum / static_cast<double>(parts_.size());
  }
}

void Controller::Step(double dt) {
  GatherLinks();
  for (const Op& op : ops_) {
    double x = 0.0;
    for (int e = op.edge_begin; e < op.edge_end; ++e) x += edges_[e].weight * values_[edges_[e].source];
    double y = 0.0;
    switch (op.kind) {
      case OpKind::kSigmoid:
        y = Sigmoid(x, op.bias);
        break;
      case OpKind::kOscSaw:
        y = OscSaw(x, dt, phases_[op.phase]);
        break;
      case OpKind::kOscWave:
        y = OscWave(x, dt, phases_[op.phase]);
        break;
      case OpKind::kOutput:
        y = x;
        break;
    }
    // Table 2.2: every output is limited to [-1, 1].
    values_[op.target] = std::clamp(y, -1.0, 1.0);
  }
}

double Controller::part_output(int part, EndpointKind kind, int index) const {
  const Instance& instance = parts_[part];
  switch (kind) {
    case EndpointKind::kEffector:
      return values_[instance.outputs + kEffectorOffset + index];
    case EndpointKind::kToParent:
      return values_[instance.outputs + kToParentOffset + index];
    case EndpointKind::kToChildren:
      return values_[instance.outputs + kToChildrenOffset + index];
    case EndpointKind::kToBrain:
      return values_[instance.outputs + kToBrainOffset + index];
    default:
      return 0.0;
  }
}

void Controller::Reset() {
  std::fill(values_.begin(), values_.end(), 0.0);
  std::fill(phases_.begin(), phases_.end(), 0.0);
  for (const Instance& part : parts_) values_[part.inputs] = 1.0;
  values_[brain_.inputs] = 1.0;
}

}  // namespace ero

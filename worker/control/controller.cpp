#include "control/controller.h"

#include <algorithm>
#include <cassert>

#include "control/transfer_function.h"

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

}  // namespace

Controller::Controller(const Genome& genome, const Phenotype& phenotype) {
  // Lay out the value slots: every part's network, then the brain.
  int slot = 0;
  parts_.resize(phenotype.parts.size());
  for (std::size_t p = 0; p < phenotype.parts.size(); ++p) {
    Instance& instance = parts_[p];
    const NeuralNetwork& network = genome.nodes[phenotype.parts[p].node].network;
    instance.inputs = slot;
    instance.neurons = instance.inputs + kLocalInputs;
    instance.outputs = instance.neurons + static_cast<int>(network.neurons.size());
    slot = instance.outputs + kLocalOutputs;
    instance.parent = phenotype.parts[p].parent;
    if (instance.parent >= 0) parts_[instance.parent].children.push_back(static_cast<int>(p));
  }
  brain_.inputs = slot;
  brain_.neurons = brain_.inputs + kBrainInputs;
  brain_.outputs = brain_.neurons + static_cast<int>(genome.brain.neurons.size());
  slot = brain_.outputs + kBrainOutputs;
  values_.assign(slot, 0.0);

  for (std::size_t p = 0; p < phenotype.parts.size(); ++p) {
    Compile(genome.nodes[phenotype.parts[p].node].network, parts_[p], false);
  }
  Compile(genome.brain, brain_, true);
  Reset();
}

int Controller::SlotOf(const Endpoint& e, const Instance& instance, bool brain,
                       const std::vector<int>& neuron_slot) const {
  const int i = static_cast<int>(e.index);
  switch (e.kind) {
    case EndpointKind::kNeuron:
      return neuron_slot[e.index];
    case EndpointKind::kConstant:
      return instance.inputs;
    case EndpointKind::kJointAngle:
      return instance.inputs + kAngleOffset + i;
    case EndpointKind::kFromParent:
      return instance.inputs + kFromParentOffset + i;
    case EndpointKind::kFromChildren:
      return instance.inputs + kFromChildrenOffset + i;
    case EndpointKind::kFromBrain:
      return instance.inputs + kFromBrainOffset + i;
    case EndpointKind::kFromParts:
      return instance.inputs + 1 + i;
    case EndpointKind::kEffector:
      return instance.outputs + kEffectorOffset + i;
    case EndpointKind::kToParent:
      return instance.outputs + kToParentOffset + i;
    case EndpointKind::kToChildren:
      return instance.outputs + kToChildrenOffset + i;
    case EndpointKind::kToBrain:
      return instance.outputs + kToBrainOffset + i;
    case EndpointKind::kToParts:
      return instance.outputs + i;
  }
  (void)brain;
  return -1;
}

void Controller::Compile(const NeuralNetwork& network, const Instance& instance, bool brain) {
  // Neuron slots in topological order, addressed by marking through a small map.
  const std::vector<int> order = TopologicalOrder(network);
  std::uint32_t max_marking = 0;
  for (const Neuron& n : network.neurons) max_marking = std::max(max_marking, n.marking);
  std::vector<int> neuron_slot(network.neurons.empty() ? 0 : max_marking + 1, -1);
  for (std::size_t k = 0; k < order.size(); ++k) {
    neuron_slot[network.neurons[order[k]].marking] = instance.neurons + static_cast<int>(k);
  }

  // Adds the op writing `target` from the enabled connections that end at `endpoint`.
  auto add_op = [&](const Endpoint& endpoint, OpKind kind, double bias) {
    Op op{kind, SlotOf(endpoint, instance, brain, neuron_slot),
          static_cast<int>(edges_.size()), 0, bias, -1};
    for (const NeuralConnection& c : network.connections) {
      if (c.enabled && c.target == endpoint) {
        edges_.push_back(Edge{SlotOf(c.source, instance, brain, neuron_slot), c.weight});
      }
    }
    op.edge_end = static_cast<int>(edges_.size());
    if (kind == OpKind::kOscSaw || kind == OpKind::kOscWave) {
      op.phase = static_cast<int>(phases_.size());
      phases_.push_back(0.0);
    }
    if (kind == OpKind::kOutput && op.edge_begin == op.edge_end) return;  // stays zero
    ops_.push_back(op);
  };

  for (int index : order) {
    const Neuron& neuron = network.neurons[index];
    const OpKind kind = neuron.function == TransferFunction::kSigmoid  ? OpKind::kSigmoid
                        : neuron.function == TransferFunction::kOscSaw ? OpKind::kOscSaw
                                                                       : OpKind::kOscWave;
    add_op(Endpoint{EndpointKind::kNeuron, neuron.marking}, kind, neuron.bias);
  }
  const EndpointKind output_kinds_local[] = {EndpointKind::kEffector, EndpointKind::kToParent,
                                             EndpointKind::kToChildren, EndpointKind::kToBrain};
  const EndpointKind output_kinds_brain[] = {EndpointKind::kToParts};
  for (EndpointKind kind : brain ? std::span<const EndpointKind>(output_kinds_brain)
                                 : std::span<const EndpointKind>(output_kinds_local)) {
    for (int i = 0; i < PortCount(kind); ++i) {
      add_op(Endpoint{kind, static_cast<std::uint32_t>(i)}, OpKind::kOutput, 0.0);
    }
  }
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

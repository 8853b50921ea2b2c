// The distributed neural controller of a creature (thesis 2.2.2, Fig. 2.13): one copy of its
// genome node's local network in every body part, plus the brain.
//
// Each network reads its input ports, evaluates its neurons in topological order (feed-forward
// only) and writes its output ports. Signals between networks (parent <-> child, part <-> brain)
// are read from the other network's outputs of the previous step, so the order in which
// networks run does not matter and loops through the body cannot form (docs/controller.md).
//
// The model (slot layout, compiled operations) is fixed at construction; Step() allocates
// nothing. Not thread-safe: one Controller per simulation.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/genome/genome.h"
#include "common/phenotype/phenotype.h"

namespace ero {

class Controller {
 public:
  // Compiles the controller for `phenotype`, built from the valid `genome`.
  Controller(const Genome& genome, const Phenotype& phenotype);

  int part_count() const { return static_cast<int>(parts_.size()); }

  // Joint-angle sensor inputs of `part` (kMaxDegreesOfFreedom values); write before Step().
  std::span<double> joint_angles(int part) {
    return {values_.data() + parts_[part].inputs + kAngleOffset, kMaxDegreesOfFreedom};
  }

  // The joint angle last written for `part`'s DOF `dof`, in radians.
  double joint_angle(int part, int dof) const {
    return values_[parts_[part].inputs + kAngleOffset + dof];
  }

  // Propagates signals through every network once; `dt` is the step length in seconds.
  void Step(double dt);

  // Effector output of `part` for degree of freedom `dof`, in [-1, 1], after Step().
  double effector(int part, int dof) const {
    return values_[parts_[part].outputs + kEffectorOffset + dof];
  }

  // Value of an output port of a part's network (for tests and inspection).
  double part_output(int part, EndpointKind kind, int index) const;
  // Value of an output port of the brain.
  double brain_output(int index) const { return values_[brain_.outputs + index]; }

  // Back to the state at construction: outputs zero, oscillator phases zero.
  void Reset();

  // Slot layout. Input slots of a local network: constant, 3 joint angles, then K channels each from the
  // parent, the children and the brain. Outputs: 3 effectors, then K channels each to the
  // parent, the children and the brain. The brain has constant + K inputs and K outputs.
  static constexpr int kAngleOffset = 1;
  static constexpr int kFromParentOffset = kAngleOffset + kMaxDegreesOfFreedom;
  static constexpr int kFromChildrenOffset = kFromParentOffset + kLinkChannels;
  static constexpr int kFromBrainOffset = kFromChildrenOffset + kLinkChannels;
  static constexpr int kLocalInputs = kFromBrainOffset + kLinkChannels;
  static constexpr int kEffectorOffset = 0;
  static constexpr int kToParentOffset = kMaxDegreesOfFreedom;
  static constexpr int kToChildrenOffset = kToParentOffset + kLinkChannels;
  static constexpr int kToBrainOffset = kToChildrenOffset + kLinkChannels;
  static constexpr int kLocalOutputs = kToBrainOffset + kLinkChannels;
  static constexpr int kBrainInputs = 1 + kLinkChannels;
  static constexpr int kBrainOutputs = kLinkChannels;

 private:
  // Where one network instance keeps its values: inputs, neurons, outputs, contiguously.
  struct Instance {
    int inputs = 0;    // first input slot
    int outputs = 0;   // first output slot
    int parent = -1;   // parent part, or -1
    std::vector<int> children;
  };

  // One evaluated node: a neuron or an output port, fed by edges [edge_begin, edge_end).
  enum class OpKind : std::uint8_t { kSigmoid, kOscSaw, kOscWave, kOutput };
  struct Op {
    OpKind kind;
    int target;      // value slot written
    int edge_begin;
    int edge_end;
    double bias;     // sigmoid only
    int phase;       // index into phases_ for oscillators, else -1
  };
  struct Edge {
    int source;  // value slot read
    double weight;
  };

  // A network's ops and edges with slots relative to its instance's first slot.
  struct CompiledNetwork {
    int inputs = 0;  // input slots; neurons follow, then outputs
    int size = 0;    // all slots
    int oscillators = 0;
    std::vector<Op> ops;
    std::vector<Edge> edges;
  };
  static CompiledNetwork CompileNetwork(const NeuralNetwork& network, bool brain);
  // Appends the ops and edges of `network` for an instance whose first slot is `base`.
  void Instantiate(const CompiledNetwork& network, int base);
  void GatherLinks();

  std::vector<Instance> parts_;
  Instance brain_;
  std::vector<Op> ops_;
  std::vector<Edge> edges_;
  std::vector<double> values_;
  std::vector<double> phases_;
};

}  // namespace ero

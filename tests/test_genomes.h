// Small genomes built in code for the tests.
#pragma once

#include <numbers>

#include "common/genome/genome.h"

namespace ero::testing {

inline constexpr double kPi = std::numbers::pi;

inline MorphNode Box(std::uint32_t marking, double x, double y, double z,
                     JointType joint = JointType::kHinge, int recursive_limit = 1) {
  MorphNode node;
  node.marking = marking;
  node.size = {x, y, z};
  node.joint = joint;
  node.recursive_limit = recursive_limit;
  return node;
}

// A connection from the source's +x face centre to the target's -x face centre.
inline MorphConnection Chain(std::uint32_t marking, std::uint32_t source, std::uint32_t target) {
  MorphConnection c;
  c.marking = marking;
  c.source = source;
  c.target = target;
  c.parent_anchor = {0.0, 0.0};
  c.child_anchor = {kPi, 0.0};
  return c;
}

inline NeuralConnection Wire(Endpoint source, Endpoint target, double weight,
                             bool enabled = true) {
  return NeuralConnection{source, target, 0, weight, enabled};
}

inline Endpoint In(EndpointKind kind, std::uint32_t index = 0) { return {kind, index}; }
inline Endpoint Out(EndpointKind kind, std::uint32_t index = 0) { return {kind, index}; }
inline Endpoint NeuronRef(std::uint32_t marking) { return {EndpointKind::kNeuron, marking}; }

// Fig. 2.11a: root A (limit 1) joined by c to B, and B joined to itself by d (limit `b_limit`).
inline Genome Figure211(int b_limit = 4) {
  Genome g;
  g.root = 1;
  g.nodes = {Box(1, 0.6, 0.6, 0.6), Box(2, 0.4, 0.3, 0.3, JointType::kHinge, b_limit)};
  g.connections = {Chain(1, 1, 2), Chain(2, 2, 2)};
  return g;
}

// A swimmer: a body and a tail fin driven by an oscillator (1 Hz at weight 1.5).
inline Genome Flapper(double weight = 1.5) {
  Genome g;
  g.root = 1;
  g.nodes = {Box(1, 0.6, 0.3, 0.3), Box(2, 0.4, 0.4, 0.05)};
  MorphConnection c = Chain(1, 1, 2);
  c.parent_anchor = {kPi, 0.0};
  c.child_anchor = {0.0, 0.0};
  g.connections = {c};
  g.nodes[1].network.neurons = {Neuron{1, TransferFunction::kOscWave, 0.0}};
  g.nodes[1].network.connections = {Wire(In(EndpointKind::kConstant), NeuronRef(1), weight),
                                     Wire(NeuronRef(1), Out(EndpointKind::kEffector), 1.0)};
  return g;
}

}  // namespace ero::testing

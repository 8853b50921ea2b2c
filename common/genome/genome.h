// The creature genotype (thesis 2.2.1, 2.2.2) as plain values for the evolution and simulation
// cores. ero.v1.Genome (proto/ero/v1/genome.proto) is its file and wire form; genome_proto.h
// converts between the two and ValidateGenome (genome_validation.h) checks every rule.
//
// A Genome is a value: copy it freely. It is not synchronised; share a const Genome between
// threads, never a mutable one.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace ero {

// Table 2.1: the joint joining a part to its parent.
enum class JointType : std::uint8_t {
  kFixed,
  kHinge,
  kTwist,
  kHingeTwist,
  kTwistHinge,
  kUniversal,
  kSpherical,
};
inline constexpr int kJointTypeCount = 7;

// Table 2.1: degrees of freedom of a joint type.
int DegreesOfFreedom(JointType type);
std::string_view JointTypeName(JointType type);

// Table 2.2: neuron transfer functions.
enum class TransferFunction : std::uint8_t { kSigmoid, kOscSaw, kOscWave };
inline constexpr int kTransferFunctionCount = 3;
std::string_view TransferFunctionName(TransferFunction function);

// What a neural endpoint refers to: a neuron of the network or a controller port (2.2.2).
enum class EndpointKind : std::uint8_t {
  kNeuron,
  // Inputs.
  kConstant,      // the constant 1
  kJointAngle,    // DOF `index` of the joint to the parent, radians
  kFromParent,    // parent's kToChildren channel `index`
  kFromChildren,  // mean of the children's kToParent channel `index`
  kFromBrain,     // brain's kToParts channel `index`
  kFromParts,     // brain only: mean of all parts' kToBrain channel `index`
  // Outputs.
  kEffector,      // torque for DOF `index` of the joint to the parent
  kToParent,
  kToChildren,
  kToBrain,
  kToParts,       // brain only
};
std::string_view EndpointKindName(EndpointKind kind);

// Fixed controller interface, the same for every joint type so that networks stay valid when a
// joint type changes: three DOF ports and kLinkChannels channels per link (docs/controller.md).
inline constexpr int kMaxDegreesOfFreedom = 3;
inline constexpr int kLinkChannels = 2;

// Whether `kind` may be the source / target of a connection in a local network or the brain.
bool IsInputPort(EndpointKind kind, bool brain);
bool IsOutputPort(EndpointKind kind, bool brain);
// Number of ports of an input/output kind (DOFs or channels); 1 for kConstant.
int PortCount(EndpointKind kind);

struct Endpoint {
  EndpointKind kind = EndpointKind::kNeuron;
  std::uint32_t index = 0;  // DOF, channel, or the neuron's marking

  friend bool operator==(const Endpoint&, const Endpoint&) = default;
  friend auto operator<=>(const Endpoint&, const Endpoint&) = default;
};

// An endpoint in one word, its kind above its index: equal and ordered as the endpoints are
// (the evolution operators' keys and signatures compare connections by these).
inline std::uint64_t Packed(const Endpoint& e) {
  return (static_cast<std::uint64_t>(e.kind) << 32) | e.index;
}

struct Neuron {
  std::uint32_t marking = 0;  // historical marking (neuron counter, 2.4.4)
  TransferFunction function = TransferFunction::kSigmoid;
  double bias = 0.0;  // sigmoid only

  friend bool operator==(const Neuron&, const Neuron&) = default;
};

// Identified by (source, target, input) rather than a marking (2.4.3).
struct NeuralConnection {
  Endpoint source;
  Endpoint target;
  std::uint32_t input = 0;
  double weight = 0.0;
  bool enabled = true;

  friend bool operator==(const NeuralConnection&, const NeuralConnection&) = default;
};

struct NeuralNetwork {
  std::vector<Neuron> neurons;
  std::vector<NeuralConnection> connections;

  // Index of the neuron with `marking`, or -1.
  int FindNeuron(std::uint32_t marking) const;

  friend bool operator==(const NeuralNetwork&, const NeuralNetwork&) = default;
};

struct MorphNode {
  std::uint32_t marking = 0;  // historical marking (node counter)
  Eigen::Vector3d size{0.5, 0.5, 0.5};  // box side lengths, metres
  JointType joint = JointType::kHinge;
  int recursive_limit = 1;
  NeuralNetwork network;

  friend bool operator==(const MorphNode&, const MorphNode&) = default;
};

// Direction from a box's centre in polar coordinates (Fig. 2.12a).
struct AnchorAngles {
  double alpha = 0.0;  // [0, 2 pi]
  double beta = 0.0;   // [-pi/2, pi/2]

  friend bool operator==(const AnchorAngles&, const AnchorAngles&) = default;
};

struct MorphConnection {
  std::uint32_t marking = 0;  // historical marking (connection counter)
  std::uint32_t source = 0;   // parent node marking
  std::uint32_t target = 0;   // child node marking
  AnchorAngles parent_anchor;
  AnchorAngles child_anchor;
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();  // about n, u, v of the parent anchor
  double scale = 1.0;
  bool terminal = false;
  std::array<bool, 3> reflect{false, false, false};  // x, y, z of the parent's frame

  friend bool operator==(const MorphConnection&, const MorphConnection&) = default;
};

struct Genome {
  std::uint32_t root = 0;  // root node marking
  std::vector<MorphNode> nodes;
  std::vector<MorphConnection> connections;
  NeuralNetwork brain;

  // Index of the node with `marking`, or -1.
  int FindNode(std::uint32_t marking) const;
  // Index of the connection with `marking`, or -1.
  int FindConnection(std::uint32_t marking) const;

  friend bool operator==(const Genome&, const Genome&) = default;
};

}  // namespace ero

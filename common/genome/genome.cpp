#include "common/genome/genome.h"

namespace ero {

int DegreesOfFreedom(JointType type) {
  switch (type) {
    case JointType::kFixed:
      return 0;
    case JointType::kHinge:
    case JointType::kTwist:
      return 1;
    case JointType::kHingeTwist:
    case JointType::kTwistHinge:
    case JointType::kUniversal:
      return 2;
    case JointType::kSpherical:
      return 3;
  }
  return 0;
}

std::string_view JointTypeName(JointType type) {
  switch (type) {
    case JointType::kFixed:
      return "FIXED";
    case JointType::kHinge:
      return "HINGE";
    case JointType::kTwist:
      return "TWIST";
    case JointType::kHingeTwist:
      return "HINGE_TWIST";
    case JointType::kTwistHinge:
      return "TWIST_HINGE";
    case JointType::kUniversal:
      return "UNIVERSAL";
    case JointType::kSpherical:
      return "SPHERICAL";
  }
  return "?";
}

std::string_view TransferFunctionName(TransferFunction function) {
  switch (function) {
    case TransferFunction::kSigmoid:
      return "SIGMOID";
    case TransferFunction::kOscSaw:
      return "OSC_SAW";
    case TransferFunction::kOscWave:
      return "OSC_WAVE";
  }
  return "?";
}

std::string_view EndpointKindName(EndpointKind kind) {
  switch (kind) {
    case EndpointKind::kNeuron:
      return "NEURON";
    case EndpointKind::kConstant:
      return "CONSTANT";
    case EndpointKind::kJointAngle:
      return "JOINT_ANGLE";
    case EndpointKind::kFromParent:
      return "FROM_PARENT";
    case EndpointKind::kFromChildren:
      return "FROM_CHILDREN";
    case EndpointKind::kFromBrain:
      return "FROM_BRAIN";
    case EndpointKind::kFromParts:
      return "FROM_PARTS";
    case EndpointKind::kEffector:
      return "EFFECTOR";
    case EndpointKind::kToParent:
      return "TO_PARENT";
    case EndpointKind::kToChildren:
      return "TO_CHILDREN";
    case EndpointKind::kToBrain:
      return "TO_BRAIN";
    case EndpointKind::kToParts:
      return "TO_PARTS";
  }
  return "?";
}

bool IsInputPort(EndpointKind kind, bool brain) {
  switch (kind) {
    case EndpointKind::kConstant:
      return true;
    case EndpointKind::kJointAngle:
    case EndpointKind::kFromParent:
    case EndpointKind::kFromChildren:
    case EndpointKind::kFromBrain:
      return !brain;
    case EndpointKind::kFromParts:
      return brain;
    default:
      return false;
  }
}

bool IsOutputPort(EndpointKind kind, bool brain) {
  switch (kind) {
    case EndpointKind::kEffector:
    case EndpointKind::kToParent:
    case EndpointKind::kToChildren:
    case EndpointKind::kToBrain:
      return !brain;
    case EndpointKind::kToParts:
      return brain;
    default:
      return false;
  }
}

int PortCount(EndpointKind kind) {
  switch (kind) {
    case EndpointKind::kNeuron:
      return 0;
    case EndpointKind::kConstant:
      return 1;
    case EndpointKind::kJointAngle:
    case EndpointKind::kEffector:
      return kMaxDegreesOfFreedom;
    default:
      return kLinkChannels;
  }
}

int NeuralNetwork::FindNeuron(std::uint32_t marking) const {
  for (std::size_t i = 0; i < neurons.size(); ++i) {
    if (neurons[i].marking == marking) return static_cast<int>(i);
  }
  return -1;
}

int Genome::FindNode(std::uint32_t marking) const {
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].marking == marking) return static_cast<int>(i);
  }
  return -1;
}

int Genome::FindConnection(std::uint32_t marking) const {
  for (std::size_t i = 0; i < connections.size(); ++i) {
    if (connections[i].marking == marking) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace ero

#include "common/genome/genome_proto.h"

#include <fmt/format.h>

#include <string>

#include "common/genome/genome_validation.h"

namespace ero {
namespace {

Status Invalid(std::string_view path, std::string_view message) {
  return InvalidArgumentError(fmt::format("{}: {}", path, message));
}

// Proto enums are numbered like the domain enums plus one (0 is UNSPECIFIED).
template <typename Domain, typename Proto>
Proto ToProtoEnum(Domain value) {
  return static_cast<Proto>(static_cast<int>(value) + 1);
}

template <typename Domain>
StatusOr<Domain> FromProtoEnum(int value, int count, std::string_view path) {
  if (value == 0) return Invalid(path, "not set");
  if (value < 0 || value > count) return Invalid(path, fmt::format("unknown value {}", value));
  return static_cast<Domain>(value - 1);
}

constexpr int kEndpointKindCount = static_cast<int>(EndpointKind::kToParts) + 1;

void ToProtoNetwork(const NeuralNetwork& network, v1::NeuralNetwork& out) {
  for (const Neuron& n : network.neurons) {
    v1::Neuron* p = out.add_neurons();
    p->set_marking(n.marking);
    p->set_function(ToProtoEnum<TransferFunction, v1::Neuron::Function>(n.function));
    p->set_bias(n.bias);
  }
  for (const NeuralConnection& c : network.connections) {
    v1::NeuralConnection* p = out.add_connections();
    p->mutable_source()->set_kind(ToProtoEnum<EndpointKind, v1::Endpoint::Kind>(c.source.kind));
    p->mutable_source()->set_index(c.source.index);
    p->mutable_target()->set_kind(ToProtoEnum<EndpointKind, v1::Endpoint::Kind>(c.target.kind));
    p->mutable_target()->set_index(c.target.index);
    p->set_input(c.input);
    p->set_weight(c.weight);
    p->set_disabled(!c.enabled);
  }
}

StatusOr<Endpoint> FromProtoEndpoint(const v1::Endpoint& p, std::string_view path) {
  ERO_ASSIGN_OR_RETURN(
      EndpointKind kind,
      FromProtoEnum<EndpointKind>(p.kind(), kEndpointKindCount, fmt::format("{}.kind", path)));
  return Endpoint{kind, p.index()};
}

StatusOr<NeuralNetwork> FromProtoNetwork(const v1::NeuralNetwork& p, std::string_view path) {
  NeuralNetwork out;
  out.neurons.reserve(p.neurons_size());
  for (int i = 0; i < p.neurons_size(); ++i) {
    const v1::Neuron& pn = p.neurons(i);
    ERO_ASSIGN_OR_RETURN(
        TransferFunction function,
        FromProtoEnum<TransferFunction>(pn.function(), kTransferFunctionCount,
                                        fmt::format("{}.neurons[{}].function", path, i)));
    out.neurons.push_back(Neuron{pn.marking(), function, pn.bias()});
  }
  out.connections.reserve(p.connections_size());
  for (int i = 0; i < p.connections_size(); ++i) {
    const v1::NeuralConnection& pc = p.connections(i);
    const std::string conn_path = fmt::format("{}.connections[{}]", path, i);
    if (!pc.has_source()) return Invalid(fmt::format("{}.source", conn_path), "not set");
    if (!pc.has_target()) return Invalid(fmt::format("{}.target", conn_path), "not set");
    ERO_ASSIGN_OR_RETURN(Endpoint source,
                         FromProtoEndpoint(pc.source(), fmt::format("{}.source", conn_path)));
    ERO_ASSIGN_OR_RETURN(Endpoint target,
                         FromProtoEndpoint(pc.target(), fmt::format("{}.target", conn_path)));
    out.connections.push_back(
        NeuralConnection{source, target, pc.input(), pc.weight(), !pc.disabled()});
  }
  return out;
}

}  // namespace

v1::Vec3 ToProto(const Eigen::Vector3d& v) {
  v1::Vec3 out;
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
  return out;
}

Eigen::Vector3d FromProto(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

v1::Genome ToProto(const Genome& genome) {
  v1::Genome out;
  ToProto(genome, out);
  return out;
}

void ToProto(const Genome& genome, v1::Genome& out) {
  out.set_root(genome.root);
  for (const MorphNode& node : genome.nodes) {
    v1::MorphNode* p = out.add_nodes();
    p->set_marking(node.marking);
    *p->mutable_size() = ToProto(node.size);
    p->set_joint(ToProtoEnum<JointType, v1::MorphNode::JointType>(node.joint));
    p->set_recursive_limit(static_cast<std::uint32_t>(node.recursive_limit));
    ToProtoNetwork(node.network, *p->mutable_network());
  }
  for (const MorphConnection& c : genome.connections) {
    v1::MorphConnection* p = out.add_connections();
    p->set_marking(c.marking);
    p->set_source(c.source);
    p->set_target(c.target);
    p->mutable_parent_anchor()->set_alpha(c.parent_anchor.alpha);
    p->mutable_parent_anchor()->set_beta(c.parent_anchor.beta);
    p->mutable_child_anchor()->set_alpha(c.child_anchor.alpha);
    p->mutable_child_anchor()->set_beta(c.child_anchor.beta);
    *p->mutable_rotation() = ToProto(c.rotation);
    p->set_scale(c.scale);
    p->set_terminal(c.terminal);
    p->set_reflect_x(c.reflect[0]);
    p->set_reflect_y(c.reflect[1]);
    p->set_reflect_z(c.reflect[2]);
  }
  ToProtoNetwork(genome.brain, *out.mutable_brain());
}

StatusOr<Genome> FromProto(const v1::Genome& proto, const GenomeLimits& limits) {
  Genome genome;
  genome.root = proto.root();
  genome.nodes.reserve(proto.nodes_size());
  for (int i = 0; i < proto.nodes_size(); ++i) {
    const v1::MorphNode& p = proto.nodes(i);
    const std::string path = fmt::format("nodes[{}]", i);
    MorphNode node;
    node.marking = p.marking();
    if (!p.has_size()) return Invalid(fmt::format("{}.size", path), "not set");
    node.size = FromProto(p.size());
    ERO_ASSIGN_OR_RETURN(JointType joint, FromProtoEnum<JointType>(p.joint(), kJointTypeCount,
                                                                   fmt::format("{}.joint", path)));
    node.joint = joint;
    // Out of any genome's range: named here with the value given (a narrowing cast would
    // change it before the validator could report it).
    const std::uint32_t limit = p.has_recursive_limit() ? p.recursive_limit() : 1u;
    if (limit > static_cast<std::uint32_t>(limits.max_recursive_limit)) {
      return InvalidArgumentError(fmt::format("{}.recursive_limit: must be in [1, {}], got {}",
                                              path, limits.max_recursive_limit, limit));
    }
    node.recursive_limit = static_cast<int>(limit);
    ERO_ASSIGN_OR_RETURN(NeuralNetwork network,
                         FromProtoNetwork(p.network(), fmt::format("{}.network", path)));
    node.network = std::move(network);
    genome.nodes.push_back(std::move(node));
  }
  genome.connections.reserve(proto.connections_size());
  for (int i = 0; i < proto.connections_size(); ++i) {
    const v1::MorphConnection& p = proto.connections(i);
    MorphConnection c;
    c.marking = p.marking();
    c.source = p.source();
    c.target = p.target();
    c.parent_anchor = {p.parent_anchor().alpha(), p.parent_anchor().beta()};
    c.child_anchor = {p.child_anchor().alpha(), p.child_anchor().beta()};
    c.rotation = FromProto(p.rotation());
    c.scale = p.has_scale() ? p.scale() : 1.0;
    c.terminal = p.terminal();
    c.reflect = {p.reflect_x(), p.reflect_y(), p.reflect_z()};
    genome.connections.push_back(c);
  }
  ERO_ASSIGN_OR_RETURN(NeuralNetwork brain, FromProtoNetwork(proto.brain(), "brain"));
  genome.brain = std::move(brain);

  if (Status s = ValidateGenome(genome, limits); !s.ok()) return s;
  return genome;
}

}  // namespace ero

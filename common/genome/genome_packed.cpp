#include "common/genome/genome_packed.h"

#include <cstdint>
#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "common/genome/genome_validation.h"

namespace ero {
namespace {

constexpr unsigned kTerminal = 1;
constexpr unsigned kReflectX = 2;  // then 4, 8 for y, z
constexpr unsigned kScaleFollows = 16;
constexpr unsigned kBiasFollows = 4;
constexpr unsigned kKindBits = 15;
constexpr unsigned kDisabled = 16;
constexpr unsigned kInputFollows = 32;
constexpr int kEndpointKinds = static_cast<int>(EndpointKind::kToParts) + 1;

// Writing ----------------------------------------------------------------------------------

void PutVarint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}

void PutByte(std::string& out, unsigned v) { out.push_back(static_cast<char>(v)); }

void PutDouble(std::string& out, double d) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &d, sizeof bits);
  char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((bits >> (8 * i)) & 0xff);
  out.append(bytes, 8);
}

void PutEndpoint(std::string& out, const Endpoint& e, unsigned flags) {
  PutByte(out, static_cast<unsigned>(e.kind) | flags);
  PutVarint(out, e.index);
}

void PutNetwork(std::string& out, const NeuralNetwork& network) {
  PutVarint(out, network.neurons.size());
  for (const Neuron& n : network.neurons) {
    PutVarint(out, n.marking);
    const bool bias = n.bias != 0.0 || std::signbit(n.bias);
    PutByte(out, static_cast<unsigned>(n.function) | (bias ? kBiasFollows : 0));
    if (bias) PutDouble(out, n.bias);
  }
  PutVarint(out, network.connections.size());
  for (const NeuralConnection& c : network.connections) {
    PutEndpoint(out, c.source, c.enabled ? 0 : kDisabled);
    PutEndpoint(out, c.target, c.input != 0 ? kInputFollows : 0);
    if (c.input != 0) PutVarint(out, c.input);
    PutDouble(out, c.weight);
  }
}

// Reading ----------------------------------------------------------------------------------

// The bytes as read, front to back; the first problem is kept and every later read fails.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}

  // Every varint of the form is of 32 bits at most: 5 bytes.
  std::uint64_t Varint(const char* what, std::uint64_t most) {
    std::uint64_t v = 0;
    const std::size_t start = at_;
    for (int shift = 0; shift < 35; shift += 7) {
      if (!Have(1, what)) return 0;
      const auto byte = static_cast<unsigned char>(bytes_[at_++]);
      v |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
      if ((byte & 0x80) == 0) {
        if (v > most) Fail(start, what, fmt::format("{} is more than {}", v, most));
        return ok() ? v : 0;
      }
    }
    Fail(start, what, "a varint longer than 5 bytes");
    return 0;
  }

  unsigned Byte(const char* what) {
    if (!Have(1, what)) return 0;
    return static_cast<unsigned char>(bytes_[at_++]);
  }

  double Double(const char* what) {
    if (!Have(8, what)) return 0.0;
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) {
      bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[at_ + i])) << (8 * i);
    }
    at_ += 8;
    double d = 0.0;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }

  // A count of at most `most` elements of at least `least_bytes` each, which the bytes left
  // must hold (so that a forged count allocates little).
  std::size_t Count(const char* what, int most, std::size_t least_bytes) {
    const std::size_t start = at_;
    const std::uint64_t n = Varint(what, static_cast<std::uint64_t>(std::max(0, most)));
    if (ok() && n > (bytes_.size() - at_) / least_bytes) {
      Fail(start, what, fmt::format("{} would need more than the {} bytes left", n,
                                    bytes_.size() - at_));
    }
    return ok() ? static_cast<std::size_t>(n) : 0;
  }

  void Fail(std::size_t at, const char* what, const std::string& why) {
    if (ok()) problem_ = fmt::format("packed genome, byte {} ({}): {}", at, what, why);
  }
  void FailHere(const char* what, const std::string& why) { Fail(at_, what, why); }

  bool ok() const { return problem_.empty(); }
  bool done() const { return at_ == bytes_.size(); }
  std::size_t at() const { return at_; }
  const std::string& problem() const { return problem_; }

 private:
  bool Have(std::size_t n, const char* what) {
    if (!ok()) return false;
    if (bytes_.size() - at_ >= n) return true;
    Fail(at_, what, "cut short");
    return false;
  }

  std::string_view bytes_;
  std::size_t at_ = 0;
  std::string problem_;
};

// Smallest element sizes, for Count.
constexpr std::size_t kLeastNeuron = 2;
constexpr std::size_t kLeastNeuralConnection = 12;
constexpr std::size_t kLeastNode = 1 + 24 + 1 + 1 + 2;
constexpr std::size_t kLeastConnection = 3 + 56 + 1;

// An endpoint, whose kind byte may carry the flags `allowed` besides the kind; `flags` receives
// them.
Endpoint GetEndpoint(Reader& r, unsigned allowed, unsigned& flags, const char* what) {
  const std::size_t at = r.at();
  const unsigned byte = r.Byte(what);
  if (static_cast<int>(byte & kKindBits) >= kEndpointKinds) {
    r.Fail(at, what, fmt::format("endpoint kind {} is not one of 0..{}", byte & kKindBits,
                                 kEndpointKinds - 1));
  }
  flags = byte & ~kKindBits;
  if ((flags & ~allowed) != 0) r.Fail(at, what, fmt::format("unknown flags in {}", byte));
  Endpoint e;
  e.kind = static_cast<EndpointKind>(byte & kKindBits);
  e.index = static_cast<std::uint32_t>(r.Varint(what, UINT32_MAX));
  return e;
}

NeuralNetwork GetNetwork(Reader& r, const GenomeLimits& limits) {
  NeuralNetwork network;
  network.neurons.resize(r.Count("neuron count", limits.max_neurons, kLeastNeuron));
  for (Neuron& n : network.neurons) {
    n.marking = static_cast<std::uint32_t>(r.Varint("neuron marking", UINT32_MAX));
    const std::size_t at = r.at();
    const unsigned byte = r.Byte("neuron function");
    if ((byte & ~kBiasFollows) >= static_cast<unsigned>(kTransferFunctionCount)) {
      r.Fail(at, "neuron function",
             fmt::format("{} is not a function (0..{}) with the bias flag ({})", byte,
                         kTransferFunctionCount - 1, kBiasFollows));
    }
    n.function = static_cast<TransferFunction>(byte & 3);
    if (byte & kBiasFollows) n.bias = r.Double("neuron bias");
  }
  network.connections.resize(r.Count("neural connection count", limits.max_neural_connections,
                                     kLeastNeuralConnection));
  for (NeuralConnection& c : network.connections) {
    unsigned flags = 0;
    c.source = GetEndpoint(r, kDisabled, flags, "connection source");
    c.enabled = (flags & kDisabled) == 0;
    c.target = GetEndpoint(r, kInputFollows, flags, "connection target");
    if (flags & kInputFollows) {
      c.input = static_cast<std::uint32_t>(r.Varint("connection input", UINT32_MAX));
    }
    c.weight = r.Double("connection weight");
  }
  return network;
}

// The most bytes a network and a genome take (varints of 5 bytes at most), so that the writes
// never grow the string.
std::size_t MostBytes(const NeuralNetwork& network) {
  return 10 + network.neurons.size() * (5 + 1 + 8) + network.connections.size() * (2 * 6 + 5 + 8);
}

std::size_t MostBytes(const Genome& genome) {
  std::size_t n = 1 + 5 + 5 + 5 + MostBytes(genome.brain) + genome.connections.size() * (15 + 64 + 1);
  for (const MorphNode& node : genome.nodes) n += 5 + 24 + 1 + 5 + MostBytes(node.network);
  return n;
}

}  // namespace

void PackGenome(const Genome& genome, std::string& out) {
  out.reserve(out.size() + MostBytes(genome));
  PutByte(out, kPackedGenomeVersion);
  PutVarint(out, genome.root);
  PutVarint(out, genome.nodes.size());
  for (const MorphNode& node : genome.nodes) {
    PutVarint(out, node.marking);
    for (int i = 0; i < 3; ++i) PutDouble(out, node.size[i]);
    PutByte(out, static_cast<unsigned>(node.joint));
    PutVarint(out, static_cast<std::uint32_t>(node.recursive_limit));
    PutNetwork(out, node.network);
  }
  PutVarint(out, genome.connections.size());
  for (const MorphConnection& c : genome.connections) {
    PutVarint(out, c.marking);
    PutVarint(out, c.source);
    PutVarint(out, c.target);
    PutDouble(out, c.parent_anchor.alpha);
    PutDouble(out, c.parent_anchor.beta);
    PutDouble(out, c.child_anchor.alpha);
    PutDouble(out, c.child_anchor.beta);
    for (int i = 0; i < 3; ++i) PutDouble(out, c.rotation[i]);
    const bool scale = c.scale != 1.0;
    unsigned flags = (c.terminal ? kTerminal : 0) | (scale ? kScaleFollows : 0);
    for (unsigned axis = 0; axis < 3; ++axis) {
      if (c.reflect[axis]) flags |= kReflectX << axis;
    }
    PutByte(out, flags);
    if (scale) PutDouble(out, c.scale);
  }
  PutNetwork(out, genome.brain);
}

std::string PackGenome(const Genome& genome) {
  std::string out;
  PackGenome(genome, out);
  return out;
}

StatusOr<Genome> UnpackGenome(std::string_view bytes, const GenomeLimits& limits) {
  Reader r(bytes);
  const unsigned version = r.Byte("version");
  if (r.ok() && version != kPackedGenomeVersion) {
    r.Fail(0, "version", fmt::format("{}, this build reads {}", version, kPackedGenomeVersion));
  }
  Genome genome;
  genome.root = static_cast<std::uint32_t>(r.Varint("root", UINT32_MAX));
  genome.nodes.resize(r.Count("node count", limits.max_nodes, kLeastNode));
  for (MorphNode& node : genome.nodes) {
    node.marking = static_cast<std::uint32_t>(r.Varint("node marking", UINT32_MAX));
    for (int i = 0; i < 3; ++i) node.size[i] = r.Double("node size");
    const std::size_t at = r.at();
    const unsigned joint = r.Byte("node joint");
    if (joint >= static_cast<unsigned>(kJointTypeCount)) {
      r.Fail(at, "node joint", fmt::format("{} is not one of 0..{}", joint, kJointTypeCount - 1));
    }
    node.joint = static_cast<JointType>(joint);
    node.recursive_limit = static_cast<int>(
        r.Varint("node recursive_limit", static_cast<std::uint64_t>(limits.max_recursive_limit)));
    node.network = GetNetwork(r, limits);
  }
  genome.connections.resize(r.Count("connection count", limits.max_connections, kLeastConnection));
  for (MorphConnection& c : genome.connections) {
    c.marking = static_cast<std::uint32_t>(r.Varint("connection marking", UINT32_MAX));
    c.source = static_cast<std::uint32_t>(r.Varint("connection source", UINT32_MAX));
    c.target = static_cast<std::uint32_t>(r.Varint("connection target", UINT32_MAX));
    c.parent_anchor.alpha = r.Double("connection anchor");
    c.parent_anchor.beta = r.Double("connection anchor");
    c.child_anchor.alpha = r.Double("connection anchor");
    c.child_anchor.beta = r.Double("connection anchor");
    for (int i = 0; i < 3; ++i) c.rotation[i] = r.Double("connection rotation");
    const std::size_t at = r.at();
    const unsigned flags = r.Byte("connection flags");
    if (flags >= 32) r.Fail(at, "connection flags", fmt::format("unknown flags in {}", flags));
    c.terminal = (flags & kTerminal) != 0;
    for (unsigned axis = 0; axis < 3; ++axis) c.reflect[axis] = (flags & (kReflectX << axis)) != 0;
    if (flags & kScaleFollows) c.scale = r.Double("connection scale");
  }
  genome.brain = GetNetwork(r, limits);
  if (r.ok() && !r.done()) r.FailHere("end", "bytes left over after the genome");
  if (!r.ok()) return InvalidArgumentError(r.problem());
  if (Status s = ValidateGenome(genome, limits); !s.ok()) return s;
  return genome;
}

}  // namespace ero

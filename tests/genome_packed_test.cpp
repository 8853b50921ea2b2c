#include "common/genome/genome_packed.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/genome/genome_proto.h"
#include "common/genome/genome_validation.h"
#include "common/rpc/task_codec.h"
#include "server/neat/creature_operators.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

using ::testing::HasSubstr;

// Random creatures and their mutated descendants (up to 30 mutations deep): the genomes a run
// sends, all sizes.
std::vector<Genome> Creatures(int count) {
  NeatParameters params;
  MarkingCounters markings;
  Random rng(11);
  std::vector<Genome> out;
  for (int i = 0; i < count; ++i) {
    Genome g = RandomCreature(params, markings, rng);
    for (int m = 0; m < i % 31; ++m) MutateCreature(g, params, markings, rng);
    out.push_back(std::move(g));
  }
  return out;
}

// The same genome back, double for double, and smaller than the message: a run's genomes and the
// hand-made ones, with values the packed form writes only when they are not the default.
TEST(GenomePackedTest, EveryGenomeComesBackExactlyAndSmallerThanTheMessage) {
  std::vector<Genome> genomes = Creatures(200);
  genomes.push_back(testing::Flapper());
  genomes.push_back(testing::Figure211());
  Genome odd = testing::Flapper(-0.0);  // a weight of -0.0 and a denormal one
  std::vector<NeuralConnection>& wires = odd.nodes[1].network.connections;
  wires.push_back(wires[0]);
  wires.back().weight = std::numeric_limits<double>::denorm_min();
  wires.back().source = testing::In(EndpointKind::kJointAngle, 0);
  wires.back().enabled = false;
  ASSERT_TRUE(ValidateGenome(odd).ok()) << ValidateGenome(odd).message();
  genomes.push_back(odd);
  double packed = 0.0;
  double message = 0.0;
  int scaled = 0, reflected = 0, terminal = 0, biased = 0, disabled = 0;
  for (const Genome& g : genomes) {
    ASSERT_TRUE(ValidateGenome(g).ok());
    const std::string bytes = PackGenome(g);
    StatusOr<Genome> back = UnpackGenome(bytes);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(*back, g);
    EXPECT_EQ(PackGenome(*back), bytes);  // bit for bit, -0.0 included
    packed += static_cast<double>(bytes.size());
    message += static_cast<double>(ToProto(g).ByteSizeLong());
    for (const MorphConnection& c : g.connections) {
      scaled += c.scale != 1.0;
      reflected += c.reflect[0] || c.reflect[1] || c.reflect[2];
      terminal += c.terminal;
    }
    for (const MorphNode& n : g.nodes) {
      for (const Neuron& u : n.network.neurons) biased += u.bias != 0.0;
      for (const NeuralConnection& c : n.network.connections) disabled += !c.enabled;
    }
  }
  // Each flag and optional value was round-tripped somewhere.
  EXPECT_GT(scaled, 0);
  EXPECT_GT(reflected, 0);
  EXPECT_GT(terminal, 0);
  EXPECT_GT(biased, 0);
  EXPECT_GT(disabled, 0);
  EXPECT_LT(packed, 0.75 * message) << packed << " packed bytes against " << message;
  const Genome zero = testing::Flapper(-0.0);
  const StatusOr<Genome> back = UnpackGenome(PackGenome(zero));
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(std::signbit(back->nodes[1].network.connections[0].weight));
}

// A broken form is refused with the byte and what was read there: cut short anywhere, bytes left
// over, another version, a count the bytes cannot hold (nothing allocated for it), an enum out of
// range; and every single byte changed is refused or read as a genome that keeps the rules,
// never a crash.
TEST(GenomePackedTest, ABrokenFormIsRefusedNamingTheByte) {
  const std::string bytes = PackGenome(testing::Flapper());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const StatusOr<Genome> cut = UnpackGenome(bytes.substr(0, n));
    ASSERT_FALSE(cut.ok()) << n << " bytes";
    EXPECT_THAT(cut.status().message(), HasSubstr("packed genome, byte ")) << n << " bytes";
  }
  EXPECT_THAT(UnpackGenome(bytes.substr(0, bytes.size() - 1)).status().message(),
              HasSubstr("cut short"));
  EXPECT_THAT(UnpackGenome(bytes + '\0').status().message(),
              HasSubstr(fmt::format("byte {} (end): bytes left over", bytes.size())));
  std::string version = bytes;
  version[0] = 7;
  EXPECT_THAT(UnpackGenome(version).status().message(),
              HasSubstr("byte 0 (version): 7, this build reads 1"));
  // Version, root 1, then a node count of 2^32 - 1 in five bytes, of 60, and a six-byte varint.
  const std::string padding(64, '\0');
  EXPECT_THAT(UnpackGenome(std::string("\x01\x01\xff\xff\xff\xff\x0f", 7) + padding)
                  .status()
                  .message(),
              HasSubstr("byte 2 (node count): 4294967295 is more than 64"));
  EXPECT_THAT(UnpackGenome(std::string("\x01\x01\x3c", 3) + padding).status().message(),
              HasSubstr("byte 2 (node count): 60 would need more than the 64 bytes left"));
  EXPECT_THAT(UnpackGenome(std::string("\x01\x81\x80\x80\x80\x80\x00", 7) + padding)
                  .status()
                  .message(),
              HasSubstr("byte 1 (root): a varint longer than 5 bytes"));
  // The last endpoint kind is 11 (to the parts); a flag the source cannot carry is named at once.
  // Node 2's first connection: after the version, root and count (3), node 1 (marking, size,
  // joint, limit, empty network: 29), node 2's marking, size, joint and limit (27), its one
  // neuron (count, marking, function: 3) and its connection count (1).
  const std::size_t source = 3 + 29 + 27 + 3 + 1;
  ASSERT_EQ(static_cast<unsigned char>(bytes[source]),
            static_cast<unsigned>(EndpointKind::kConstant));
  for (const unsigned kind : {12u, 15u}) {
    std::string k = bytes;
    k[source] = static_cast<char>(kind);
    EXPECT_THAT(UnpackGenome(k).status().message(),
                HasSubstr(fmt::format("byte {} (connection source): endpoint kind {} is not one "
                                      "of 0..11",
                                      source, kind)));
  }
  std::string flag = bytes;
  flag[source] = static_cast<char>(static_cast<unsigned>(EndpointKind::kConstant) | 32);
  EXPECT_THAT(UnpackGenome(flag).status().message(),
              HasSubstr(fmt::format("byte {} (connection source): unknown flags in 33", source)));
  std::string joint = bytes;
  joint[4 + 24] = 9;  // version, root, node count, marking (a byte each), size: the joint
  EXPECT_THAT(UnpackGenome(joint).status().message(),
              HasSubstr("byte 28 (node joint): 9 is not one of 0..6"));
  int refused = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (const unsigned x : {0x01u, 0x10u, 0x80u, 0xffu}) {
      std::string changed = bytes;
      changed[i] = static_cast<char>(static_cast<unsigned char>(changed[i]) ^ x);
      const StatusOr<Genome> g = UnpackGenome(changed);
      if (!g.ok()) {
        ++refused;
        continue;
      }
      EXPECT_TRUE(ValidateGenome(*g).ok()) << "byte " << i;
    }
  }
  EXPECT_GT(refused, 0);
}

// The genome rules are checked after the form, as FromProto checks them, against the limits.
TEST(GenomePackedTest, AGenomeBreakingTheRulesIsRefusedNamingTheField) {
  Genome g = testing::Flapper();
  g.nodes[1].network.connections[0].weight = 9.0;
  const StatusOr<Genome> back = UnpackGenome(PackGenome(g));
  ASSERT_FALSE(back.ok());
  EXPECT_EQ(back.status().message(), ValidateGenome(g).message());
  GenomeLimits limits;
  limits.max_recursive_limit = 3;
  Genome deep = testing::Figure211(4);
  EXPECT_THAT(UnpackGenome(PackGenome(deep), limits).status().message(),
              HasSubstr("(node recursive_limit): 4 is more than 3"));
}

// The server's tasks carry the packed genome and no message; a worker reads either.
TEST(GenomePackedTest, ATaskCarriesThePackedGenomeAndAWorkerReadsEither) {
  const Genome genome = testing::Flapper();
  EvaluationOptions options;
  v1::Task task = EncodeTask(7, 3, 5, 2, 0, genome, options, EvaluationSeed(11, 12));
  EXPECT_FALSE(task.has_genome());
  EXPECT_EQ(task.packed_genome(), PackGenome(genome));
  StatusOr<DecodedTask> decoded = DecodeTask(task);
  ASSERT_TRUE(decoded.ok()) << decoded.status().message();
  EXPECT_EQ(decoded->genome, genome);
  v1::Task message = task;
  message.clear_packed_genome();
  *message.mutable_genome() = ToProto(genome);
  decoded = DecodeTask(message);
  ASSERT_TRUE(decoded.ok()) << decoded.status().message();
  EXPECT_EQ(decoded->genome, genome);
  task.mutable_packed_genome()->pop_back();
  EXPECT_THAT(DecodeTask(task).status().message(),
              HasSubstr(fmt::format("task 7: genome: packed genome, byte {} (neural connection "
                                    "count): cut short",
                                    task.packed_genome().size())));
}

}  // namespace
}  // namespace ero

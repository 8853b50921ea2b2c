#include "common/genome/genome_io.h"

#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/genome/genome_proto.h"
#include "common/genome/genome_validation.h"
#include "tests/test_files.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using namespace ero::testing;

// A genome using every field: reflections, terminal flags, rotations, scale, brain, disabled
// connections and every kind of endpoint.
Genome Everything() {
  Genome g = Flapper();
  g.nodes.push_back(Box(7, 0.2, 0.5, 0.3, JointType::kSpherical, 3));
  MorphConnection c = Chain(9, 2, 7);
  c.rotation = {0.1, -0.2, 0.3};
  c.scale = 0.8;
  c.terminal = true;
  c.reflect = {true, false, true};
  c.child_anchor = {1.0, -0.5};
  g.connections.push_back(c);
  auto& net = g.nodes[2].network;
  net.neurons = {Neuron{3, TransferFunction::kSigmoid, 0.25}, Neuron{4, TransferFunction::kOscSaw, 0}};
  net.connections = {Wire(In(EndpointKind::kJointAngle, 2), NeuronRef(3), -1.5),
                     Wire(In(EndpointKind::kFromChildren, 1), NeuronRef(3), 0.5, false),
                     Wire(NeuronRef(3), NeuronRef(4), 1.0),
                     Wire(In(EndpointKind::kFromBrain, 0), NeuronRef(4), 2.0),
                     Wire(NeuronRef(4), Out(EndpointKind::kToBrain, 1), -2.0),
                     Wire(NeuronRef(3), Out(EndpointKind::kToChildren, 0), 0.125)};
  g.brain.neurons = {Neuron{1, TransferFunction::kOscWave, 0}};
  g.brain.connections = {Wire(In(EndpointKind::kFromParts, 1), NeuronRef(1), 1.0),
                         Wire(NeuronRef(1), Out(EndpointKind::kToParts, 0), -0.75)};
  return g;
}

TEST(GenomeIoTest, JsonRoundTripsEveryField) {
  const Genome original = Everything();
  ASSERT_TRUE(ValidateGenome(original).ok()) << ValidateGenome(original).message();
  const std::string json = GenomeToJson(original);
  const StatusOr<Genome> parsed = ParseGenomeJson(json);
  ASSERT_TRUE(parsed.ok()) << parsed.status().message();
  EXPECT_EQ(*parsed, original);
  EXPECT_EQ(GenomeToJson(*parsed), json);
}

TEST(GenomeIoTest, FileRoundTrip) {
  const auto path = proc::Scratch("genome_io") / "genome.json";
  ASSERT_TRUE(SaveGenomeFile(path, Everything()).ok());
  const StatusOr<Genome> loaded = LoadGenomeFile(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(*loaded, Everything());
  std::filesystem::remove(path);
}

// Issue 12: a recursive limit out of range is reported as given (it was once "got 1073741824").
TEST(GenomeIoTest, AHugeRecursiveLimitIsReportedAsGiven) {
  const StatusOr<Genome> g = ParseGenomeJson(R"({
    "root": 1,
    "nodes": [{"marking": 1, "size": {"x": 0.5, "y": 0.5, "z": 0.5}, "joint": "HINGE",
               "recursiveLimit": 2147483647}]
  })");
  ASSERT_FALSE(g.ok());
  EXPECT_THAT(std::string(g.status().message()),
              ::testing::HasSubstr("nodes[0].recursive_limit: must be in [1, "));
  EXPECT_THAT(std::string(g.status().message()), ::testing::HasSubstr("got 2147483647"));
}

TEST(GenomeIoTest, DefaultsForOmittedOptionalFields) {
  const StatusOr<Genome> g = ParseGenomeJson(R"({
    "root": 1,
    "nodes": [{"marking": 1, "size": {"x": 0.5, "y": 0.5, "z": 0.5}, "joint": "HINGE"},
              {"marking": 2, "size": {"x": 0.5, "y": 0.5, "z": 0.5}, "joint": "TWIST"}],
    "connections": [{"marking": 1, "source": 1, "target": 2}]
  })");
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_EQ(g->nodes[0].recursive_limit, 1);
  EXPECT_EQ(g->connections[0].scale, 1.0);
  EXPECT_FALSE(g->connections[0].terminal);
}

TEST(GenomeIoTest, MalformedJsonNamesTheProblem) {
  struct Case {
    const char* json;
    const char* expected;
  };
  const Case cases[] = {
      {R"({"root": 1, "nodes": [})", "genome JSON"},
      {R"({"root": 1, "nodez": []})", "nodez"},
      {R"({"root": 1, "nodes": [{"marking": 1, "size": {"x": 0.5, "y": 0.5, "z": 0.5},
          "joint": "HINGY"}]})",
       "HINGY"},
      {R"({"root": 1, "nodes": [{"marking": 1, "joint": "HINGE"}]})", "nodes[0].size: not set"},
      {R"({"root": 1, "nodes": [{"marking": 1, "size": {"x": 0.5, "y": 0.5, "z": 0.5}}]})",
       "nodes[0].joint: not set"},
      {R"({"root": 1, "nodes": [{"marking": 1, "size": {"x": 0.5, "y": 0.5, "z": 0.5},
          "joint": "HINGE", "recursive_limit": 99}]})",
       "nodes[0].recursive_limit: must be in [1, 5], got 99"},
      {R"({"root": 1, "nodes": [{"marking": 1, "size": {"x": 0.5, "y": 0.5, "z": 0.5},
          "joint": "HINGE", "network": {"neurons": [{"marking": 1}]}}]})",
       "nodes[0].network.neurons[0].function: not set"},
      {R"({"root": 1, "nodes": [{"marking": 1, "size": {"x": 0.5, "y": 0.5, "z": 0.5},
          "joint": "HINGE", "network": {"connections": [{"target": {"kind": "EFFECTOR"}}]}}]})",
       "nodes[0].network.connections[0].source: not set"},
      {R"({"root": 1, "nodes": [{"marking": 1, "size": {"x": "big", "y": 0.5, "z": 0.5},
          "joint": "HINGE"}]})",
       "big"},
      {R"([1, 2, 3])", "genome JSON"},
      {"", "genome JSON"},
  };
  for (const Case& c : cases) {
    const StatusOr<Genome> g = ParseGenomeJson(c.json);
    ASSERT_FALSE(g.ok()) << c.json;
    EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(g.status().message(), HasSubstr(c.expected)) << c.json;
  }
}

TEST(GenomeIoTest, MissingFileIsNotFound) {
  const StatusOr<Genome> g = LoadGenomeFile("/nonexistent/genome.json");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(g.status().message(), HasSubstr("/nonexistent/genome.json"));
}

TEST(GenomeIoTest, ExampleCreaturesLoad) {
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(ERO_SOURCE_DIR) + "/examples/creatures")) {
    const StatusOr<Genome> g = LoadGenomeFile(entry.path());
    EXPECT_TRUE(g.ok()) << g.status().message();
  }
}

}  // namespace
}  // namespace ero

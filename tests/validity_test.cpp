#include "common/phenotype/validity.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_genomes.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using namespace ero::testing;

TEST(ValidityTest, AChainIsValid) {
  const ValidityResult r = TestValidity(Figure211(4));
  EXPECT_TRUE(r.valid) << r.reason;
  EXPECT_TRUE(r.reason.empty());
}

TEST(ValidityTest, RejectsOverlappingParts) {
  // Two children on the same face centre of A sit on top of each other.
  Genome g = Figure211(1);
  g.nodes.push_back(Box(3, 0.4, 0.3, 0.3));
  g.connections.push_back(Chain(3, 1, 3));
  const ValidityResult r = TestValidity(g);
  EXPECT_FALSE(r.valid);
  EXPECT_THAT(r.reason, HasSubstr("parts 1 and 2 overlap"));
}

TEST(ValidityTest, ReflectionOntoItselfOverlaps) {
  // Mirroring across y = 0 a child that is centred on y = 0 puts the copy inside it.
  Genome g = Figure211(1);
  g.connections[0].reflect = {false, true, false};
  EXPECT_FALSE(TestValidity(g).valid);
  // Mirroring across x = 0 sends it to the far side: fine.
  g.connections[0].reflect = {true, false, false};
  EXPECT_TRUE(TestValidity(g).valid);
}

TEST(ValidityTest, JoinedPartsMayTouchAndTilt) {
  // A tilted child digs into its parent near the anchor; joined parts are exempt.
  Genome g = Figure211(1);
  g.connections[0].rotation = {0.0, 0.6, 0.0};
  EXPECT_TRUE(TestValidity(g).valid);
}

TEST(ValidityTest, RejectsTinyParts) {
  Genome g = Figure211(5);
  g.connections[1].scale = 0.5;  // 0.036 m^3, then /8 each copy
  const ValidityResult r = TestValidity(g);
  EXPECT_FALSE(r.valid);
  EXPECT_THAT(r.reason, HasSubstr("volume"));
  EXPECT_THAT(r.reason, HasSubstr("below 0.001"));
}

TEST(ValidityTest, RejectsPartsScaledBeyondTheLargestBlock) {
  // Scale 2 down a chain doubles every copy: 0.4, 0.8, then 1.6 m.
  Genome g = Figure211(3);
  g.connections[1].scale = 2.0;
  const ValidityResult r = TestValidity(g);
  EXPECT_FALSE(r.valid);
  EXPECT_THAT(r.reason, HasSubstr("part 3 (node 1) has a side of 1.6 m, above 1"));
  g.nodes[1].recursive_limit = 2;
  EXPECT_TRUE(TestValidity(g).valid);
}

TEST(ValidityTest, RejectsTooManyParts) {
  Genome g = Figure211(5);
  g.connections[0].reflect = {true, true, true};
  ValidityOptions options;
  options.max_parts = 40;
  const ValidityResult r = TestValidity(g, options);
  EXPECT_FALSE(r.valid);
  EXPECT_THAT(r.reason, HasSubstr("more than 40 parts"));
}

}  // namespace
}  // namespace ero

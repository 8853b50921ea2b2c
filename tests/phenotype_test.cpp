#include "common/phenotype/phenotype.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/phenotype/validity.h"
#include "server/neat/creature_operators.h"
#include "tests/test_genomes.h"

namespace ero {
namespace {

using namespace ero::testing;

void ExpectVec(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tol = 1e-12) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, tol) << actual.transpose() << " vs "
                                                    << expected.transpose();
}

int CountNode(const Phenotype& p, int node) {
  int n = 0;
  for (const auto& part : p.parts) n += part.node == node;
  return n;
}

TEST(PhenotypeTest, RecursiveLimitFourGivesFourCopies) {
  // Fig. 2.11b: A has limit 1, B limit 4: four copies of B.
  const Phenotype p = BuildPhenotype(Figure211(4), 100);
  EXPECT_FALSE(p.truncated);
  ASSERT_EQ(p.parts.size(), 5u);
  EXPECT_EQ(CountNode(p, 0), 1);
  EXPECT_EQ(CountNode(p, 1), 4);
  // A chain: each copy of B is the child of the previous one.
  for (int i = 1; i < 5; ++i) EXPECT_EQ(p.parts[i].parent, i - 1);
  EXPECT_EQ(BuildPhenotype(Figure211(1), 100).parts.size(), 2u);
}

TEST(PhenotypeTest, ChainPositionsAndAnchors) {
  // A: 0.6 cube at the origin; B: 0.4 long, attached face to face along +x.
  const Phenotype p = BuildPhenotype(Figure211(4), 100);
  const double centres[] = {0.0, 0.5, 0.9, 1.3, 1.7};
  for (int i = 0; i < 5; ++i) {
    ExpectVec(p.parts[i].position, {centres[i], 0, 0});
    ExpectVec(p.parts[i].frame.col(0), {1, 0, 0});
  }
  for (int i = 1; i < 5; ++i) ExpectVec(p.parts[i].joint_anchor, {centres[i] - 0.2, 0, 0});
  // The child's anchor frame at its -x face: n = -x, u = +y, v = -z.
  ExpectVec(p.parts[1].joint_axes.col(0), {-1, 0, 0});
  ExpectVec(p.parts[1].joint_axes.col(1), {0, 1, 0});
  ExpectVec(p.parts[1].joint_axes.col(2), {0, 0, -1});
}

TEST(PhenotypeTest, ScalingIsCumulative) {
  // Fig. 2.11c: scale 0.8 on d shrinks every later copy by a further 0.8.
  Genome g = Figure211(4);
  g.connections[1].scale = 0.8;
  const Phenotype p = BuildPhenotype(g, 100);
  ASSERT_EQ(p.parts.size(), 5u);
  double x = 0.3;  // the +x face of A
  double scale = 1.0;
  for (int i = 1; i < 5; ++i) {
    const double half = 0.2 * scale;
    EXPECT_NEAR(p.parts[i].scale, scale, 1e-12);
    ExpectVec(p.parts[i].half_extents, Eigen::Vector3d(0.2, 0.15, 0.15) * scale);
    ExpectVec(p.parts[i].position, {x + half, 0, 0});
    x += 2 * half;
    scale *= 0.8;
  }
}

TEST(PhenotypeTest, EachReflectionFlagDoublesTheCopies) {
  // Fig. 2.11d/e: reflection flags on c mirror the whole chain of B.
  for (int flags = 0; flags < 8; ++flags) {
    Genome g = Figure211(4);
    g.connections[0].reflect = {(flags & 1) != 0, (flags & 2) != 0, (flags & 4) != 0};
    const int enabled = std::popcount(static_cast<unsigned>(flags));
    const Phenotype p = BuildPhenotype(g, 1000);
    EXPECT_EQ(CountNode(p, 1), 4 << enabled) << "flags " << flags;
  }
  // A single child: 1, 2, 4, 8 copies.
  for (int enabled = 0; enabled <= 3; ++enabled) {
    Genome g = Figure211(1);
    for (int a = 0; a < enabled; ++a) g.connections[0].reflect[a] = true;
    EXPECT_EQ(CountNode(BuildPhenotype(g, 100), 1), 1 << enabled);
  }
}

TEST(PhenotypeTest, ReflectedCopiesAreMirrorImages) {
  Genome g = Figure211(2);
  g.connections[0].reflect = {true, false, false};
  g.connections[0].rotation = {0.3, 0.0, 0.2};
  const Phenotype p = BuildPhenotype(g, 100);
  ASSERT_EQ(p.parts.size(), 5u);
  // Depth-first: parts 1, 2 are the original chain, 3, 4 its mirror across x = 0.
  const Eigen::Matrix3d s = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  for (int k = 1; k <= 2; ++k) {
    const auto& original = p.parts[k];
    const auto& mirror = p.parts[k + 2];
    EXPECT_FALSE(original.mirrored());
    EXPECT_TRUE(mirror.mirrored());
    ExpectVec(mirror.position, s * original.position);
    ExpectVec(mirror.joint_anchor, s * original.joint_anchor);
    EXPECT_NEAR((mirror.frame - s * original.frame).norm(), 0.0, 1e-12);
    // Rotation axes are axial vectors: the mirror's axes are -S times the original's.
    EXPECT_NEAR((mirror.joint_axes - (-s) * original.joint_axes).norm(), 0.0, 1e-12);
    // The ODE rotation stays a proper rotation.
    EXPECT_NEAR(mirror.rotation().determinant(), 1.0, 1e-12);
  }
}

TEST(PhenotypeTest, RotationTurnsTheSubtreeAboutTheAnchor) {
  // Fig. 2.11f: 45 degrees about v (+z for the +x face) at the anchor (0.3, 0, 0).
  Genome g = Figure211(2);
  g.connections[0].rotation = {0.0, 0.0, kPi / 4};
  const Phenotype p = BuildPhenotype(g, 100);
  const double r = std::sqrt(0.5);
  ExpectVec(p.parts[1].position, {0.3 + 0.2 * r, 0.2 * r, 0});
  ExpectVec(p.parts[1].frame.col(0), {r, r, 0});
  // The rotation carries on to the subtree.
  ExpectVec(p.parts[2].position, {0.3 + 0.6 * r, 0.6 * r, 0});
  ExpectVec(p.parts[2].joint_anchor, {0.3 + 0.4 * r, 0.4 * r, 0});
}

TEST(PhenotypeTest, ConnectionRotationOrderIsNThenUThenV) {
  const Eigen::Matrix3d r = ConnectionRotation({0.4, 0.0, 0.0});
  ExpectVec(r * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX());
  // About n first, then u: the composite equals Ru * Rn.
  const Eigen::Matrix3d both = ConnectionRotation({0.4, 0.7, 0.0});
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  EXPECT_NEAR((both - expected).norm(), 0.0, 1e-12);
}

TEST(PhenotypeTest, ChildAnchorMeetsParentAnchorWithOppositeNormals) {
  Genome g = Figure211(1);
  g.connections[0].parent_anchor = {1.0, 0.4};
  g.connections[0].child_anchor = {4.0, -0.3};
  g.connections[0].rotation = {0.5, 0.0, 0.0};  // twist only: the child stays outside
  const Phenotype p = BuildPhenotype(g, 10);
  const auto& parent = p.parts[0];
  const auto& child = p.parts[1];
  // The anchor is on both surfaces.
  const Eigen::Vector3d in_parent = parent.frame.transpose() * (child.joint_anchor - parent.position);
  const Eigen::Vector3d in_child = child.frame.transpose() * (child.joint_anchor - child.position);
  EXPECT_NEAR(in_parent.cwiseQuotient(parent.half_extents).cwiseAbs().maxCoeff(), 1.0, 1e-12);
  EXPECT_NEAR(in_child.cwiseQuotient(child.half_extents).cwiseAbs().maxCoeff(), 1.0, 1e-12);
  // The child's anchor normal points into the parent: along the parent's inward normal.
  int face = 0;
  in_parent.cwiseQuotient(parent.half_extents).cwiseAbs().maxCoeff(&face);
  const Eigen::Vector3d parent_normal =
      parent.frame.col(face) * (in_parent[face] > 0 ? 1.0 : -1.0);
  ExpectVec(child.joint_axes.col(0), -parent_normal, 1e-12);
}

TEST(PhenotypeTest, TerminalConnectionsLeaveOnlyTheLastCopy) {
  // Fig. 2.10: a terminal connection from B to C gives one C, at the end of the chain.
  Genome g = Figure211(3);
  g.nodes.push_back(Box(3, 0.2, 0.2, 0.2));
  MorphConnection tail = Chain(3, 2, 3);
  tail.terminal = true;
  g.connections.push_back(tail);
  const Phenotype p = BuildPhenotype(g, 100);
  ASSERT_EQ(CountNode(p, 2), 1);
  for (const auto& part : p.parts) {
    if (part.node == 2) {
      EXPECT_EQ(p.parts[part.parent].depth, 3);
    }
  }
  // Without the flag every copy of B gets a C.
  g.connections[2].terminal = false;
  EXPECT_EQ(CountNode(BuildPhenotype(g, 100), 2), 3);
}

TEST(PhenotypeTest, TerminalConnectionsOfNodesOffCyclesAlwaysApply) {
  // B is on no cycle: its one copy is its last, whatever its recursive limit says.
  Genome g;
  g.root = 1;
  g.nodes = {Box(1, 0.4, 0.4, 0.4), Box(2, 0.4, 0.3, 0.3, JointType::kHinge, 3),
             Box(3, 0.2, 0.2, 0.2)};
  MorphConnection tail = Chain(2, 2, 3);
  tail.terminal = true;
  g.connections = {Chain(1, 1, 2), tail};
  EXPECT_EQ(CountNode(BuildPhenotype(g, 100), 2), 1);
  g.nodes[1].recursive_limit = 1;
  EXPECT_EQ(CountNode(BuildPhenotype(g, 100), 2), 1);
}

TEST(PhenotypeTest, StopsAtThePartLimit) {
  Genome g = Figure211(5);
  g.connections[0].reflect = {true, true, true};  // 1 + 8 * 5 = 41 parts
  EXPECT_EQ(BuildPhenotype(g, 100).parts.size(), 41u);
  const Phenotype p = BuildPhenotype(g, 40);
  EXPECT_TRUE(p.truncated);
  EXPECT_EQ(p.parts.size(), 40u);
}

// The server's predicted cost of a task (task_order.h) counts the parts without placing them:
// the same count as building them, on random creatures grown by mutation and at part limits
// that cut them short.
TEST(PhenotypeTest, APartCountIsTheBuiltPhenotypesSize) {
  NeatParameters params;
  params.morphology_mutation.add_node_probability = 0.5;
  MarkingCounters markings;
  Random rng(11);
  int truncated = 0;
  for (int i = 0; i < 200; ++i) {
    Genome g = RandomCreature(params, markings, rng);
    for (int m = 0; m < i % 20; ++m) MutateCreature(g, params, markings, rng);
    for (const int max_parts : {1, 5, 20, 200}) {
      const Phenotype built = BuildPhenotype(g, max_parts);
      truncated += built.truncated;
      ASSERT_EQ(PartCount(g, max_parts), static_cast<int>(built.parts.size()))
          << "creature " << i << " at " << max_parts << " parts";
    }
  }
  EXPECT_GT(truncated, 200) << "the limits cut some creatures short";
  Genome reflected = Figure211(5);
  reflected.connections[0].reflect = {true, true, true};
  EXPECT_EQ(PartCount(reflected, 100), 41);
  EXPECT_EQ(PartCount(reflected, 40), 40);
}

// The validity test's quick refusal: a phenotype that would be truncated is found by counting
// its parts first; any other is built as BuildPhenotype builds it, and the test says the same.
TEST(PhenotypeTest, APhenotypeWithinItsPartLimitIsBuiltAsBeforeAndOneBeyondItIsNot) {
  NeatParameters params;
  params.morphology_mutation.add_node_probability = 0.5;
  MarkingCounters markings;
  Random rng(12);
  int refused = 0, built = 0;
  for (int i = 0; i < 200; ++i) {
    Genome g = RandomCreature(params, markings, rng);
    for (int m = 0; m < i % 20; ++m) MutateCreature(g, params, markings, rng);
    for (const int max_parts : {1, 5, 20}) {
      const Phenotype full = BuildPhenotype(g, max_parts);
      const std::optional<Phenotype> within = BuildPhenotypeWithin(g, max_parts);
      ASSERT_EQ(within.has_value(), !full.truncated) << "creature " << i << " at " << max_parts;
      ValidityOptions options;
      options.max_parts = max_parts;
      const ValidityResult quick = TestValidity(g, options);
      const ValidityResult slow = TestValidity(full, options);
      EXPECT_EQ(quick.valid, slow.valid) << "creature " << i << " at " << max_parts;
      EXPECT_EQ(quick.reason, slow.reason) << "creature " << i << " at " << max_parts;
      if (!within) {
        ++refused;
        continue;
      }
      ++built;
      ASSERT_EQ(within->parts.size(), full.parts.size());
      for (std::size_t k = 0; k < full.parts.size(); ++k) {
        EXPECT_EQ(within->parts[k].node, full.parts[k].node);
        EXPECT_EQ(within->parts[k].parent, full.parts[k].parent);
        EXPECT_EQ(within->parts[k].position, full.parts[k].position);
        EXPECT_EQ(within->parts[k].frame, full.parts[k].frame);
        EXPECT_EQ(within->parts[k].half_extents, full.parts[k].half_extents);
      }
    }
  }
  EXPECT_GT(refused, 100);
  EXPECT_GT(built, 100);
}

TEST(PhenotypeTest, NodeSizesOverrideTheGenome) {
  const Genome g = Figure211(2);
  const std::vector<Eigen::Vector3d> sizes = {{0.6, 0.6, 0.6}, {0.8, 0.3, 0.3}};
  const Phenotype p = BuildPhenotype(g, 10, &sizes);
  ExpectVec(p.parts[1].half_extents, {0.4, 0.15, 0.15});
  ExpectVec(p.parts[2].position, {0.3 + 0.8 + 0.4, 0, 0});
}

TEST(PhenotypeTest, TheBodyPlanSaysWhetherReflectionAndRecursionAreUsed) {
  // A node copied four times along a chain (Fig. 2.11a): recursion, no reflection.
  const BodyPlan chain = BodyPlanOf(BuildPhenotype(Figure211(4), 100));
  EXPECT_TRUE(chain.recursion);
  EXPECT_FALSE(chain.reflection);
  // One child, mirrored: reflection; its mirrored copy is not a second copy of the node.
  Genome mirrored = Figure211(1);
  mirrored.connections[0].reflect = {false, true, false};
  const Phenotype p = BuildPhenotype(mirrored, 100);
  ASSERT_EQ(p.parts.size(), 3u);
  EXPECT_EQ(p.parts[1].reflection, 0);
  EXPECT_EQ(p.parts[2].reflection, 2);  // mirrored in y
  const BodyPlan plan = BodyPlanOf(p);
  EXPECT_TRUE(plan.reflection);
  EXPECT_FALSE(plan.recursion);
  // Two connections to one node: recursion without a cycle.
  Genome twice = Figure211(1);
  twice.connections.push_back(Chain(3, 1, 2));
  twice.connections.back().parent_anchor = {kPi, 0.0};
  twice.connections.back().child_anchor = {0.0, 0.0};
  EXPECT_TRUE(BodyPlanOf(BuildPhenotype(twice, 100)).recursion);
  // A single box uses neither.
  Genome box = Figure211(1);
  box.connections.clear();
  const BodyPlan none = BodyPlanOf(BuildPhenotype(box, 100));
  EXPECT_FALSE(none.reflection || none.recursion);
}

}  // namespace
}  // namespace ero

// Phenotype construction (thesis 2.2.1, Figs. 2.10-2.12): the genotype graph unrolled
// depth-first from the root within recursive limits, with terminal connections, reflections
// and cumulative scaling, rotation and reflection, into a tree of placed boxes.
//
// A Phenotype is an immutable description (positions at the start of a simulation); the
// simulation keeps the moving state. Pure code: no ODE, no I/O.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "common/genome/genome.h"

namespace ero {

struct PhenotypePart {
  int node = 0;         // index into Genome::nodes
  int parent = -1;      // index of the parent part; -1 for the root
  int connection = -1;  // index into Genome::connections of the joint to the parent
  int depth = 0;        // edges from the root
  double scale = 1.0;   // cumulative scale factor
  // Which copy of its connection's child it is: 0 the original, else the mask of the axes of
  // the parent's frame it is mirrored in (bit 0 x, 1 y, 2 z; 2.2.1's reflection flags).
  int reflection = 0;
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // metres, scale applied
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // centre, world
  // Part-local to world. Orthogonal; its determinant is -1 when an odd number of reflections
  // lies on the path from the root (the box itself is symmetric, so only frames are mirrored).
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();

  // The joint to the parent (parent >= 0).
  JointType joint = JointType::kFixed;
  Eigen::Vector3d joint_anchor = Eigen::Vector3d::Zero();  // world
  // Columns n, u, v of the child's anchor frame as rotation axes in world coordinates: mirrored
  // parts use the axial-vector rule (det(frame) * frame * axis), so a mirrored copy turning by
  // the same angle about its axes moves as the mirror image of the original (docs/physics.md).
  Eigen::Matrix3d joint_axes = Eigen::Matrix3d::Identity();

  bool mirrored() const { return frame.determinant() < 0.0; }
  double volume() const { return 8.0 * half_extents.prod(); }
  // A proper rotation with the same box: the frame with its z axis flipped when mirrored.
  Eigen::Matrix3d rotation() const;
};

struct Phenotype {
  std::vector<PhenotypePart> parts;  // depth-first preorder; parts[0] is the root
  // True when construction stopped because it would exceed the part limit.
  bool truncated = false;

  // Indices of the parts whose parent is `part`, in construction order.
  std::vector<int> Children(int part) const;
  // Volume-weighted centre of the parts (the centre of mass at uniform density).
  Eigen::Vector3d CentreOfVolume() const;
};

// Builds the phenotype of a valid genome, stopping (truncated = true) once more than `max_parts`
// parts would be created; the parts built so far are kept. `node_sizes`, when given, replaces
// the genome's box sizes (one entry per genome node; used by lifetime learning, 3.2).
Phenotype BuildPhenotype(const Genome& genome, int max_parts,
                         const std::vector<Eigen::Vector3d>* node_sizes = nullptr);

// How a body uses 2.2.1's encoding (docs/data.md): reflection, some part a mirrored copy made by
// a connection's reflection flag; recursion, some genome node copied more than once, mirrored
// copies not counted (a node that recurs along a chain, or two connections to one node).
struct BodyPlan {
  bool reflection = false;
  bool recursion = false;
};
BodyPlan BodyPlanOf(const Phenotype& phenotype);

// BuildPhenotype(genome, max_parts).parts.size(), without placing the parts.
int PartCount(const Genome& genome, int max_parts);

// BuildPhenotype(genome, max_parts), or none when it would be truncated (more than max_parts
// parts), found by counting them first without placing any: the validity test's quick refusal.
std::optional<Phenotype> BuildPhenotypeWithin(const Genome& genome, int max_parts);

// The rotation about the anchor axes n, u, v (in that order) of a connection's angles.
Eigen::Matrix3d ConnectionRotation(const Eigen::Vector3d& angles);

}  // namespace ero

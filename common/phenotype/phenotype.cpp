#include "common/phenotype/phenotype.h"

#include <cassert>

#include <Eigen/Geometry>

#include "common/phenotype/anchor.h"

namespace ero {

Eigen::Matrix3d PhenotypePart::rotation() const {
  Eigen::Matrix3d r = frame;
  if (mirrored()) r.col(2) = -r.col(2);
  return r;
}

std::vector<int> Phenotype::Children(int part) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].parent == part) out.push_back(static_cast<int>(i));
  }
  return out;
}

Eigen::Vector3d Phenotype::CentreOfVolume() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double volume = 0.0;
  for (const PhenotypePart& p : parts) {
    sum += p.volume() * p.position;
    volume += p.volume();
  }
  return volume > 0.0 ? Eigen::Vector3d(sum / volume) : Eigen::Vector3d::Zero();
}

Eigen::Matrix3d ConnectionRotation(const Eigen::Vector3d& angles) {
  // In anchor coordinates n = e_x, u = e_y, v = e_z; rotate about n first, then u, then v.
  return (Eigen::AngleAxisd(angles.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(angles.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(angles.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

namespace {

class Builder {
 public:
  // `place`: false leaves every part but the root unplaced (its node alone), for a count.
  Builder(const Genome& genome, int max_parts, const std::vector<Eigen::Vector3d>* node_sizes,
          bool place = true)
      : genome_(genome), max_parts_(max_parts), node_sizes_(node_sizes), place_(place),
        outgoing_(genome.nodes.size()), node_index_(genome.connections.size()),
        counts_(genome.nodes.size(), 0), on_cycle_(genome.nodes.size(), false) {
    // Outgoing connections of every node in genome order, so construction is deterministic.
    for (std::size_t c = 0; c < genome.connections.size(); ++c) {
      const int source = genome.FindNode(genome.connections[c].source);
      outgoing_[source].push_back(static_cast<int>(c));
      node_index_[c] = genome.FindNode(genome.connections[c].target);
    }
    // A node lies on a cycle when it can reach itself along connections.
    const std::size_t n = genome.nodes.size();
    std::vector<bool> seen;
    std::vector<int> stack;
    for (std::size_t start = 0; start < n; ++start) {
      seen.assign(n, false);
      stack.assign(1, static_cast<int>(start));
      while (!stack.empty() && !on_cycle_[start]) {
        const int node = stack.back();
        stack.pop_back();
        for (int c : outgoing_[node]) {
          const int next = node_index_[c];
          if (next == static_cast<int>(start)) on_cycle_[start] = true;
          if (!seen[next]) {
            seen[next] = true;
            stack.push_back(next);
          }
        }
      }
    }
  }

  // Whether the phenotype has more than max_parts parts, counted without placing them; the
  // builder is then as new (placing as it was made to).
  bool Exceeds() {
    const bool place = place_;
    place_ = false;
    const bool truncated = Build().truncated;
    place_ = place;
    phenotype_ = {};
    return truncated;
  }

  Phenotype Build() {
    const int root = genome_.FindNode(genome_.root);
    PhenotypePart part;
    part.node = root;
    part.half_extents = Size(root) / 2.0;
    phenotype_.parts.push_back(part);
    counts_[root] = 1;
    Expand(0);
    return std::move(phenotype_);
  }

 private:
  Eigen::Vector3d Size(int node) const {
    return node_sizes_ ? (*node_sizes_)[node] : genome_.nodes[node].size;
  }

  // Adds the children of part `index` depth-first, within the recursive limits.
  void Expand(int index) {
    const int node = phenotype_.parts[index].node;
    for (int c : outgoing_[node]) {
      const MorphConnection& connection = genome_.connections[c];
      const int target = node_index_[c];
      // Terminal connections only leave the last recursive copy of their source (Fig. 2.10): the
      // copy at its recursive limit, or any copy of a node that no cycle leads back to. No
      // connection passes through a node more often than its recursive limit.
      if (connection.terminal && on_cycle_[node] &&
          counts_[node] < genome_.nodes[node].recursive_limit) {
        continue;
      }
      if (counts_[target] >= genome_.nodes[target].recursive_limit) continue;

      // The original and every mirrored copy: 1, 2, 4 or 8 children.
      for (int mask = 0; mask < 8; ++mask) {
        bool wanted = true;
        for (int axis = 0; axis < 3; ++axis) {
          if ((mask >> axis & 1) && !connection.reflect[axis]) wanted = false;
        }
        if (!wanted) continue;
        if (static_cast<int>(phenotype_.parts.size()) >= max_parts_) {
          phenotype_.truncated = true;
          return;
        }
        if (place_) {
          Eigen::Vector3d mirror;
          for (int axis = 0; axis < 3; ++axis) mirror[axis] = (mask >> axis & 1) ? -1.0 : 1.0;
          phenotype_.parts.push_back(Place(index, c, target, mirror));
        } else {
          phenotype_.parts.emplace_back().node = target;
        }
        const int child = static_cast<int>(phenotype_.parts.size()) - 1;
        ++counts_[target];
        Expand(child);
        --counts_[target];
        if (phenotype_.truncated) return;
      }
    }
  }

  // The child of `parent_index` through connection `c`, mirrored by diag(`mirror`) in the
  // parent's frame.
  PhenotypePart Place(int parent_index, int c, int target, const Eigen::Vector3d& mirror) const {
    const PhenotypePart& parent = phenotype_.parts[parent_index];
    const MorphConnection& connection = genome_.connections[c];

    PhenotypePart child;
    child.node = target;
    child.parent = parent_index;
    child.connection = c;
    child.depth = parent.depth + 1;
    for (int axis = 0; axis < 3; ++axis) child.reflection |= mirror[axis] < 0.0 ? 1 << axis : 0;
    child.joint = genome_.nodes[target].joint;
    child.scale = parent.scale * connection.scale;
    child.half_extents = Size(target) * child.scale / 2.0;

    // Align: the child's anchor meets the parent's with opposite normals (n -> -n, u -> u,
    // v -> -v), then the connection's rotation turns the child about the parent's anchor.
    const AnchorFrame pa = ComputeAnchor(connection.parent_anchor, parent.half_extents);
    const AnchorFrame ca = ComputeAnchor(connection.child_anchor, child.half_extents);
    const Eigen::Matrix3d flip = Eigen::Vector3d(-1.0, 1.0, -1.0).asDiagonal();
    const Eigen::Matrix3d target_axes = pa.axes * ConnectionRotation(connection.rotation) * flip;
    const Eigen::Matrix3d local_rotation = target_axes * ca.axes.transpose();
    const Eigen::Vector3d local_centre = pa.point - local_rotation * ca.point;

    // Reflect in the parent's frame, then place in the world; both accumulate down the subtree.
    const Eigen::Matrix3d s = mirror.asDiagonal();
    child.frame = parent.frame * s * local_rotation;
    child.position = parent.position + parent.frame * (s * local_centre);
    child.joint_anchor = parent.position + parent.frame * (s * pa.point);
    const double parity = child.frame.determinant() < 0.0 ? -1.0 : 1.0;
    child.joint_axes = parity * child.frame * ca.axes;
    return child;
  }

  const Genome& genome_;
  const int max_parts_;
  const std::vector<Eigen::Vector3d>* node_sizes_;
  bool place_;
  std::vector<std::vector<int>> outgoing_;  // per node: connection indices
  std::vector<int> node_index_;             // per connection: target node index
  std::vector<int> counts_;                 // per node: copies on the current path
  std::vector<bool> on_cycle_;              // per node: whether a cycle leads back to it
  Phenotype phenotype_;
};

}  // namespace

Phenotype BuildPhenotype(const Genome& genome, int max_parts,
                         const std::vector<Eigen::Vector3d>* node_sizes) {
  assert(!node_sizes || node_sizes->size() == genome.nodes.size());
  return Builder(genome, max_parts, node_sizes).Build();
}

BodyPlan BodyPlanOf(const Phenotype& phenotype) {
  BodyPlan plan;
  // Parts on no mirrored copy's path, counted per genome node.
  std::vector<bool> original(phenotype.parts.size(), false);
  std::vector<int> copies;
  for (std::size_t i = 0; i < phenotype.parts.size(); ++i) {
    const PhenotypePart& p = phenotype.parts[i];
    if (p.reflection != 0) plan.reflection = true;
    original[i] = p.reflection == 0 && (p.parent < 0 || original[static_cast<std::size_t>(p.parent)]);
    if (!original[i]) continue;
    const auto node = static_cast<std::size_t>(p.node);
    if (copies.size() <= node) copies.resize(node + 1, 0);
    if (++copies[node] > 1) plan.recursion = true;
  }
  return plan;
}

int PartCount(const Genome& genome, int max_parts) {
  return static_cast<int>(Builder(genome, max_parts, nullptr, false).Build().parts.size());
}

std::optional<Phenotype> BuildPhenotypeWithin(const Genome& genome, int max_parts) {
  Builder builder(genome, max_parts, nullptr);
  if (builder.Exceeds()) return std::nullopt;
  return builder.Build();
}

}  // namespace ero

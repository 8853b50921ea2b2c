#include "server/neat/creature_operators.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include "server/neat/network_operators.h"

namespace ero {
namespace {

constexpr double kPi = std::numbers::pi;

// Uniform integer in [lo, hi].
int UniformInt(int lo, int hi, Random& rng) {
  return lo + static_cast<int>(rng.Below(static_cast<std::uint64_t>(hi - lo + 1)));
}

// Wraps `v` into [lo, hi).
double Wrap(double v, double lo, double hi) {
  const double span = hi - lo;
  double w = std::fmod(v - lo, span);
  if (w < 0.0) w += span;
  return lo + w;
}

// Grows a box until its volume is allowed: the sides below the limit grow by a common factor;
// when one reaches the limit the others make up the rest (at most three rounds).
void FixVolume(Eigen::Vector3d& size, const GenomeLimits& limits) {
  for (int i = 0; i < 3; ++i) size[i] = std::clamp(size[i], 1e-3, limits.max_side);
  const double target = limits.min_volume * (1.0 + 1e-9);
  for (int round = 0; round < 3 && size.prod() < target; ++round) {
    int free = 0;
    for (int i = 0; i < 3; ++i) free += size[i] < limits.max_side;
    if (free == 0) break;
    const double grow = std::pow(target / size.prod(), 1.0 / free);
    for (int i = 0; i < 3; ++i) {
      if (size[i] < limits.max_side) size[i] = std::min(size[i] * grow, limits.max_side);
    }
  }
}

// Table A.2: a mutated value is replaced by a random one with the replacement probability, or
// else perturbed by a normal with sd x / 2 of its range; angles wrap, others are clamped.
double MutateValue(double value, double lo, double hi, bool circular,
                   const MorphologyMutationParameters& p, Random& rng) {
  if (rng.Chance(p.value_replacement_probability)) return rng.Uniform(lo, hi);
  const double moved = value + rng.Normal(0.0, p.value_perturbation / 2.0 * (hi - lo));
  return circular ? Wrap(moved, lo, hi) : std::clamp(moved, lo, hi);
}

int MutateRecursiveLimit(int value, const NeatParameters& params, Random& rng) {
  const int max = params.limits.max_recursive_limit;
  if (rng.Chance(params.morphology_mutation.value_replacement_probability)) {
    return UniformInt(1, max, rng);
  }
  const double moved =
      value + rng.Normal(0.0, params.morphology_mutation.value_perturbation / 2.0 * (max - 1));
  return std::clamp(static_cast<int>(std::lround(moved)), 1, max);
}

// The genome's nodes with the root first, the others in list order (Sims's row).
std::vector<int> RootFirst(const Genome& g) {
  std::vector<int> order = {g.FindNode(g.root)};
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    if (static_cast<int>(i) != order[0]) order.push_back(static_cast<int>(i));
  }
  return order;
}

// Drops nodes the root cannot reach and the connections of dropped nodes.
void RemoveUnreachable(Genome& g) {
  std::set<std::uint32_t> reached = {g.root};
  bool grew = true;
  while (grew) {
    grew = false;
    for (const MorphConnection& c : g.connections) {
      if (reached.count(c.source) && reached.insert(c.target).second) grew = true;
    }
  }
  std::erase_if(g.nodes, [&](const MorphNode& n) { return !reached.count(n.marking); });
  std::erase_if(g.connections, [&](const MorphConnection& c) { return !reached.count(c.source); });
}

}  // namespace

MorphNode RandomNode(const NeatParameters& params, MarkingCounters& markings, Random& rng) {
  const CreatureGenerationParameters& p = params.creature;
  MorphNode node;
  node.marking = markings.NextNode();
  for (int attempt = 0; attempt < 100; ++attempt) {
    for (int i = 0; i < 3; ++i) node.size[i] = rng.Uniform(p.min_side, p.max_side);
    if (node.size.prod() >= params.limits.min_volume) break;
  }
  FixVolume(node.size, params.limits);
  node.joint = static_cast<JointType>(rng.Below(kJointTypeCount));
  node.recursive_limit =
      UniformInt(1, std::min(p.max_initial_recursive_limit, params.limits.max_recursive_limit), rng);
  node.network = RandomNetwork(params.network, params.limits, false, markings, rng);
  return node;
}

MorphConnection RandomConnection(std::uint32_t source, std::uint32_t target,
                                 const NeatParameters& params, MarkingCounters& markings,
                                 Random& rng) {
  const CreatureGenerationParameters& p = params.creature;
  MorphConnection c;
  c.marking = markings.NextConnection();
  c.source = source;
  c.target = target;
  c.parent_anchor = {rng.Uniform(0.0, 2.0 * kPi), rng.Uniform(-kPi / 2, kPi / 2)};
  c.child_anchor = {rng.Uniform(0.0, 2.0 * kPi), rng.Uniform(-kPi / 2, kPi / 2)};
  for (int i = 0; i < 3; ++i) c.rotation[i] = rng.Uniform(-p.max_initial_tilt, p.max_initial_tilt);
  c.scale = std::clamp(rng.Uniform(p.min_initial_scale, p.max_initial_scale),
                       params.limits.min_scale, params.limits.max_scale);
  c.terminal = rng.Chance(p.terminal_probability);
  for (int i = 0; i < 3; ++i) c.reflect[i] = rng.Chance(p.reflections_per_connection / 3.0);
  return c;
}

Genome RandomCreature(const NeatParameters& params, MarkingCounters& markings, Random& rng) {
  Genome g;
  // A.1.1 (1-2): the root and the brain.
  g.nodes.push_back(RandomNode(params, markings, rng));
  g.root = g.nodes[0].marking;
  g.brain = RandomNetwork(params.network, params.limits, true, markings, rng);
  // A.1.1 (3-6): each new node hangs from a random existing one.
  const int nodes = std::clamp(params.creature.node_count, 1, params.limits.max_nodes);
  while (static_cast<int>(g.nodes.size()) < nodes) {
    const std::uint32_t parent = g.nodes[rng.Index(g.nodes.size())].marking;
    g.nodes.push_back(RandomNode(params, markings, rng));
    g.connections.push_back(RandomConnection(parent, g.nodes.back().marking, params, markings, rng));
  }
  // A.1.1 (7-9): random connections until there are enough.
  const int connections = std::min(params.creature.connection_count, params.limits.max_connections);
  while (static_cast<int>(g.connections.size()) < connections) {
    const std::uint32_t a = g.nodes[rng.Index(g.nodes.size())].marking;
    const std::uint32_t b = g.nodes[rng.Index(g.nodes.size())].marking;
    g.connections.push_back(RandomConnection(a, b, params, markings, rng));
  }
  return g;
}

Genome MinimalCreature(MarkingCounters& markings) {
  Genome g;
  MorphNode node;
  node.marking = markings.NextNode();
  node.size = {0.5, 0.5, 0.5};
  node.joint = JointType::kHinge;
  g.nodes.push_back(node);
  g.root = node.marking;
  return g;
}

void MutateCreature(Genome& genome, const NeatParameters& params, MarkingCounters& markings,
                    Random& rng) {
  const MorphologyMutationParameters& p = params.morphology_mutation;
  const GenomeLimits& limits = params.limits;
  auto room_for = [&](int nodes, int connections) {
    return static_cast<int>(genome.nodes.size()) + nodes <= limits.max_nodes &&
           static_cast<int>(genome.connections.size()) + connections <= limits.max_connections;
  };
  auto random_node = [&] { return genome.nodes[rng.Index(genome.nodes.size())].marking; };

  // A.1.2 (1): a new node, joined by one incoming or by one incoming and one outgoing
  // connection.
  if (rng.Chance(p.add_node_probability) && room_for(1, 2)) {
    const std::uint32_t parent = random_node();
    genome.nodes.push_back(RandomNode(params, markings, rng));
    const std::uint32_t added = genome.nodes.back().marking;
    genome.connections.push_back(RandomConnection(parent, added, params, markings, rng));
    if (rng.Chance(0.5)) {
      genome.connections.push_back(RandomConnection(added, random_node(), params, markings, rng));
    }
  }
  // A.1.2 (2): a new connection between two random nodes.
  if (rng.Chance(p.add_connection_probability) && room_for(0, 1)) {
    const std::uint32_t a = random_node();
    const std::uint32_t b = random_node();
    genome.connections.push_back(RandomConnection(a, b, params, markings, rng));
  }

  const std::size_t nodes = genome.nodes.size();
  const std::size_t connections = genome.connections.size();
  // A.1.2 (3-4): parameters shaping the phenotype graph, k_p of them on average: recursive
  // limits, terminal flags, reflection flags.
  const double structural = static_cast<double>(nodes + 4 * connections);
  const double p_structure = std::min(1.0, p.structure_amount / structural);
  for (MorphNode& node : genome.nodes) {
    if (rng.Chance(p_structure)) {
      node.recursive_limit = MutateRecursiveLimit(node.recursive_limit, params, rng);
    }
  }
  for (MorphConnection& c : genome.connections) {
    if (rng.Chance(p_structure)) c.terminal = !c.terminal;
    for (int axis = 0; axis < 3; ++axis) {
      if (rng.Chance(p_structure)) c.reflect[axis] = !c.reflect[axis];
    }
  }
  // A.1.2 (5): the other morphological parameters, k_m of them on average: box sides and joint
  // types; anchors, rotations and scale factors.
  const double morphological = static_cast<double>(4 * nodes + 8 * connections);
  const double p_morph = std::min(1.0, p.morphology_amount / morphological);
  for (MorphNode& node : genome.nodes) {
    bool resized = false;
    for (int axis = 0; axis < 3; ++axis) {
      if (rng.Chance(p_morph)) {
        node.size[axis] = MutateValue(node.size[axis], 0.0, limits.max_side, false, p, rng);
        resized = true;
      }
    }
    if (resized) FixVolume(node.size, limits);
    if (rng.Chance(p_morph)) {
      // A categorical value: always another joint type.
      const int other = static_cast<int>(rng.Below(kJointTypeCount - 1));
      node.joint = static_cast<JointType>(other >= static_cast<int>(node.joint) ? other + 1 : other);
    }
  }
  for (MorphConnection& c : genome.connections) {
    for (AnchorAngles* anchor : {&c.parent_anchor, &c.child_anchor}) {
      if (rng.Chance(p_morph)) anchor->alpha = MutateValue(anchor->alpha, 0.0, 2 * kPi, true, p, rng);
      if (rng.Chance(p_morph)) {
        anchor->beta = MutateValue(anchor->beta, -kPi / 2, kPi / 2, false, p, rng);
      }
    }
    for (int axis = 0; axis < 3; ++axis) {
      if (rng.Chance(p_morph)) {
        c.rotation[axis] = MutateValue(c.rotation[axis], -limits.max_rotation, limits.max_rotation,
                                       true, p, rng);
      }
    }
    if (rng.Chance(p_morph)) {
      c.scale = MutateValue(c.scale, limits.min_scale, limits.max_scale, false, p, rng);
    }
  }
  // A.1.2 (6): controllers, k_c of them on average (every node's and the brain).
  const double p_controller = std::min(1.0, p.controller_amount / static_cast<double>(nodes + 1));
  for (MorphNode& node : genome.nodes) {
    if (rng.Chance(p_controller)) {
      MutateNetwork(node.network, params.network_mutation, limits, false, markings, rng);
    }
  }
  if (rng.Chance(p_controller)) {
    MutateNetwork(genome.brain, params.network_mutation, limits, true, markings, rng);
  }
}

Genome RecombineCreatures(const Genome& fitter, const Genome& other, Random& rng) {
  Genome child = fitter;
  // Matching nodes: joint type, shape and recursive limit from either parent; networks mixed.
  for (std::size_t k = 0; k < child.nodes.size(); ++k) {
    MorphNode& node = child.nodes[k];
    const int match = other.FindNode(node.marking);
    if (match < 0) continue;
    const MorphNode& theirs = other.nodes[match];
    if (rng.Chance(0.5)) node.joint = theirs.joint;
    if (rng.Chance(0.5)) node.size = theirs.size;
    if (rng.Chance(0.5)) node.recursive_limit = theirs.recursive_limit;
    RecombineNetworkInto(node.network, fitter.nodes[k].network, theirs.network, rng);
  }
  // Matching connections: terminal flag, anchors, scale, reflection flags, rotation.
  for (MorphConnection& c : child.connections) {
    const int match = other.FindConnection(c.marking);
    if (match < 0) continue;
    const MorphConnection& theirs = other.connections[match];
    if (rng.Chance(0.5)) c.terminal = theirs.terminal;
    if (rng.Chance(0.5)) c.parent_anchor = theirs.parent_anchor;
    if (rng.Chance(0.5)) c.child_anchor = theirs.child_anchor;
    if (rng.Chance(0.5)) c.scale = theirs.scale;
    if (rng.Chance(0.5)) c.reflect = theirs.reflect;
    if (rng.Chance(0.5)) c.rotation = theirs.rotation;
  }
  RecombineNetworkInto(child.brain, fitter.brain, other.brain, rng);
  return child;
}

Genome SimsCrossover(const Genome& a, const Genome& b, const GenomeLimits& limits,
                     MarkingCounters& markings, Random& rng) {
  const std::vector<int> row_a = RootFirst(a);
  const std::vector<int> row_b = RootFirst(b);
  // The child's row: the first `cut` nodes of a, then b's from position `cut` on.
  const int cut = 1 + static_cast<int>(rng.Below(row_a.size()));
  struct Slot {
    const Genome* parent;
    int node;  // index in the parent
  };
  std::vector<Slot> row;
  for (int i = 0; i < cut; ++i) row.push_back({&a, row_a[i]});
  for (std::size_t i = cut; i < row_b.size(); ++i) row.push_back({&b, row_b[i]});

  Genome child;
  std::vector<std::uint32_t> marking;
  for (const Slot& slot : row) {
    MorphNode node = slot.parent->nodes[slot.node];
    node.marking = markings.NextNode();
    marking.push_back(node.marking);
    child.nodes.push_back(std::move(node));
  }
  child.root = child.nodes.front().marking;
  child.brain = a.brain;
  // Connections travel with their source and point at the same position, or anywhere if the
  // child has no node there.
  for (std::size_t i = 0; i < row.size(); ++i) {
    const Genome& parent = *row[i].parent;
    const std::vector<int>& parent_row = row[i].parent == &a ? row_a : row_b;
    for (const MorphConnection& c : parent.connections) {
      if (parent.FindNode(c.source) != row[i].node) continue;
      if (static_cast<int>(child.connections.size()) >= limits.max_connections) break;
      const int target = parent.FindNode(c.target);
      const auto position = static_cast<std::size_t>(
          std::find(parent_row.begin(), parent_row.end(), target) - parent_row.begin());
      MorphConnection copy = c;
      copy.marking = markings.NextConnection();
      copy.source = marking[i];
      copy.target = position < row.size() ? marking[position] : marking[rng.Index(row.size())];
      child.connections.push_back(copy);
    }
  }
  RemoveUnreachable(child);
  return child;
}

Genome SimsGrafting(const Genome& a, const Genome& b, const GenomeLimits& limits,
                    MarkingCounters& markings, Random& rng) {
  Genome child = a;
  const int graft = rng.Index(b.nodes.size());
  // b's subgraph reachable from the grafted node, copied with fresh markings.
  std::map<std::uint32_t, std::uint32_t> renamed;
  std::vector<int> stack = {graft};
  renamed[b.nodes[graft].marking] = 0;
  std::vector<int> order;
  while (!stack.empty()) {
    const int at = stack.back();
    stack.pop_back();
    order.push_back(at);
    for (const MorphConnection& c : b.connections) {
      if (c.source != b.nodes[at].marking || renamed.count(c.target)) continue;
      renamed[c.target] = 0;
      stack.push_back(b.FindNode(c.target));
    }
  }
  std::sort(order.begin(), order.end());
  if (child.nodes.size() + order.size() > static_cast<std::size_t>(limits.max_nodes)) return a;
  for (int index : order) {
    MorphNode node = b.nodes[index];
    const std::uint32_t fresh = markings.NextNode();
    renamed[node.marking] = fresh;
    node.marking = fresh;
    child.nodes.push_back(std::move(node));
  }
  for (const MorphConnection& c : b.connections) {
    if (!renamed.count(c.source)) continue;
    MorphConnection copy = c;
    copy.marking = markings.NextConnection();
    copy.source = renamed[c.source];
    copy.target = renamed[c.target];
    child.connections.push_back(copy);
  }
  // Redirect one of a's connections to the graft, or hang it from a random node of a.
  const std::uint32_t graft_marking = renamed[b.nodes[graft].marking];
  if (!a.connections.empty()) {
    child.connections[rng.Index(a.connections.size())].target = graft_marking;
  } else {
    MorphConnection c = b.connections.empty() ? MorphConnection{} : b.connections[0];
    c.marking = markings.NextConnection();
    c.source = a.nodes[rng.Index(a.nodes.size())].marking;
    c.target = graft_marking;
    child.connections.push_back(c);
  }
  RemoveUnreachable(child);
  if (child.connections.size() > static_cast<std::size_t>(limits.max_connections)) return a;
  return child;
}

}  // namespace ero

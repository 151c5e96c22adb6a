// §4.5's merge of interfacing parts in general: leaves that share caps, whichever cuts made them,
// become one part when their union prints from one of their directions or another one.
// Siblings that make up their parent are merged by post_process already; this finds the rest (a
// part cut off early and one cut from its neighbour later), which the cut tree does not hold as one
// piece.

#include "search.hpp"
#include "union_cut.hpp"

#include <splitprint/core/errors.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace splitprint::core::partition {

namespace {

// The input piece a leaf was cut from.
const Node* root_of(const Node& leaf) {
  const Node* n = &leaf;
  while (n->parent) n = n->parent.get();
  return n;
}

// Every plane that cut the leaves' ancestors, once each, in the order met.
std::vector<Plane> cutting_planes(const std::vector<NodePtr>& leaves) {
  std::vector<Plane> planes;
  auto add = [&](const Plane& p) {
    const bool known = std::any_of(planes.begin(), planes.end(), [&](const Plane& q) {
      return q.normal == p.normal && q.offset == p.offset;
    });
    if (!known) planes.push_back(p);
  };
  for (const NodePtr& leaf : leaves) {
    for (const Node* n = leaf.get(); n->parent; n = n->parent.get()) {
      add(n->cut);
      for (const Plane& p : n->cut_union_with) add(p);
    }
  }
  return planes;
}

// Which leaf each cell lies in, or empty when some cell fits none. A cell with a piece of the
// input's surface belongs to the leaf whose surface holds the centre of its largest such triangle
// (off every plane, so inside one leaf's patch); a cell bounded by planes alone is convex and
// belongs to the leaf holding its vertices' mean.
std::vector<int> leaf_of_cells(const CellComplex& complex, const std::vector<const Mesh*>& leaves, double on_plane,
                               double near) {
  std::vector<BoundingBox> boxes;
  for (const Mesh* leaf : leaves) boxes.push_back(bounding_box(*leaf));
  std::vector<int> owner;
  for (const CellComplex::Cell& cell : complex.cells()) {
    const Mesh& mesh = *cell.mesh;
    double largest = 0.0;
    std::optional<Vec3> probe;
    for (auto f : mesh.faces()) {
      const auto [a, b, c] = triangle_corners(mesh, f);
      const bool on_a_plane = std::any_of(complex.planes().begin(), complex.planes().end(), [&](const Plane& p) {
        return std::abs(p.signed_distance(a)) <= on_plane && std::abs(p.signed_distance(b)) <= on_plane &&
               std::abs(p.signed_distance(c)) <= on_plane;
      });
      const double area = 0.5 * (b - a).cross(c - a).norm();
      if (!on_a_plane && area > largest) {
        largest = area;
        probe = (a + b + c) / 3.0;
      }
    }
    int best = -1;
    if (probe) {
      double best_d2 = near * near;
      for (std::size_t i = 0; i < leaves.size(); ++i) {
        const double box_d = distance_to_box(*probe, boxes[i]);
        if (box_d * box_d > best_d2) continue;
        const double d2 = surface_distance_squared(*probe, *leaves[i]);
        if (d2 <= best_d2) {
          best_d2 = d2;
          best = static_cast<int>(i);
        }
      }
    } else {
      Vec3 mean = Vec3::Zero();
      for (auto v : mesh.vertices()) mean += mesh.point(v);
      mean /= static_cast<double>(std::max<std::size_t>(1, mesh.n_vertices()));
      for (std::size_t i = 0; i < leaves.size() && best < 0; ++i) {
        if (distance_to_box(mean, boxes[i]) == 0.0 && distance_to_cell(mean, *leaves[i]) == 0.0) best = static_cast<int>(i);
      }
    }
    if (best < 0) return {};
    owner.push_back(best);
  }
  return owner;
}

constexpr std::size_t kMaxLeavesGrouped = 64;
// Unions tried per piece at most: each is a glue and an orientation search (milliseconds), and the
// search counts merges for many partitions.
constexpr int kMaxUnionsTried = 160;

// The leaves of one input piece (indices into `leaves`) replaced by the fewest parts their unions
// make. Merging pair by pair, first come first merged, can block a better grouping (two parts
// that each merge with a third, but not all three); so every union of two adjacent printable
// groups is tried (up to kMaxUnionsTried), and the fewest printable groups that cover the leaves
// are kept.
void merge_within(std::vector<NodePtr>& leaves, const std::vector<std::size_t>& members, const Node& root,
                  const SearchSettings& settings) {
  if (members.size() > kMaxLeavesGrouped) return;
  std::vector<NodePtr> own;
  for (std::size_t i : members) own.push_back(leaves[i]);
  const std::vector<Plane> planes = cutting_planes(own);
  std::optional<CellComplex> complex = CellComplex(root.mesh);
  for (const Plane& plane : planes) {
    complex = complex->cut(plane);
    if (!complex) return;  // a degenerate section: keep the parts as they are
  }
  const double size = bounding_box(root.mesh).diagonal();
  std::vector<const Mesh*> meshes;
  for (const NodePtr& leaf : own) meshes.push_back(&leaf->mesh);
  const std::vector<int> owner = leaf_of_cells(*complex, meshes, 1e-5 * size, 1e-4 * size);
  if (owner.empty()) return;
  const WeldedCells welded(*complex);
  const double length_scale = needle_length_scale(settings.ctx);

  std::vector<LeafSet> adjacent(own.size(), 0);  // per leaf: the leaves sharing a cap with it
  for (std::size_t c = 0; c < owner.size(); ++c) {
    for (int m : welded.neighbours(c)) {
      const int a = owner[c], b = owner[static_cast<std::size_t>(m)];
      if (a != b) adjacent[static_cast<std::size_t>(a)] |= LeafSet{1} << b;
    }
  }
  const LeafSet all = own.size() == 64 ? ~LeafSet{0} : (LeafSet{1} << own.size()) - 1;

  // The union of a set of leaves as one printable part, or null.
  auto unite = [&](LeafSet set, const std::vector<Vec3>& hints) -> NodePtr {
    std::vector<char> in_set(owner.size(), 0);
    for (std::size_t c = 0; c < owner.size(); ++c) in_set[c] = set >> owner[c] & 1;
    std::vector<Mesh> united;
    try {
      united = welded.glue(in_set, 1);
    } catch (const InvalidMesh&) {
      return nullptr;
    }
    if (united.size() != 1) return nullptr;
    for (const Plane& plane : planes) {
      if (has_needle_at(united, plane, length_scale)) return nullptr;
    }
    // §4.5 asks only the leaves' own directions ("to remain efficient"); a union printable only
    // some other way is a new part all the same (hands at 150°: two parts where the cuts made three).
    const std::optional<Vec3> d = printable_direction(united.front(), hints, settings);
    if (!d) return nullptr;
    auto merged = std::make_shared<Node>();
    merged->build_direction = *d;
    merged->volume = signed_volume(united.front());
    merged->mesh = std::move(united.front());
    return merged;
  };

  // Printable groups: the leaves, then unions of two of them that share a cap, in the order found.
  std::vector<LeafSet> groups;
  std::vector<LeafSet> around = adjacent;  // per group: the leaves sharing a cap with it
  std::vector<NodePtr> nodes;
  for (std::size_t i = 0; i < own.size(); ++i) {
    groups.push_back(LeafSet{1} << i);
    nodes.push_back(own[i]);
  }
  std::unordered_set<LeafSet> tried;
  int unions = 0;
  for (std::size_t g = 1; g < groups.size() && unions < kMaxUnionsTried; ++g) {
    for (std::size_t h = 0; h < g && unions < kMaxUnionsTried; ++h) {
      const LeafSet a = groups[g], b = groups[h];
      const LeafSet set = a | b;
      // Never the whole input piece again (see merge_once in search.cpp).
      if ((a & b) != 0 || (around[g] & b) == 0 || set == all || !tried.insert(set).second) continue;
      ++unions;
      const std::vector<Vec3> hints{*nodes[g]->build_direction, *nodes[h]->build_direction};
      if (NodePtr merged = unite(set, hints)) {
        groups.push_back(set);
        around.push_back((around[g] | around[h]) & ~set);
        nodes.push_back(std::move(merged));
      }
    }
  }
  if (groups.size() == own.size()) return;  // nothing merges

  std::vector<NodePtr> grouped(own.size());
  for (std::size_t g : fewest_groups(groups, all)) {
    grouped[static_cast<std::size_t>(std::countr_zero(groups[g]))] = nodes[g];  // the lowest index takes it
  }
  for (std::size_t k = 0; k < members.size(); ++k) leaves[members[k]] = grouped[k];
}

}  // namespace

std::vector<std::size_t> fewest_groups(std::span<const LeafSet> groups, LeafSet all) {
  std::unordered_map<LeafSet, std::pair<int, std::size_t>> best;  // left → (groups, first group)
  auto solve = [&](auto&& self, LeafSet left) -> int {
    if (left == 0) return 0;
    if (auto it = best.find(left); it != best.end()) return it->second.first;
    const LeafSet lowest = left & (~left + 1);
    std::pair<int, std::size_t> choice{std::numeric_limits<int>::max(), groups.size()};
    for (std::size_t g = 0; g < groups.size(); ++g) {
      if ((groups[g] & lowest) == 0 || (groups[g] & ~left) != 0) continue;
      const int rest = self(self, left & ~groups[g]);
      if (rest != std::numeric_limits<int>::max() && rest + 1 < choice.first) choice = {rest + 1, g};
    }
    best[left] = choice;
    return choice.first;
  };
  if (solve(solve, all) == std::numeric_limits<int>::max()) return {};
  std::vector<std::size_t> chosen;
  for (LeafSet left = all; left != 0; left &= ~groups[chosen.back()]) chosen.push_back(best.at(left).second);
  return chosen;
}

std::vector<NodePtr> merge_interfacing_parts(std::vector<NodePtr> leaves, const SearchSettings& settings) {
  std::vector<std::pair<const Node*, std::vector<std::size_t>>> by_root;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const Node* root = root_of(*leaves[i]);
    auto it = std::find_if(by_root.begin(), by_root.end(), [&](const auto& r) { return r.first == root; });
    if (it == by_root.end()) it = by_root.insert(by_root.end(), {root, {}});
    it->second.push_back(i);
  }
  for (const auto& [root, members] : by_root) {
    if (members.size() >= 2) merge_within(leaves, members, *root, settings);
  }
  std::erase(leaves, nullptr);
  return leaves;
}

}  // namespace splitprint::core::partition

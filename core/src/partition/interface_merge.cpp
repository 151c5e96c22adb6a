// §4.5's merge of interfacing parts in general: leaves that share caps, whichever cuts made them,
// become one part when their union prints from one of their directions or another one.
// Siblings that make up their parent are merged by post_process already; this finds the rest (a
// part cut off early and one cut from its neighbour later), which the cut tree does not hold as one
// piece.

#include "search.hpp"
#include "task_pool.hpp"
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

// Adds p to the planes unless it is there already.
void add_plane(std::vector<Plane>& planes, const Plane& p) {
  const bool known = std::any_of(planes.begin(), planes.end(), [&](const Plane& q) {
    return q.normal == p.normal && q.offset == p.offset;
  });
  if (!known) planes.push_back(p);
}

// Every plane that cut the leaf's ancestors (and bounds the union at the top), once each, in the
// order met.
std::vector<Plane> ancestry_planes(const Node& leaf) {
  std::vector<Plane> planes;
  for (const Node* n = &leaf;; n = n->parent.get()) {
    if (!n->parent) {
      for (const Plane& p : n->bounding_planes) add_plane(planes, p);
      return planes;
    }
    add_plane(planes, n->cut);
    for (const Plane& p : n->cut_union_with) add_plane(planes, p);
  }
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
        const double d2 = surface_distance_squared(*probe, *leaves[i], best_d2);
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

// Unions tried per piece at most: each is a glue and an orientation search (milliseconds), and the
// search counts merges for many partitions.
constexpr int kMaxUnionsTried = 160;

// The leaves of one input piece (indices into `leaves`) replaced by the fewest parts their unions
// make. Merging pair by pair, first come first merged, can block a better grouping (two parts
// that each merge with a third, but not all three); so every union of two adjacent printable
// groups is tried (up to kMaxUnionsTried), and the fewest printable groups that cover the leaves
// are kept.
void merge_within(std::vector<NodePtr>& leaves, const std::vector<std::size_t>& members, const NodePtr& piece,
                  const SearchSettings& settings) {
  std::vector<NodePtr> own;
  for (std::size_t i : members) own.push_back(leaves[i]);
  const std::optional<LeafCells> cells = LeafCells::of(own, *piece, settings);
  if (!cells) return;  // keep the parts as they are
  const LeafSet all = cells->all();

  // The union of a set of leaves as one printable part, or null.
  // §4.5 asks only the leaves' own directions ("to remain efficient"); a union printable only
  // some other way is a new part all the same (hands at 150°: two parts where the cuts made three).
  auto unite = [&](LeafSet set, const std::vector<Vec3>& hints) -> NodePtr {
    std::optional<Mesh> united = cells->unite(set);
    if (!united) return nullptr;
    auto merged = union_node(*united, piece, cells->planes_of(set), hints, settings);
    return merged->printable() ? merged : nullptr;
  };

  // Printable groups: the leaves, then unions of two of them that share a cap, in the order found.
  std::vector<LeafSet> groups;
  std::vector<LeafSet> around;  // per group: the leaves sharing a cap with it
  std::vector<NodePtr> nodes;
  for (std::size_t i = 0; i < own.size(); ++i) {
    groups.push_back(LeafSet{1} << i);
    around.push_back(cells->around(i));
    nodes.push_back(own[i]);
  }
  std::unordered_set<LeafSet> tried;
  int unions = 0;
  // Unions that do not depend on each other's outcome, tried side by side; what they add is taken
  // in their order, as one-by-one tries would have found it.
  using Pair = std::pair<std::size_t, std::size_t>;
  auto unite_in_order = [&](const std::vector<Pair>& pairs) {
    std::vector<NodePtr> merged(pairs.size());
    for_each_index(settings.ctx.pool, pairs.size(), [&](std::size_t k) {
      const auto [g, h] = pairs[k];
      merged[k] = unite(groups[g] | groups[h], {*nodes[g]->build_direction, *nodes[h]->build_direction});
    });
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (!merged[k]) continue;
      const auto [g, h] = pairs[k];
      const LeafSet set = groups[g] | groups[h];
      groups.push_back(set);
      around.push_back((around[g] | around[h]) & ~set);
      nodes.push_back(std::move(merged[k]));
    }
  };
  // The pairs of leaves come first, all at once.
  std::vector<Pair> pairs;
  for (std::size_t g = 1; g < own.size() && unions < kMaxUnionsTried; ++g) {
    for (std::size_t h = 0; h < g && unions < kMaxUnionsTried; ++h) {
      const LeafSet set = groups[g] | groups[h];
      if ((around[g] & groups[h]) == 0 || set == all) continue;
      tried.insert(set);
      ++unions;
      pairs.emplace_back(g, h);
    }
  }
  unite_in_order(pairs);
  // Then each new group with the groups before it: what one adds comes after the group.
  for (std::size_t g = own.size(); g < groups.size() && unions < kMaxUnionsTried; ++g) {
    pairs.clear();
    for (std::size_t h = 0; h < g && unions < kMaxUnionsTried; ++h) {
      const LeafSet a = groups[g], b = groups[h];
      const LeafSet set = a | b;
      // Never the whole input piece again (see merge_once in search.cpp).
      if ((a & b) != 0 || (around[g] & b) == 0 || set == all || !tried.insert(set).second) continue;
      ++unions;
      pairs.emplace_back(g, h);
    }
    unite_in_order(pairs);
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
  for (const auto& [piece, members] : leaves_by_input_piece(leaves)) {
    if (members.size() >= 2) merge_within(leaves, members, piece, settings);
  }
  std::erase(leaves, nullptr);
  return leaves;
}

std::vector<std::pair<NodePtr, std::vector<std::size_t>>> leaves_by_input_piece(const std::vector<NodePtr>& leaves) {
  std::vector<std::pair<NodePtr, std::vector<std::size_t>>> by_piece;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const NodePtr piece = input_piece_of(leaves[i]);
    auto it = std::find_if(by_piece.begin(), by_piece.end(), [&](const auto& r) { return r.first == piece; });
    if (it == by_piece.end()) it = by_piece.insert(by_piece.end(), {piece, {}});
    it->second.push_back(i);
  }
  return by_piece;
}

NodePtr input_piece_of(const NodePtr& leaf) {
  const NodePtr* n = &leaf;
  while ((*n)->parent) n = &(*n)->parent;
  return (*n)->input_piece ? (*n)->input_piece : *n;
}

std::optional<LeafCells> LeafCells::of(std::span<const NodePtr> leaves, const Node& piece,
                                       const SearchSettings& settings) {
  if (leaves.size() > 64) return std::nullopt;
  std::vector<std::vector<Plane>> leaf_planes;
  std::vector<Plane> planes;
  for (const NodePtr& leaf : leaves) {
    leaf_planes.push_back(ancestry_planes(*leaf));
    for (const Plane& p : leaf_planes.back()) add_plane(planes, p);
  }
  std::optional<CellComplex> complex = CellComplex(piece.mesh);
  for (const Plane& plane : planes) {
    complex = complex->cut(plane, settings.ctx.pool);
    if (!complex) return std::nullopt;  // a degenerate section
  }
  const double size = bounding_box(piece.mesh).diagonal();
  std::vector<const Mesh*> meshes;
  for (const NodePtr& leaf : leaves) meshes.push_back(&leaf->mesh);
  std::vector<int> owner = leaf_of_cells(*complex, meshes, 1e-5 * size, 1e-4 * size);
  if (owner.empty()) return std::nullopt;
  return LeafCells(std::move(*complex), std::move(owner), std::move(leaf_planes), needle_length_scale(settings.ctx));
}

LeafCells::LeafCells(CellComplex complex, std::vector<int> owner, std::vector<std::vector<Plane>> leaf_planes,
                     double length_scale)
    : complex_(std::move(complex)), welded_(complex_), owner_(std::move(owner)), leaf_planes_(std::move(leaf_planes)),
      around_(leaf_planes_.size(), 0), length_scale_(length_scale) {
  for (std::size_t c = 0; c < owner_.size(); ++c) {
    for (int m : welded_.neighbours(c)) {
      const int a = owner_[c], b = owner_[static_cast<std::size_t>(m)];
      if (a != b) around_[static_cast<std::size_t>(a)] |= LeafSet{1} << b;
    }
  }
}

std::optional<Mesh> LeafCells::unite(LeafSet set) const {
  std::vector<char> in_set(owner_.size(), 0);
  for (std::size_t c = 0; c < owner_.size(); ++c) in_set[c] = set >> owner_[c] & 1;
  const auto soup = welded_.soup(in_set, 1);
  if (welded_.has_needle_at(soup, complex_.planes(), length_scale_)) return std::nullopt;
  std::vector<Mesh> united;
  try {
    united = welded_.glue(soup);
  } catch (const InvalidMesh&) {
    return std::nullopt;
  }
  if (united.size() != 1) return std::nullopt;
  return std::move(united.front());
}

std::vector<Plane> LeafCells::planes_of(LeafSet set) const {
  std::vector<Plane> planes;
  for (std::size_t i = 0; i < leaf_planes_.size(); ++i) {
    if (set >> i & 1) {
      for (const Plane& p : leaf_planes_[i]) add_plane(planes, p);
    }
  }
  return planes;
}

std::shared_ptr<Node> union_node(const Mesh& mesh, const NodePtr& piece, std::vector<Plane> planes,
                                 std::span<const Vec3> hints, const SearchSettings& settings) {
  auto node = std::make_shared<Node>();
  node->build_direction = printable_direction(mesh, hints, settings, &node->oversized_direction);
  node->volume = signed_volume(mesh);
  node->mesh = mesh;
  node->input_piece = piece;
  node->bounding_planes = std::move(planes);
  return node;
}

}  // namespace splitprint::core::partition

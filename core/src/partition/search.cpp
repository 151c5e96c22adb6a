// §4.4 Algorithm 3, the randomised recursive search, and §4.5's post-processing on the cut tree.

#include "search.hpp"

#include "overhang_screen.hpp"
#include "resting_regions.hpp"
#include "task_pool.hpp"
#include "union_cut.hpp"
#include "voxel_grid.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/first_layer.hpp>
#include <splitprint/core/orientation.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <future>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>

namespace splitprint::core::partition {

namespace {

Mesh posed_along(const Mesh& mesh, const Vec3& direction, const BuildVolume& bed) {
  Mesh posed = mesh;
  const Eigen::Matrix4d pose = print_pose(mesh, direction, bed);
  transform(posed, pose.topLeftCorner<3, 3>(), pose.topRightCorner<3, 1>());
  return posed;
}

bool fits(const Mesh& mesh, const Vec3& direction, const BuildVolume& bed) {
  return fits_build_volume(posed_along(mesh, direction, bed), bed);
}


bool cut_has_needle(const CutResult& result, const Plane& plane, double length_scale) {
  return has_needle_at(result.above, plane, length_scale) || has_needle_at(result.below, plane, length_scale);
}

// The pieces a proposal's cut makes, the extracted sub-part at index `extracted`; a single piece
// when the cut missed. Empty when the cut failed. They point into the cut's own meshes (moving a
// vector moves none of them, where moving an OpenMesh mesh copies it) or into the proposal's.
struct ProposalPieces {
  std::vector<const Mesh*> meshes;
  std::size_t extracted = 0;
  std::vector<Mesh> own, more_own;
  void point_at_own() {
    for (const std::vector<Mesh>* side : {&own, &more_own}) {
      for (const Mesh& m : *side) meshes.push_back(&m);
    }
  }
};

ProposalPieces single_plane_pieces(const Mesh& mesh, const CutProposal& proposal, double length_scale,
                                   TaskPool* pool) {
  CutResult result;
  try {
    result = plane_cut(mesh, proposal.plane, -1.0, parallel_for(pool));
  } catch (const InvalidMesh&) {
    return {};  // a degenerate section; the search simply tries something else
  }
  if (cut_has_needle(result, proposal.plane, length_scale)) return {};
  std::vector<Mesh>& extracted_side = proposal.extracted_side > 0 ? result.above : result.below;
  std::vector<Mesh>& other_side = proposal.extracted_side > 0 ? result.below : result.above;
  // The extracted sub-part: the component on its side nearest the anchor.
  ProposalPieces pieces;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < extracted_side.size(); ++i) {
    const double dist = distance_to_box(proposal.anchor, bounding_box(extracted_side[i]));
    if (dist < nearest) {
      nearest = dist;
      pieces.extracted = i;
    }
  }
  pieces.own = std::move(extracted_side);
  pieces.more_own = std::move(other_side);
  pieces.point_at_own();
  return pieces;
}

// A union extraction's pieces: those the proposal comes with, or else (a T-junction's, a
// retraction's) the union cut's when it works out and the union prints from the proposal's
// direction, if it names one; else empty.
ProposalPieces union_pieces(const Mesh& mesh, const CutProposal& proposal, const SearchSettings& settings) {
  ProposalPieces pieces;
  if (proposal.united) {
    // Base extraction judged these pieces already.
    pieces.meshes.push_back(&proposal.united->extracted);
    for (const Mesh& m : proposal.united->rest) pieces.meshes.push_back(&m);
    return pieces;
  }
  std::vector<Plane> planes{proposal.plane};
  planes.insert(planes.end(), proposal.union_with.begin(), proposal.union_with.end());
  std::optional<UnionCut> cut =
      union_cut(mesh, planes, proposal.extracted_side, proposal.anchor, needle_length_scale(settings.ctx),
                settings.ctx.pool);
  if (!cut || cut->rest.empty()) return {};
  pieces.own.push_back(std::move(cut->extracted));
  pieces.more_own = std::move(cut->rest);
  pieces.point_at_own();
  if (proposal.build_direction && !printable_from(*pieces.meshes.front(), *proposal.build_direction, settings)) return {};
  return pieces;
}

// The pieces a proposal's cut makes of `parent`, judged; empty when the cut failed or changed nothing.
// A union that does not work out falls back to the plane of its largest sub-part.
std::vector<NodePtr> apply_cut(const NodePtr& parent, const CutProposal& proposal, int cut_id,
                               const SearchSettings& settings) {
  ProposalPieces cut;
  bool united = false;
  if (!proposal.union_with.empty()) {
    cut = union_pieces(parent->mesh, proposal, settings);
    united = !cut.meshes.empty();
  }
  if (!united) cut = single_plane_pieces(parent->mesh, proposal, needle_length_scale(settings.ctx), settings.ctx.pool);
  const std::size_t count = cut.meshes.size();
  if (count <= 1) {
    // The plane missed: the proposal says the whole piece prints from its direction.
    if (count == 0 || !proposal.build_direction) return {};
    const Vec3 hint = *proposal.build_direction;
    auto node = std::make_shared<Node>(*parent);
    if (!printable_from(node->mesh, hint, settings)) return {};
    node->build_direction = hint;
    return {node};
  }
  // Each piece's direction is an orientation search of its own, so the pieces are judged side by
  // side; measuring and copying each into its node goes with its judging.
  std::vector<NodePtr> pieces(count);
  for_each_index(settings.ctx.pool, count, [&](std::size_t i) {
    const bool extracted = i == cut.extracted;
    const Mesh& mesh = *cut.meshes[i];
    std::vector<Vec3> hints;
    if (extracted && proposal.build_direction) hints.push_back(*proposal.build_direction);
    // A remainder often prints from its new cap, or the way the parent would have.
    const double side = extracted ? proposal.extracted_side : -proposal.extracted_side;
    hints.push_back(Vec3(proposal.plane.normal * side));
    auto node = std::make_shared<Node>();
    node->build_direction = printable_direction(mesh, hints, settings, &node->oversized_direction);
    node->volume = signed_volume(mesh);
    node->mesh = mesh;
    node->parent = parent;
    node->cut = proposal.plane;
    if (united) node->cut_union_with = proposal.union_with;
    node->cut_id = cut_id;
    node->extracted_side = extracted ? proposal.extracted_side : 0;
    node->sibling_count = static_cast<int>(count);
    pieces[i] = std::move(node);
  });
  return pieces;
}

// A random plane through the middle half of the piece's bounding box.
CutProposal random_plane(const Mesh& mesh, Rng& rng) {
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> middle(0.25, 0.75);
  Vec3 n(gauss(rng), gauss(rng), gauss(rng));
  if (n.norm() < 1e-12) n = Vec3::UnitZ();
  const BoundingBox box = bounding_box(mesh);
  const Vec3 t(middle(rng), middle(rng), middle(rng));
  const Vec3 point = box.min + t.cwiseProduct(box.extent());
  CutProposal proposal;
  proposal.plane = Plane::through_point(n, point);
  proposal.anchor = point;
  return proposal;
}

// The primitives of one piece not yet used at one recursion level (indices into the piece's lists,
// each popped once there, from the back).
struct LevelPrimitives {
  std::vector<std::size_t> bases;
  std::vector<std::size_t> tips;
  std::vector<std::size_t> junctions;
  bool slab_cuts_offered = false;
  bool tips_detected = false;
  bool junctions_detected = false;
};

// The cached extraction of primitive i, computed on first use.
template <typename Compute>
const std::optional<CutProposal>& extraction(std::vector<Node::Extraction>& cache, std::size_t i, Compute compute) {
  Node::Extraction& e = cache[i];
  if (!e.done) {
    e.proposal = compute();
    e.done = true;
  }
  return e.proposal;
}

// Indices 0..n-1 in random order.
std::vector<std::size_t> shuffled_indices(std::size_t n, Rng& rng) {
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

class Search {
 public:
  Search(const SearchSettings& settings, Rng& rng, SearchMonitor& monitor)
      : settings_(settings), rng_(rng), monitor_(monitor), budget_(settings.cut_budget),
        max_depth_(settings.params.max_depth) {}

  SearchOutcome run(const std::vector<NodePtr>& roots) {
    if (std::all_of(roots.begin(), roots.end(), [](const NodePtr& n) { return n->printable(); })) {
      outcome_.improvements.push_back(
          {0, {roots, static_cast<int>(roots.size())}, std::chrono::steady_clock::now()});
      return outcome_;
    }
    fewest_possible_ = static_cast<int>(fewest_parts_from(roots));
    // One search ends when it backtracks out of depth 0; restart until the cut budget is spent
    // (when asked to), keeping the best partition and its depth bound.
    do {
      recurse(roots, 0);
    } while (settings_.restart && searching());
    outcome_.cuts = cuts_;
    return outcome_;
  }

 private:
  void recurse(const std::vector<NodePtr>& parts, int depth) {
    std::size_t index = parts.size();
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!parts[i]->printable() && (index == parts.size() || parts[i]->volume > parts[index]->volume)) index = i;
    }
    if (index == parts.size()) return;
    const NodePtr part = parts[index];
    LevelPrimitives primitives;
    if (!part->primitives.bases) {
      part->primitives.bases = usable_bases(part->mesh, graph_of(*part), settings_.ctx);
      part->primitives.base_extractions.resize(part->primitives.bases->size());
    }
    primitives.bases = randomised_area_order(*part->primitives.bases, rng_);
    std::reverse(primitives.bases.begin(), primitives.bases.end());  // pop from the back, largest first
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    while (depth < max_depth_ && searching()) {
      std::vector<NodePtr> pieces;
      // A piece too large to print whole, though it prints from some direction, is first cut into
      // slabs that fit (Algorithm 3's procedures know nothing of the printer's size).
      if (part->oversized_direction && !primitives.slab_cuts_offered) {
        primitives.slab_cuts_offered = true;
        pieces = sliced_to_fit(part);
      } else {
        const CutProposal proposal = propose(*part, primitives);
        count_cut();
        pieces = apply_cut(part, proposal, next_cut_id_++, settings_);
      }
      if (!pieces.empty()) {
        std::vector<NodePtr> next;
        next.reserve(parts.size() + pieces.size());
        for (std::size_t i = 0; i < parts.size(); ++i) {
          if (i != index) next.push_back(parts[i]);
        }
        next.insert(next.end(), pieces.begin(), pieces.end());
        if (std::all_of(next.begin(), next.end(), [](const NodePtr& n) { return n->printable(); })) {
          std::shared_ptr<const FoundPartition::Merge> merge;
          const int parts = count_parts(next, merge);
          if (outcome_.improvements.empty() || parts < outcome_.improvements.back().partition.parts) {
            outcome_.improvements.push_back({cuts_, {next, parts, merge}, std::chrono::steady_clock::now()});
            // The paper then searches only shallower levels; searching the best's own level too
            // finds partitions that need as many cuts but make fewer parts.
            max_depth_ = depth + 1;
            publish_best(parts);
            if (parts <= fewest_possible_) {
              int stop = monitor_.stop_at_cut.load();
              while (cuts_ < stop && !monitor_.stop_at_cut.compare_exchange_weak(stop, cuts_)) {
              }
            }
          }
        } else if (may_improve(next)) {
          recurse(next, depth + 1);
        }
      }
      if (uniform(rng_) > settings_.params.p_call * std::pow(settings_.params.q, depth)) break;
    }
  }

  // Picks a procedure by the Table 1 probabilities; a procedure with nothing left to offer (or no
  // result) falls back to a random plane.
  CutProposal propose(const Node& part, LevelPrimitives& primitives) {
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    const SearchParameters& p = settings_.params;
    const double r = uniform(rng_);
    std::optional<CutProposal> proposal;
    Node::Primitives& known = part.primitives;
    if (r < p.p_base) {
      while (!proposal && !primitives.bases.empty()) {
        const std::size_t i = primitives.bases.back();
        primitives.bases.pop_back();
        proposal = extraction(known.base_extractions, i,
                              [&] { return extract_base(part.mesh, graph_of(part), (*known.bases)[i], settings_.ctx); });
      }
    } else if (r < p.p_base + p.p_tip) {
      if (!primitives.tips_detected) {
        if (!known.tips) {
          known.tips = detect_tips(detection_of(part), settings_.ctx.pool);
          if (known.junctions) known.detection.reset();
          known.tip_extractions.resize(known.tips->size());
          if (!known.tips->empty()) known.tip_volumes = tip_volume_grid(part.mesh, settings_.ctx.pool);
        }
        primitives.tips = shuffled_indices(known.tips->size(), rng_);
        primitives.tips_detected = true;
      }
      while (!proposal && !primitives.tips.empty()) {
        const std::size_t i = primitives.tips.back();
        primitives.tips.pop_back();
        proposal = extraction(known.tip_extractions, i,
                              [&] {
                                return extract_tip(part.mesh, graph_of(part), (*known.tips)[i], *known.tip_volumes,
                                                   settings_.ctx, rng_);
                              });
      }
    } else if (r < p.p_base + p.p_tip + p.p_t_junction) {
      if (!primitives.junctions_detected) {
        if (!known.junctions) {
          known.junctions = detect_t_junctions(detection_of(part), settings_.ctx.pool);
          if (known.tips) known.detection.reset();
          known.junction_splits.resize(known.junctions->size());
        }
        primitives.junctions = shuffled_indices(known.junctions->size(), rng_);
        primitives.junctions_detected = true;
      }
      while (!proposal && !primitives.junctions.empty()) {
        const std::size_t i = primitives.junctions.back();
        primitives.junctions.pop_back();
        proposal = extraction(known.junction_splits, i, [&] {
          return split_t_junction(part.mesh, (*known.junctions)[i], settings_.ctx, rng_);
        });
      }
    }
    return proposal ? *proposal : random_plane(part.mesh, rng_);
  }

  // The piece's detection grid, voxelised for whichever of its tips and T-junctions is asked for
  // first and dropped once both are known.
  const VoxelGrid& detection_of(const Node& part) const {
    Node::Primitives& known = part.primitives;
    if (!known.detection) known.detection = std::make_shared<const VoxelGrid>(detection_grid(part.mesh, settings_.ctx.pool));
    return *known.detection;
  }

  // The piece's flat arrays, built once for its usable bases, base and tip extractions.
  static const FaceGraph& graph_of(const Node& part) {
    if (!part.primitives.graph) part.primitives.graph = std::make_shared<const FaceGraph>(part.mesh);
    return *part.primitives.graph;
  }

  void count_cut() {
    --budget_;
    ++cuts_;
    monitor_.cuts.fetch_add(1, std::memory_order_relaxed);
  }

  // The oversized piece cut into slabs (slab_cuts), and a slab still too large (in the pose
  // its own direction search finds) cut again, all in one step of the search: a model several
  // times the bed's size needs more cuts than the search has levels. Each plane that cuts
  // a slab counts as a cut, and the budget bounds them. Empty when no plane cut the piece.
  std::vector<NodePtr> sliced_to_fit(const NodePtr& oversized) {
    std::vector<NodePtr> pending{oversized}, fitted;
    while (!pending.empty()) {
      NodePtr piece = std::move(pending.back());
      pending.pop_back();
      std::vector<NodePtr> slabs{piece};
      if (piece->oversized_direction) {
        for (const CutProposal& proposal : slab_cuts(piece->mesh, *piece->oversized_direction, settings_.bed)) {
          std::vector<NodePtr> next;
          for (NodePtr& slab : slabs) {
            std::vector<NodePtr> cut;
            if (budget_ > 0 && crosses(slab->mesh, proposal.plane)) {
              count_cut();
              cut = apply_cut(slab, proposal, next_cut_id_++, settings_);
            }
            if (cut.size() < 2) cut.assign(1, std::move(slab));  // missed or failed: the slab as it is
            next.insert(next.end(), cut.begin(), cut.end());
          }
          slabs = std::move(next);
        }
      }
      if (slabs.size() == 1) {
        fitted.push_back(std::move(piece));
      } else {
        pending.insert(pending.end(), slabs.rbegin(), slabs.rend());  // taken in order
      }
    }
    if (fitted.size() == 1 && fitted.front() == oversized) return {};
    return fitted;
  }

  // Whether the plane passes through the mesh's interior: vertices lie on both sides of it.
  static bool crosses(const Mesh& mesh, const Plane& plane) {
    const double margin = 1e-9 * std::max(1.0, bounding_box(mesh).diagonal());
    bool below = false, above = false;
    for (auto v : mesh.vertices()) {
      const double d = plane.signed_distance(mesh.point(v));
      below |= d < -margin;
      above |= d > margin;
      if (below && above) return true;
    }
    return false;
  }

  bool may_improve(const std::vector<NodePtr>& parts) const {
    return outcome_.improvements.empty() ||
           may_improve_on(parts, outcome_.improvements.back().partition.parts, settings_.count_merged_parts);
  }

  // The parts a complete partition makes. Merges are counted where they could make it the best;
  // `merge` is then set to the merge.
  int count_parts(const std::vector<NodePtr>& leaves, std::shared_ptr<const FoundPartition::Merge>& merge) const {
    const std::size_t cut = leaves.size();
    if (!settings_.count_merged_parts || static_cast<int>(cut) <= fewest_possible_) return static_cast<int>(cut);
    if (!outcome_.improvements.empty() &&
        cut >= static_cast<std::size_t>(outcome_.improvements.back().partition.parts) + kMergeSavings) {
      return static_cast<int>(cut);
    }
    merge = merge_of(leaves, settings_);
    return static_cast<int>(merge->parts.size());
  }

  bool searching() const {
    return budget_ > 0 && cuts_ < monitor_.stop_at_cut.load(std::memory_order_relaxed) && !monitor_.cancelled;
  }

  void publish_best(int parts) {
    int current = monitor_.best_parts.load();
    while ((current == 0 || parts < current) && !monitor_.best_parts.compare_exchange_weak(current, parts)) {
    }
  }

  const SearchSettings& settings_;
  Rng& rng_;
  SearchMonitor& monitor_;
  int budget_;
  int max_depth_;
  int cuts_ = 0;
  int next_cut_id_ = 0;
  int fewest_possible_ = 0;
  SearchOutcome outcome_;
};

// Leaves grouped by the cut that made them, in order of first appearance.
std::vector<std::vector<std::size_t>> sibling_groups(const std::vector<NodePtr>& leaves) {
  std::vector<std::vector<std::size_t>> groups;
  std::map<std::pair<const Node*, int>, std::size_t> group_of;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    if (!leaves[i]->parent) continue;
    const auto key = std::make_pair(leaves[i]->parent.get(), leaves[i]->cut_id);
    auto [it, inserted] = group_of.try_emplace(key, groups.size());
    if (inserted) groups.emplace_back();
    groups[it->second].push_back(i);
  }
  return groups;
}

// Replaces the leaves at `members` by `replacement`, keeping the others in order.
std::vector<NodePtr> replace(const std::vector<NodePtr>& leaves, const std::vector<std::size_t>& members,
                             const std::vector<NodePtr>& replacement) {
  std::vector<NodePtr> out;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    if (std::find(members.begin(), members.end(), i) == members.end()) out.push_back(leaves[i]);
  }
  out.insert(out.end(), replacement.begin(), replacement.end());
  return out;
}

// One merge: the first complete sibling group whose parent prints from one of its members' directions.
// An input piece is never made whole again: the direction search found no way to print it, and a
// way it missed balances the piece on points (a jack on the corners of three bar ends).
bool merge_once(std::vector<NodePtr>& leaves, const SearchSettings& settings) {
  for (const auto& group : sibling_groups(leaves)) {
    const NodePtr& parent = leaves[group.front()]->parent;
    if (!parent->parent || static_cast<int>(group.size()) != leaves[group.front()]->sibling_count) continue;
    for (std::size_t i : group) {
      const Vec3 d = *leaves[i]->build_direction;
      if (printable_from(parent->mesh, d, settings)) {
        auto merged = std::make_shared<Node>(*parent);
        merged->build_direction = d;
        leaves = replace(leaves, group, {merged});
        return true;
      }
    }
  }
  return false;
}

// One retraction: the first extracted leaf whose cut, moved `retraction` into it, still leaves
// every sibling printable (with the same number of pieces).
bool retract_once(std::vector<NodePtr>& leaves, const SearchSettings& settings, double retraction,
                  std::vector<std::pair<const Node*, int>>& done, int& cuts_done) {
  for (const auto& group : sibling_groups(leaves)) {
    const NodePtr& first = leaves[group.front()];
    const auto key = std::make_pair(first->parent.get(), first->cut_id);
    if (static_cast<int>(group.size()) != first->sibling_count) continue;
    if (std::find(done.begin(), done.end(), key) != done.end()) continue;
    done.push_back(key);
    const auto extracted = std::find_if(group.begin(), group.end(),
                                        [&](std::size_t i) { return leaves[i]->extracted_side != 0; });
    if (extracted == group.end()) continue;
    const Node& piece = *leaves[*extracted];
    CutProposal moved;
    moved.plane = piece.cut;
    moved.plane.offset += piece.extracted_side * retraction;
    for (Plane plane : piece.cut_union_with) {
      plane.offset += piece.extracted_side * retraction;
      moved.union_with.push_back(plane);
    }
    moved.extracted_side = piece.extracted_side;
    moved.build_direction = piece.build_direction;
    const BoundingBox box = bounding_box(piece.mesh);
    moved.anchor = 0.5 * (box.min + box.max);
    ++cuts_done;
    std::vector<NodePtr> pieces = apply_cut(piece.parent, moved, piece.cut_id, settings);
    if (pieces.size() != group.size()) continue;
    if (!std::all_of(pieces.begin(), pieces.end(), [](const NodePtr& n) { return n->printable(); })) continue;
    leaves = replace(leaves, group, pieces);
    return true;
  }
  return false;
}

// The search takes the first printable direction it meets, which may stand a part on a point or an
// edge: a slicer gets no first layer there. Among the part's flat regions larger than what it rests
// on now, the largest that it prints from (and fits) becomes its direction.
NodePtr settle_on_broadest_base(const NodePtr& leaf, const SearchSettings& settings) {
  RestingAreaProbe resting_area_along(leaf->mesh);
  const double current = resting_area_along(*leaf->build_direction);
  for (const RestingCandidate& region : resting_candidates(leaf->mesh, current)) {
    if (region.area <= current) break;
    if (resting_area_along(region.direction) <= current) continue;  // not the lowest along it
    if (!printable_from(leaf->mesh, region.direction, settings)) continue;
    auto settled = std::make_shared<Node>(*leaf);
    settled->build_direction = region.direction;
    return settled;
  }
  return leaf;
}

bool has_first_layer(const Mesh& mesh, const Vec3& direction, const SearchSettings& settings,
                     const FirstLayerRule& rule) {
  return first_layer_trim(posed_along(mesh, direction, settings.bed), rule).has_value();
}

// A direction the piece prints from with a first layer: the hints, then its broadest flat regions.
constexpr int kFlatRegionsTried = 8;

std::optional<Vec3> first_layer_direction(const Mesh& mesh, std::span<const Vec3> hints,
                                          const SearchSettings& settings, const FirstLayerRule& rule) {
  auto good = [&](const Vec3& d) { return printable_from(mesh, d, settings) && has_first_layer(mesh, d, settings, rule); };
  for (const Vec3& d : hints) {
    if (good(d)) return d;
  }
  const std::vector<RestingCandidate> regions = resting_candidates(mesh, 0.0);
  for (std::size_t i = 0; i < regions.size() && i < kFlatRegionsTried; ++i) {
    if (good(regions[i].direction)) return regions[i].direction;
  }
  return std::nullopt;
}

// Cutting a part on a thin tip across its build direction, at a height where its section is thick:
// the part above stands on the cap; the tips below, turned over, stand on theirs. Heights from just
// above what trimming reaches up to half the part's height are tried, lowest first.
constexpr int kFirstLayerCutsTried = 6;
constexpr int kFirstLayerHeightSteps = 100;

std::vector<NodePtr> cut_for_first_layer(const NodePtr& leaf, const SearchSettings& settings,
                                         const FirstLayerRule& rule, int& cuts_done) {
  const Vec3 d = *leaf->build_direction;
  const Mesh posed = posed_along(leaf->mesh, d, settings.bed);
  const double height = bounding_box(posed).max.z();
  double lowest = std::numeric_limits<double>::infinity();
  for (auto v : leaf->mesh.vertices()) lowest = std::min(lowest, d.dot(leaf->mesh.point(v)));
  const double step = std::max(rule.step, height / kFirstLayerHeightSteps);
  const double length_scale = needle_length_scale(settings.ctx);
  int tried = 0;
  for (double z = rule.probe_height + rule.max_trim; z < 0.5 * height && tried < kFirstLayerCutsTried; z += step) {
    if (!thick_section(posed, z, rule.min_thickness)) continue;
    ++tried;
    ++cuts_done;
    const Plane plane{d, lowest + z};
    CutResult result;
    try {
      result = plane_cut(leaf->mesh, plane);
    } catch (const InvalidMesh&) {
      continue;
    }
    if (result.below.empty() || cut_has_needle(result, plane, length_scale)) continue;
    std::vector<NodePtr> pieces;
    auto add = [&](Mesh mesh, const Vec3& hint) {
      const std::optional<Vec3> direction = first_layer_direction(mesh, std::span(&hint, 1), settings, rule);
      if (!direction) return false;
      auto node = std::make_shared<Node>();
      node->build_direction = direction;
      node->volume = signed_volume(mesh);
      node->mesh = std::move(mesh);
      node->parent = leaf;
      node->cut = plane;
      pieces.push_back(std::move(node));
      return true;
    };
    bool all = true;
    for (Mesh& piece : result.above) all = all && add(std::move(piece), d);
    for (Mesh& piece : result.below) all = all && add(std::move(piece), -d);
    if (all) return pieces;
  }
  return {leaf};
}

bool descends_from(const NodePtr& leaf, const Node* piece) {
  for (const Node* n = leaf->parent.get(); n; n = n->parent.get()) {
    if (n == piece) return true;
  }
  return false;
}

}  // namespace

std::vector<NodePtr> give_first_layers(const std::vector<NodePtr>& leaves, const SearchSettings& settings,
                                       const FirstLayerRule& rule, int& cuts_done) {
  std::vector<NodePtr> out;
  for (const NodePtr& leaf : leaves) {
    if (has_first_layer(leaf->mesh, *leaf->build_direction, settings, rule)) {
      out.push_back(leaf);
      continue;
    }
    if (const auto d = first_layer_direction(leaf->mesh, {}, settings, rule)) {
      auto turned = std::make_shared<Node>(*leaf);
      turned->build_direction = d;
      out.push_back(std::move(turned));
      continue;
    }
    for (NodePtr& piece : cut_for_first_layer(leaf, settings, rule, cuts_done)) out.push_back(std::move(piece));
  }
  return out;
}

bool printable_from(const Mesh& mesh, const Vec3& direction, const SearchSettings& settings) {
  return prints_from(mesh, direction, settings.ctx) && fits(mesh, direction, settings.bed);
}

std::shared_ptr<Node> make_node(const Mesh& mesh, std::optional<Vec3> hint, const SearchSettings& settings) {
  auto node = std::make_shared<Node>();
  std::vector<Vec3> hints;
  if (hint) hints.push_back(*hint);
  node->build_direction = printable_direction(mesh, hints, settings, &node->oversized_direction);
  node->volume = signed_volume(mesh);
  node->mesh = mesh;
  return node;
}

std::optional<Vec3> printable_direction(const Mesh& mesh, std::span<const Vec3> hints, const SearchSettings& settings,
                                        std::optional<Vec3>* oversized) {
  // The last hint is screened before its full check: should it fail, the direction search needs
  // the screen anyway, and a hint the screen rules out does not print from it (the screen's bound
  // is a lower one), so its full check is spared.
  std::optional<OverhangScreen> screen;
  std::optional<Vec3> too_large;  // the first direction it prints from, too large that way
  auto make_screen = [&] { screen.emplace(mesh, settings.ctx.theta_crit_deg, settings.ctx.tolerance); };
  for (std::size_t i = 0; i < hints.size(); ++i) {
    const Vec3& d = hints[i];
    if (i + 1 == hints.size()) {
      make_screen();
      if (screen->rules_out(screen->violation_lower_bound(d))) continue;
    }
    if (prints_from(mesh, d, settings.ctx)) {
      if (fits(mesh, d, settings.bed)) return d;
      if (!too_large) too_large = d;
    }
  }
  if (!screen) make_screen();
  OrientationOptions options;
  options.tolerance = settings.ctx.tolerance;
  options.rank_unprintable = false;
  // A piece that prints from one direction but fits the printer only along another is printable.
  options.accept = [&](const Vec3& d) { return fits(mesh, d, settings.bed); };
  const OrientationResult found = find_build_direction(mesh, settings.ctx.theta_crit_deg, options, *screen);
  if (found.printable) return found.build_direction;
  if (oversized) *oversized = too_large ? too_large : found.turned_down;
  return std::nullopt;
}

std::vector<CutProposal> slab_cuts(const Mesh& mesh, const Vec3& direction, const BuildVolume& bed) {
  // The posed box up to the pose's shift, which the offsets taken back to the mesh's frame drop.
  const Eigen::Matrix3d rotation = print_pose(mesh, direction, bed).topLeftCorner<3, 3>();
  const BoundingBox posed = rotated_bounds(mesh, rotation);
  const Vec3 &low = posed.min, &high = posed.max;
  const Vec3 extent = high - low;
  Eigen::Index axis = 0;
  (extent.array() / Vec3(bed.x, bed.y, bed.z).array()).maxCoeff(&axis);
  // A slab turns about the build direction as it likes, so across the bed its length may take the
  // bed's longer side; a side that is a whole number of those up to rounding takes that number
  // (the fit test has a slack of its own).
  const double limit = axis == 2 ? bed.z : std::max(bed.x, bed.y);
  const int slabs = std::max(2, static_cast<int>(std::ceil(extent[axis] / (limit * (1.0 + 1e-9)))));
  std::vector<CutProposal> cuts(static_cast<std::size_t>(slabs - 1));
  for (int k = 1; k < slabs; ++k) {
    // Through the middle of the posed box but for the axis (two slabs: its centre).
    Vec3 at = 0.5 * (low + high);
    at[axis] = ((slabs - k) * low[axis] + k * high[axis]) / slabs;
    CutProposal& cut = cuts[static_cast<std::size_t>(k - 1)];
    cut.anchor = rotation.transpose() * at;
    cut.plane = Plane::through_point(rotation.transpose().col(axis), cut.anchor);
  }
  return cuts;
}

const SearchOutcome::Improvement* SearchOutcome::best_within(int cut_limit) const {
  const Improvement* best = nullptr;
  for (const Improvement& improvement : improvements) {
    if (improvement.found_at_cut <= cut_limit) best = &improvement;
  }
  return best;
}

int search_threads(const PartitionOptions& options) {
  return std::max(1, options.threads > 0 ? options.threads
                                         : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
}

SearchOutcome run_search(const std::vector<NodePtr>& roots, const SearchSettings& settings, Rng& rng,
                         SearchMonitor& monitor) {
  Search search(settings, rng, monitor);
  return search.run(roots);
}

namespace {

// The value of every future that did not throw, in order, once all have finished. The first
// exception goes to `failure`, and each one calls on_failure (which can stop the others).
template <typename T, typename OnFailure>
std::vector<T> join_all(std::vector<std::future<T>>& futures, std::exception_ptr& failure, OnFailure on_failure) {
  std::vector<T> values;
  for (auto& future : futures) {
    try {
      values.push_back(future.get());
    } catch (...) {
      on_failure();
      if (!failure) failure = std::current_exception();
    }
  }
  return values;
}

}  // namespace

FoundPartition search_partition(const std::vector<NodePtr>& roots, const PartitionOptions& options,
                                const SearchSettings& base_settings, int budget, std::uint32_t stream,
                                const ProgressCallback& progress, PartitionResult& result,
                                std::chrono::steady_clock::time_point* found_when) {
  const int threads = search_threads(options);
  SearchMonitor monitor;
  std::vector<std::future<SearchOutcome>> searches;
  for (int t = 0; t < threads; ++t) {
    SearchSettings settings = base_settings;
    settings.cut_budget = budget / threads + (t < budget % threads ? 1 : 0);
    searches.push_back(launch(base_settings.ctx.pool, [settings, &roots, &monitor, seed = options.seed, t, stream] {
      // The whole model's search (stream 0) keeps the sequences it had before subtree searches existed.
      std::vector<std::uint32_t> words{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                                       static_cast<std::uint32_t>(t)};
      if (stream > 0) words.push_back(stream);
      std::seed_seq sequence(words.begin(), words.end());
      Rng rng(sequence);
      const TaskPool::Searching searching(settings.ctx.pool);
      try {
        // The nodes cache primitives as the search finds them, so each thread searches its own.
        std::vector<NodePtr> own_roots;
        for (const auto& root : roots) own_roots.push_back(std::make_shared<Node>(*root));
        return run_search(own_roots, settings, rng, monitor);
      } catch (...) {
        monitor.cancelled = true;  // stop the other threads too; the exception reaches the caller
        throw;
      }
    }));
  }
  // This thread reports progress while the searches run, once as they start (a cancel then stops
  // even searches shorter than the interval) and every 200 ms until they end.
  bool cancelled = false;
  auto report = [&] {
    if (!progress || cancelled) return;
    const int best = monitor.best_parts.load();
    const std::string stage =
        best > 0 ? "searching, best " + std::to_string(best) + " parts" : "searching, no partition yet";
    if (!progress(std::min(1.0, monitor.cuts.load() / static_cast<double>(budget)), stage)) {
      cancelled = true;
      monitor.cancelled = true;
    }
  };
  report();
  for (auto& search : searches) {
    while (search.wait_for(std::chrono::milliseconds(200)) != std::future_status::ready) report();
  }
  result.threads = threads;
  std::exception_ptr failure;
  // A thread that throws has stopped the others already.
  const std::vector<SearchOutcome> outcomes = join_all(searches, failure, [] {});
  // Fewest parts among what each thread had found by the common stopping point; ties go to the
  // earliest found, then to the first thread.
  FoundPartition best;
  int best_found_at = 0;
  std::chrono::steady_clock::time_point best_when{};
  const int stop_at = monitor.stop_at_cut.load();
  for (const auto& outcome : outcomes) {
    // A thread may pass the stopping point before it hears of it; those cuts do not count.
    result.cuts += std::min(outcome.cuts, stop_at);
    const auto* found = outcome.best_within(stop_at);
    if (found == nullptr) continue;
    if (best.empty() || found->partition.parts < best.parts ||
        (found->partition.parts == best.parts && found->found_at_cut < best_found_at)) {
      best = found->partition;
      best_found_at = found->found_at_cut;
      best_when = found->found_when;
    }
  }
  if (cancelled) throw Cancelled();
  if (failure) std::rethrow_exception(failure);
  if (found_when && !best.empty()) *found_when = best_when;
  return best;
}

std::vector<std::pair<NodePtr, int>> split_pieces(const std::vector<NodePtr>& leaves) {
  // In order of first appearance, not of address: pieces alike in parts and volume (a cube's
  // halves) must come in the same order every run.
  std::vector<std::pair<NodePtr, int>> pieces;
  std::unordered_map<const Node*, std::size_t> index_of;
  for (const auto& leaf : leaves) {
    for (NodePtr n = leaf->parent; n && n->parent; n = n->parent) {
      const auto [it, added] = index_of.try_emplace(n.get(), pieces.size());
      if (added) pieces.emplace_back(n, 0);
      ++pieces[it->second].second;
    }
  }
  std::erase_if(pieces, [](const auto& piece) { return piece.second < 3; });
  std::stable_sort(pieces.begin(), pieces.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second < b.second : a.first->volume > b.first->volume;
  });
  return pieces;
}

namespace {

// Progress of a search over `share` cuts that starts after `cuts_before` of `total`, its stages
// prefixed by what it searches.
ProgressCallback share_progress(const PartitionOptions& options, int cuts_before, int share, double total,
                                std::string what) {
  if (!options.progress) return {};
  return [&options, cuts_before, share, total, what = std::move(what)](double fraction, std::string_view stage) {
    return options.progress((cuts_before + fraction * share) / total, what + ", " + std::string(stage));
  };
}

// One search of a piece (or a group glued into one piece) alone, over its share of the cuts.
struct AloneSearch {
  NodePtr piece;
  SearchSettings settings;
  int share = 0;
  std::uint32_t stream = 0;
};

struct AloneOutcome {
  FoundPartition found;
  int cuts = 0;
  std::chrono::steady_clock::time_point when{};
};

// The searches at once (at most options' threads of them), the threads shared out among them. A
// piece searched alone goes only as deep as fewer parts need, often one cut; there two threads on
// one piece mostly try the same primitives in other orders, and one of them stands idle once the
// other is done. The cuts made count in `result` and come off `budget`. Progress follows the
// first search, as `what` of the `total` cuts; when it cancels, every search stops and Cancelled
// reaches the caller.
std::vector<AloneOutcome> search_alone_at_once(const std::vector<AloneSearch>& searches, const PartitionOptions& options,
                                               double total, std::string what, PartitionResult& result, int& budget) {
  if (searches.empty()) return {};
  const ProgressCallback progress = share_progress(options, result.cuts, searches.front().share, total, std::move(what));
  std::atomic<bool> cancelled{false};
  const auto threads = static_cast<std::size_t>(search_threads(options));
  std::vector<PartitionOptions> own_options(searches.size(), options);
  for (std::size_t j = 0; j < searches.size(); ++j) {
    own_options[j].threads = static_cast<int>(std::max<std::size_t>(
        1, threads / searches.size() + (j < threads % searches.size() ? 1 : 0)));
  }
  std::vector<std::future<AloneOutcome>> running;
  for (std::size_t j = 0; j < searches.size(); ++j) {
    ProgressCallback report = [&cancelled](double, std::string_view) { return !cancelled.load(); };
    if (j == 0 && progress) {
      report = [&cancelled, &progress](double fraction, std::string_view stage) {
        if (cancelled.load() || !progress(fraction, stage)) cancelled = true;
        return !cancelled.load();
      };
    }
    running.push_back(launch(searches[j].settings.ctx.pool, [&searches, &own_options, j, report] {
      const AloneSearch& search = searches[j];
      AloneOutcome outcome;
      PartitionResult counted;
      outcome.found = search_partition({search.piece}, own_options[j], search.settings, search.share, search.stream,
                                       report, counted, &outcome.when);
      outcome.cuts = counted.cuts;
      return outcome;
    }));
  }
  std::exception_ptr failure;
  std::vector<AloneOutcome> outcomes = join_all(running, failure, [&cancelled] { cancelled = true; });
  if (failure) std::rethrow_exception(failure);
  for (const AloneOutcome& outcome : outcomes) {
    result.cuts += outcome.cuts;
    budget -= outcome.cuts;
  }
  return outcomes;
}

}  // namespace

std::size_t fewest_parts_from(const std::vector<NodePtr>& pieces) {
  std::size_t fewest = 0;
  for (const NodePtr& piece : pieces) fewest += piece->printable() ? 1 : 2;
  return fewest;
}

bool may_improve_on(const std::vector<NodePtr>& pieces, int best, bool count_merged_parts) {
  const auto bound = static_cast<std::size_t>(best) + (count_merged_parts ? kMergeSavings : 0);
  return fewest_parts_from(pieces) < bound;
}

SearchSettings alone(const SearchSettings& settings, std::size_t parts) {
  SearchSettings piece_settings = settings;
  piece_settings.count_merged_parts = false;
  // Every cut adds a part at least, so a partition deeper than parts - 2 cuts cannot replace them.
  piece_settings.params.max_depth = std::min(settings.params.max_depth, std::max(1, static_cast<int>(parts) - 2));
  return piece_settings;
}

FoundPartition search_pieces_again(FoundPartition partition, const PartitionOptions& options,
                                   const SearchSettings& settings, int budget, std::uint32_t& stream,
                                   PartitionResult& result, std::chrono::steady_clock::time_point* improved_when) {
  const double total = result.cuts + budget;  // progress counts the whole budget
  const auto threads = static_cast<std::size_t>(search_threads(options));
  std::vector<NodePtr>& leaves = partition.leaves;
  for (bool improved = true; improved && budget > 0;) {
    improved = false;
    const auto pieces = split_pieces(leaves);
    auto leaves_in = [&](const Node* piece) {
      return static_cast<std::size_t>(
          std::count_if(leaves.begin(), leaves.end(), [piece](const NodePtr& leaf) { return descends_from(leaf, piece); }));
    };
    for (std::size_t k = 0; k < pieces.size() && budget > 0;) {
      // The next pieces of three parts or more (fewer: a search of a piece inside it made them so),
      // as many as there are threads, each searched alone with the same share of the cuts.
      const int share = budget / static_cast<int>(pieces.size() - k);
      std::vector<AloneSearch> searches;
      std::size_t parts_first = 0;
      for (; k < pieces.size() && searches.size() < threads; ++k) {
        const std::size_t parts = leaves_in(pieces[k].first.get());
        if (parts < 3) continue;
        if (searches.empty()) parts_first = parts;
        searches.push_back({pieces[k].first, alone(settings, parts), share, stream++});
      }
      if (searches.empty()) break;
      const std::vector<AloneOutcome> outcomes = search_alone_at_once(
          searches, options, total, "a piece of " + std::to_string(parts_first) + " parts alone", result, budget);
      // In search order; a piece whose leaves an earlier one replaced counts the leaves it holds now.
      for (std::size_t j = 0; j < searches.size(); ++j) {
        const FoundPartition& found = outcomes[j].found;
        const Node* piece = searches[j].piece.get();
        if (found.empty() || found.leaves.size() >= leaves_in(piece)) continue;
        std::vector<NodePtr> replaced = leaves;
        std::erase_if(replaced, [piece](const NodePtr& leaf) { return descends_from(leaf, piece); });
        replaced.insert(replaced.end(), found.leaves.begin(), found.leaves.end());
        const std::shared_ptr<const FoundPartition::Merge> merge =
            settings.count_merged_parts ? merge_of(replaced, settings) : nullptr;
        const int replaced_parts = merge ? static_cast<int>(merge->parts.size()) : static_cast<int>(replaced.size());
        if (replaced_parts >= partition.parts) continue;  // the piece's fewer parts undid a merge
        if (improved_when) *improved_when = outcomes[j].when;
        leaves = std::move(replaced);
        partition.parts = replaced_parts;
        partition.merge = merge;
        improved = true;
      }
    }
  }
  return partition;
}

FoundPartition search_groups_again(FoundPartition partition, const PartitionOptions& options,
                                   const SearchSettings& settings, int budget, std::uint32_t& stream,
                                   PartitionResult& result, std::chrono::steady_clock::time_point* improved_when) {
  constexpr int kGroupSize = 3;
  const double total = result.cuts + budget;
  const auto threads = static_cast<std::size_t>(search_threads(options));
  const SearchSettings piece_settings = alone(settings, kGroupSize);
  auto parts_of = [&](std::vector<NodePtr> leaves) {
    return settings.count_merged_parts ? merged_leaves(std::move(leaves), settings) : leaves;
  };
  std::vector<NodePtr> parts = settings.count_merged_parts ? merged_leaves(partition, settings) : partition.leaves;
  std::set<std::vector<const Node*>> tried;  // groups searched, by their parts
  bool replaced_any = false;
  for (bool improved = true; improved && budget > 0;) {
    improved = false;
    struct Group {
      NodePtr piece;
      std::vector<NodePtr> members;
      Mesh mesh;
      std::vector<Plane> planes;
    };
    std::vector<Group> groups;
    for (const auto& [piece, members] : leaves_by_input_piece(parts)) {
      if (members.size() < kGroupSize) continue;
      std::vector<NodePtr> own;
      for (std::size_t i : members) own.push_back(parts[i]);
      const std::optional<LeafCells> cells = LeafCells::of(own, *piece, settings);
      if (!cells) continue;
      for (std::size_t a = 0; a < own.size(); ++a) {
        for (std::size_t b = a + 1; b < own.size(); ++b) {
          for (std::size_t c = b + 1; c < own.size(); ++c) {
            const int links = (cells->around(a) >> b & 1) + (cells->around(a) >> c & 1) + (cells->around(b) >> c & 1);
            if (links < 2) continue;  // not connected through shared caps
            const LeafSet set = LeafSet{1} << a | LeafSet{1} << b | LeafSet{1} << c;
            if (set == cells->all()) continue;  // the whole piece: the search proper has done that
            std::vector<const Node*> key{own[a].get(), own[b].get(), own[c].get()};
            if (!tried.insert(key).second) continue;
            std::optional<Mesh> mesh = cells->unite(set);
            if (!mesh) continue;
            groups.push_back({piece, {own[a], own[b], own[c]}, std::move(*mesh), cells->planes_of(set)});
          }
        }
      }
    }
    for (std::size_t k = 0; k < groups.size() && budget > 0 && !improved;) {
      // The next groups, as many as there are threads: each that does not print whole is searched
      // alone, all with the same share of the cuts.
      const std::size_t batch = std::min(threads, groups.size() - k);
      const int share = budget / static_cast<int>(groups.size() - k);
      std::vector<NodePtr> united(batch);
      std::vector<AloneSearch> searches;
      std::vector<std::optional<std::size_t>> search_of(batch);  // per group of the batch, if searched
      for (std::size_t j = 0; j < batch; ++j) {
        Group& group = groups[k + j];
        std::vector<Vec3> hints;
        for (const NodePtr& member : group.members) hints.push_back(*member->build_direction);
        united[j] = union_node(group.mesh, group.piece, std::move(group.planes), hints, settings);
        if (united[j]->printable()) continue;
        search_of[j] = searches.size();
        searches.push_back({united[j], piece_settings, share, stream++});
      }
      const auto found_whole = std::chrono::steady_clock::now();
      const std::vector<AloneOutcome> outcomes = search_alone_at_once(
          searches, options, total, "a group of " + std::to_string(kGroupSize) + " parts alone", result, budget);
      // In group order; a group one before it in the batch took parts of is left for the next round.
      for (std::size_t j = 0; j < batch; ++j) {
        const Group& group = groups[k + j];
        FoundPartition found({united[j]}, 1);
        std::chrono::steady_clock::time_point when = found_whole;
        if (search_of[j]) {
          const AloneOutcome& outcome = outcomes[*search_of[j]];
          if (outcome.found.empty() || outcome.found.leaves.size() >= group.members.size()) continue;
          found = outcome.found;
          when = outcome.when;
        }
        const bool members_left = std::all_of(group.members.begin(), group.members.end(), [&](const NodePtr& member) {
          return std::find(parts.begin(), parts.end(), member) != parts.end();
        });
        if (!members_left) continue;
        std::vector<NodePtr> replaced;
        for (const NodePtr& part : parts) {
          if (std::find(group.members.begin(), group.members.end(), part) == group.members.end()) replaced.push_back(part);
        }
        replaced.insert(replaced.end(), found.leaves.begin(), found.leaves.end());
        replaced = parts_of(std::move(replaced));
        if (static_cast<int>(replaced.size()) >= partition.parts) continue;
        if (improved_when) *improved_when = when;
        parts = std::move(replaced);
        partition.parts = static_cast<int>(parts.size());
        improved = replaced_any = true;
      }
      k += batch;
    }
  }
  if (replaced_any) {
    partition.leaves = std::move(parts);
    partition.merge = nullptr;  // these are merged already; what merging them again makes is not known
  }
  return partition;
}

std::vector<NodePtr> merged_leaves(std::vector<NodePtr> leaves, const SearchSettings& settings) {
  while (merge_once(leaves, settings)) {
  }
  return merge_interfacing_parts(std::move(leaves), settings);
}

std::vector<NodePtr> merged_leaves(const FoundPartition& partition, const SearchSettings& settings) {
  if (partition.merge && partition.merge->of == partition.leaves) return partition.merge->parts;
  return merged_leaves(partition.leaves, settings);
}

std::shared_ptr<const FoundPartition::Merge> merge_of(const std::vector<NodePtr>& leaves, const SearchSettings& settings) {
  return std::make_shared<const FoundPartition::Merge>(FoundPartition::Merge{leaves, merged_leaves(leaves, settings)});
}

std::vector<NodePtr> post_process(const FoundPartition& partition, const SearchSettings& settings, double retraction,
                                  int& cuts_done) {
  // Merging first makes the parts the search counted (SearchSettings::count_merged_parts).
  std::vector<NodePtr> leaves = merged_leaves(partition, settings);
  std::vector<std::pair<const Node*, int>> done;
  while (retract_once(leaves, settings, retraction, done, cuts_done)) {
  }
  // Each leaf settles on its own, so they are settled side by side.
  for_each_index(settings.ctx.pool, leaves.size(), [&](std::size_t i) { leaves[i] = settle_on_broadest_base(leaves[i], settings); });
  return leaves;
}

}  // namespace splitprint::core::partition

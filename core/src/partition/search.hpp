#pragma once
// Private to the partitioner: Algorithm 3's randomised recursive search over pieces kept in a cut
// tree (each piece remembers the piece and cut it came from, for the post-processing merge).

#include "procedures.hpp"
#include "union_cut.hpp"

#include <splitprint/core/partition.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace splitprint::core::partition {

struct Node;
using NodePtr = std::shared_ptr<const Node>;

struct Node {
  Mesh mesh;
  std::optional<Vec3> build_direction;  // set when the piece is printable (and fits) that way
  // Set when only its size keeps it from printing: it prints from this direction, but in no pose
  // found does it fit the build volume.
  std::optional<Vec3> oversized_direction;
  double volume = 0.0;
  NodePtr parent;                       // the piece this was cut from (null for the input's pieces)
  Plane cut;                            // the plane that cut `parent`
  std::vector<Plane> cut_union_with;    // and the further planes of a union extraction (§4.1)
  int cut_id = -1;                      // which cut of `parent` made it (siblings share it)
  int extracted_side = 0;               // +1/-1: the extracted piece of that cut; 0: a remainder
  int sibling_count = 0;                // pieces that cut made (this one included)
  // A union of leaves (a merge, or a group of parts searched again as one piece) has no parent: it
  // keeps the input piece it lies in and the planes that cut it out of that piece, so that it can
  // still merge with that piece's other leaves.
  NodePtr input_piece;
  std::vector<Plane> bounding_planes;
  bool printable() const { return build_direction.has_value(); }
  // The piece's primitives and what each one extracts, found on first use: a piece stays in the
  // search for many cuts and every restart begins at the input's pieces, so the same extraction is
  // asked for again and again (a tip's is computed once per piece, with the random cap normals of
  // its first computation). Each search thread has its own copies of the input's pieces, so nothing
  // here is shared between threads.
  struct Extraction {
    bool done = false;
    std::optional<CutProposal> proposal;
  };
  struct Primitives {
    std::shared_ptr<const FaceGraph> graph;  // for every procedure on the piece (read-only)
    // The detection grid (voxel_grid.hpp) of whichever of tips and junctions is known, for the other.
    std::shared_ptr<const VoxelGrid> detection;
    std::optional<std::vector<PlanarRegion>> bases;  // usable_bases, before the randomised order
    std::optional<std::vector<Tip>> tips;
    std::shared_ptr<const TipVolumeGrid> tip_volumes;  // with the tips (read-only)
    std::optional<std::vector<TJunction>> junctions;
    std::vector<Extraction> base_extractions, tip_extractions, junction_splits;  // by index
  };
  mutable Primitives primitives;
};

// Everything a search thread reads; shared, never written.
struct SearchSettings {
  ProcedureContext ctx;
  SearchParameters params;
  BuildVolume bed;
  int cut_budget = 1000;  // this thread's share
  bool restart = false;   // restart the search until the budget is spent (else one search)
  // Count a partition's parts as §4.5's merges leave them (merged_leaves), not as cut: merging
  // can make a partition of more pieces the one with fewer parts. Only where the leaves are the
  // whole of their input pieces (a piece searched alone cannot merge with the rest).
  bool count_merged_parts = false;
};

// A partition found: the leaves as cut, and how many parts they make (after merging, where the
// search counted merges; else leaves.size()).
struct FoundPartition {
  // What merged_leaves made of some leaves.
  struct Merge {
    std::vector<NodePtr> of, parts;
  };
  FoundPartition() = default;
  FoundPartition(std::vector<NodePtr> leaves_as_cut, int part_count, std::shared_ptr<const Merge> merged = nullptr)
      : leaves(std::move(leaves_as_cut)), parts(part_count), merge(std::move(merged)) {}
  std::vector<NodePtr> leaves;
  int parts = 0;
  // The merge of these leaves where the search counted their parts so (else null): the groups'
  // search and post-processing begin with the same merge, which can take half a second.
  std::shared_ptr<const Merge> merge;
  bool empty() const { return leaves.empty(); }
};

// Counters the threads publish and the controlling thread reads.
struct SearchMonitor {
  std::atomic<int> cuts{0};
  std::atomic<int> best_parts{0};  // fewest parts found by any thread so far (0: none yet)
  std::atomic<bool> cancelled{false};
  // The earliest point, in cuts made by one thread, at which some thread found a partition into the
  // fewest parts possible. Every thread stops there and only results found by then count, so the
  // outcome does not depend on how fast each thread ran.
  std::atomic<int> stop_at_cut{std::numeric_limits<int>::max()};
};

// One thread's search: each improvement with the number of cuts it had made when it found it.
struct SearchOutcome {
  struct Improvement {
    int found_at_cut = 0;
    FoundPartition partition;
    std::chrono::steady_clock::time_point found_when{};
  };
  std::vector<Improvement> improvements;  // fewer parts each time
  int cuts = 0;
  // The best partition found within the first `cuts` cuts (null if none).
  const Improvement* best_within(int cuts) const;
};

// Whether the piece prints from `direction` and fits the build volume that way.
bool printable_from(const Mesh& mesh, const Vec3& direction, const SearchSettings& settings);

// A direction the piece prints from (and fits the build volume): the hints first, in order (cheap),
// then find_build_direction; none when neither finds one. Then `oversized`, when given, is set to
// the first direction met that the piece prints from in a pose too large for the build volume (or
// to none).
std::optional<Vec3> printable_direction(const Mesh& mesh, std::span<const Vec3> hints, const SearchSettings& settings,
                                        std::optional<Vec3>* oversized = nullptr);

// The bounds of the mesh turned by `rotation` (about the origin): its posed box up to the shift.
BoundingBox rotated_bounds(const Mesh& mesh, const Eigen::Matrix3d& rotation);

// For a piece that prints from `direction` but does not fit the build volume: the cuts that make
// equal slabs of it across the bed axis its pose overshoots most (relative to that axis), as few
// as fit there (the bed's longer side for the two across it, which a slab may turn to), and at
// least two. Halving again and again would make 4 slabs of a side 2.4 times the bed's, where 3 fit.
std::vector<CutProposal> slab_cuts(const Mesh& mesh, const Vec3& direction, const BuildVolume& bed);

// A piece judged for printability: the hinted direction first, then find_build_direction.
std::shared_ptr<Node> make_node(const Mesh& mesh, std::optional<Vec3> hint, const SearchSettings& settings);

// The search threads options.threads asks for (0: one per core).
int search_threads(const PartitionOptions& options);

// Runs Algorithm 3, restarting until the cut budget is spent or monitor.stop_at_cut is reached.
// The roots must be this thread's own.
SearchOutcome run_search(const std::vector<NodePtr>& roots, const SearchSettings& settings, Rng& rng,
                         SearchMonitor& monitor);

// run_search on `roots` over `budget` cuts in options.threads threads (each with its own copies of
// the roots), stopping all of them where one reached the fewest parts possible: the partition of
// fewest parts found (empty if none), ties to the earliest. `stream` keeps different searches' random
// sequences apart (0: the whole model's first search). Adds the cuts made to result.cuts and sets
// result.threads; throws Cancelled when options.progress asks to stop. `found_when`, if given, is
// set to when the returned partition was found.
FoundPartition search_partition(const std::vector<NodePtr>& roots, const PartitionOptions& options,
                                const SearchSettings& settings, int budget, std::uint32_t stream,
                                const ProgressCallback& progress, PartitionResult& result,
                                std::chrono::steady_clock::time_point* found_when = nullptr);

// Pieces of the cut tree, other than the input's own components, that `leaves` split into at least
// three parts: each with its leaf count, fewest first (ties: larger volume first, then first met).
std::vector<std::pair<NodePtr, int>> split_pieces(const std::vector<NodePtr>& leaves);

// The fewest parts a partition completed from `pieces` can make (merges aside): one for each piece
// that prints, two at least for each that does not.
std::size_t fewest_parts_from(const std::vector<NodePtr>& pieces);

// Merging takes up to a tenth of a second and seldom saves more than this many parts.
inline constexpr std::size_t kMergeSavings = 3;

// Whether a partition completed from `pieces` can make fewer parts than `best`, one found before:
// where merges are counted, a partition kMergeSavings or more above the best counts as cut (the
// search does not merge it), and below that one may merge into fewer. Below a branch that cannot
// improve, the cuts only spend time: the search does not go there.
bool may_improve_on(const std::vector<NodePtr>& pieces, int best, bool count_merged_parts);

// Settings for searching a piece of `parts` parts alone, where only fewer parts can replace them:
// its leaves are not merged with the rest's there, and the depth bound keeps to partitions of fewer
// parts (a piece of three: one cut).
SearchSettings alone(const SearchSettings& settings, std::size_t parts);

// Searches each of split_pieces again, alone, sharing `budget` cuts (the whole model's search
// spread its cuts over every piece at once): a piece that a new search splits into fewer parts has
// its leaves replaced when the whole partition then makes fewer parts (merges counted as
// settings.count_merged_parts asks), and the pieces are visited again while that helps and cuts
// remain. Each search takes the next `stream` (and moves it on). `improved_when`, if given, is set
// to when the last replacement's partition was found (left alone when nothing is replaced).
FoundPartition search_pieces_again(FoundPartition partition, const PartitionOptions& options,
                                   const SearchSettings& settings, int budget, std::uint32_t& stream,
                                   PartitionResult& result,
                                   std::chrono::steady_clock::time_point* improved_when = nullptr);

// Searches groups of three parts of one input piece that share caps again, each group glued into
// one piece and searched alone with a share of `budget` cuts (split_pieces holds only pieces of
// the cut tree; three parts of different branches may make two): a group that prints whole, or
// that its search splits into fewer parts, is replaced when the whole partition then makes fewer
// parts, and the groups of the new parts are visited while that helps and cuts remain. A partition
// that changed holds its parts as merged (merged_leaves, when settings.count_merged_parts).
// `stream` and `improved_when` as for search_pieces_again.
FoundPartition search_groups_again(FoundPartition partition, const PartitionOptions& options,
                                   const SearchSettings& settings, int budget, std::uint32_t& stream,
                                   PartitionResult& result,
                                   std::chrono::steady_clock::time_point* improved_when = nullptr);

// §4.5's merges: sibling leaves replaced by their parent where the parent prints from one of their
// directions, then other interfacing leaves merged (merge_interfacing_parts).
std::vector<NodePtr> merged_leaves(std::vector<NodePtr> leaves, const SearchSettings& settings);
// merged_leaves of the partition's leaves: its merge where that is of those leaves (settings as the
// search's, which the merge does not read beyond the context and the build volume).
std::vector<NodePtr> merged_leaves(const FoundPartition& partition, const SearchSettings& settings);
// merged_leaves of `leaves`, kept with the leaves it is of (for FoundPartition::merge).
std::shared_ptr<const FoundPartition::Merge> merge_of(const std::vector<NodePtr>& leaves, const SearchSettings& settings);

// §4.5: merged_leaves, then extracted pieces' cut planes moved back by `retraction` where every
// resulting piece still prints, and each leaf stood on its broadest flat region it prints from, when
// that is broader than what it rests on. Returns the new leaves and adds the cuts made to `cuts_done`.
std::vector<NodePtr> post_process(const FoundPartition& partition, const SearchSettings& settings, double retraction,
                                  int& cuts_done);

// §4.5's merge of any two leaves of one input piece that share a cap (not only siblings that make up
// their parent): the piece is cut into cells by every plane that cut the leaves' ancestors, each
// cell goes to the leaf it lies in, and the leaves are replaced by the fewest groups whose cells
// unite into parts that print from one of the groups' directions or, failing those, from a
// direction find_build_direction finds (groups grown by uniting two that share a cap). Merged
// leaves have no parent. Leaves are kept as they are where the cells do not work out.
std::vector<NodePtr> merge_interfacing_parts(std::vector<NodePtr> leaves, const SearchSettings& settings);

// A set of leaves: bit i stands for the i-th.
using LeafSet = std::uint64_t;

// The input piece a leaf lies in (through the cut tree, then a union's input_piece).
NodePtr input_piece_of(const NodePtr& leaf);
// The leaves' indices by the input piece they lie in, pieces in order of first appearance.
std::vector<std::pair<NodePtr, std::vector<std::size_t>>> leaves_by_input_piece(const std::vector<NodePtr>& leaves);

// Some leaves of one input piece as the cells that piece makes when every plane of their ancestry
// cuts it, each cell given to the leaf it lies in, so that the union of any of them can be glued.
class LeafCells {
 public:
  // None when a cut fails, some cell fits none of the leaves, or there are more than 64 leaves.
  static std::optional<LeafCells> of(std::span<const NodePtr> leaves, const Node& piece,
                                     const SearchSettings& settings);
  std::size_t size() const { return around_.size(); }
  LeafSet all() const { return size() == 64 ? ~LeafSet{0} : (LeafSet{1} << size()) - 1; }
  // The leaves sharing a cap with leaf i.
  LeafSet around(std::size_t i) const { return around_[i]; }
  // The leaves of `set` glued into one closed mesh; none where they do not glue into one, or leave
  // a needle triangle on a plane.
  std::optional<Mesh> unite(LeafSet set) const;
  // The planes of the ancestry of the leaves in `set`, once each.
  std::vector<Plane> planes_of(LeafSet set) const;

 private:
  LeafCells(CellComplex complex, std::vector<int> owner, std::vector<std::vector<Plane>> leaf_planes,
            double length_scale);
  CellComplex complex_;
  WeldedCells welded_;
  std::vector<int> owner_;                      // per cell
  std::vector<std::vector<Plane>> leaf_planes_;  // per leaf
  std::vector<LeafSet> around_;                 // per leaf
  double length_scale_ = 0.0;
};

// A union of leaves of `piece` as a node with no parent (printable or not, as judged from `hints`
// then find_build_direction), bounded there by `planes`.
std::shared_ptr<Node> union_node(const Mesh& mesh, const NodePtr& piece, std::vector<Plane> planes,
                                 std::span<const Vec3> hints, const SearchSettings& settings);
// The fewest of `groups` that cover `all` exactly, as indices into `groups`, ties to the cover met
// first (each leaf's lowest-index group first); empty when none covers it. merge_interfacing_parts
// groups a piece's leaves with it, every leaf being a group of its own.
std::vector<std::size_t> fewest_groups(std::span<const LeafSet> groups, LeafSet all);

// Leaves without a first layer under FirstLayerRule: a part on a tip or an edge is turned onto a flat
// region that gives one, or else cut across its build direction where the section is thick enough,
// each piece then standing on the cap. A leaf nothing helps is kept as it is. Adds the cuts
// made to `cuts_done`.
std::vector<NodePtr> give_first_layers(const std::vector<NodePtr>& leaves, const SearchSettings& settings,
                                       const FirstLayerRule& rule, int& cuts_done);

}  // namespace splitprint::core::partition

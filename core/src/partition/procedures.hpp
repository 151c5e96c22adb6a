#pragma once
// Private to the partitioner: the shared vocabulary of the paper's three splitting procedures (§4.1-4.3)
// and the printable-region growth they all use. Owners: base extraction, region growth and the search
// (base_extraction.cpp, region_growth.cpp, search.cpp); tips and T-junctions (voxel_grid.cpp,
// tip_extraction.cpp, t_junction.cpp).

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>
#include <splitprint/core/printability.hpp>

#include <algorithm>
#include <array>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <vector>

namespace splitprint::core::partition {

using Rng = std::mt19937_64;

// What the search knows about one piece of the model.
struct Piece {
  Mesh mesh;
  std::optional<Vec3> build_direction;  // set once the piece is known printable that way
};

// A proposed cut. The extracted sub-part is the connected component, on side `extracted_side` of
// `plane`, that contains `anchor` (the base, tip or junction it was grown from).
struct UnionCut;

// Base extraction's proposals may name further planes (§4.1's union): the sub-part is then the
// union, over all of them, of the component on `extracted_side` of each plane that holds the anchor.
struct CutProposal {
  Plane plane;                          // the plane of the largest sub-part
  std::vector<Plane> union_with;        // the other planes of a union, if any
  std::shared_ptr<const UnionCut> united;  // that union's pieces, when the proposal comes with them
  int extracted_side = +1;              // +1: above the plane (normal side), -1: below
  Vec3 anchor = Vec3::Zero();
  std::optional<Vec3> build_direction;  // printable direction of the extracted sub-part, if known
  double extracted_volume = 0.0;        // estimate, for ranking proposals
};

class TaskPool;

struct ProcedureContext {
  double theta_crit_deg = 150.0;
  PrintabilityTolerance tolerance{};
  double model_size = 1.0;  // longest side of the whole model, for relative tolerances
  bool unite_sub_parts = true;  // base extraction's union (PartitionOptions::unite_sub_parts)
  TaskPool* pool = nullptr;     // helps with a procedure's independent parts; null: one thread
};

inline std::array<Vec3, 3> triangle_corners(const Mesh& mesh, Mesh::FaceHandle f) {
  auto fv = mesh.cfv_iter(f);
  const Vec3& a = mesh.point(*fv);
  const Vec3& b = mesh.point(*++fv);
  return {a, b, mesh.point(*++fv)};
}

inline double point_triangle_distance_squared(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a);
  const double n2 = n.squaredNorm();
  if (n2 > 0.0) {
    const Vec3 q = p - n * (n.dot(p - a) / n2);
    const bool inside = (b - a).cross(q - a).dot(n) >= 0.0 && (c - b).cross(q - b).dot(n) >= 0.0 &&
                        (a - c).cross(q - c).dot(n) >= 0.0;
    if (inside) return (p - q).squaredNorm();
  }
  auto segment = [&](const Vec3& u, const Vec3& v) {
    const Vec3 e = v - u;
    const double e2 = e.squaredNorm();
    const double t = e2 > 0.0 ? std::clamp((p - u).dot(e) / e2, 0.0, 1.0) : 0.0;
    return (p - (u + t * e)).squaredNorm();
  };
  return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

// A lower bound on point_triangle_distance_squared, a fraction of its cost: the squared distance to
// the triangle's bounding box. Searches for the nearest triangle skip those whose bound exceeds the
// nearest so far by more than rounding (`(1 + 1e-9)` times it), which cannot be nearer.
inline double triangle_box_distance_squared(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 low = a.cwiseMin(b).cwiseMin(c), high = a.cwiseMax(b).cwiseMax(c);
  return (p - p.cwiseMax(low).cwiseMin(high)).squaredNorm();
}
constexpr double kNearerMargin = 1.0 + 1e-9;

inline double distance_to_box(const Vec3& p, const BoundingBox& box) {
  return (p - p.cwiseMax(box.min).cwiseMin(box.max)).norm();
}

// A plane passing just outside the cut's snapping distance of a vertex leaves needle triangles at
// the section. Parts must have none (verify-partition calls a face degenerate below a doubled area
// of 1e-12·L²; this keeps a margin for float32 output), so such a cut counts as failed.
bool has_needle_at(std::span<const Mesh> pieces, const Plane& plane, double length_scale);
// The length the needle test is relative to: the whole model's, as verify-partition judges parts.
double needle_length_scale(const ProcedureContext& ctx);

// Whether a piece prints standing on its lowest point along `direction`, at the context's θcrit and
// tolerance (the build volume aside).
bool prints_from(const Mesh& mesh, const Vec3& direction, const ProcedureContext& ctx);

// A planar region of a part: faces with equal normals connected by edges.
struct PlanarRegion {
  std::vector<Mesh::FaceHandle> faces;
  Vec3 normal;   // outward unit normal of the region
  double offset; // normal·x for points of the region
  double area;
};

// A part's faces and vertex-face incidences as flat arrays (indices as in the mesh), for procedures
// that grow regions over one part many times: OpenMesh's circulators would cost more than the growth.
struct FaceGraph {
  explicit FaceGraph(const Mesh& part);
  std::span<const int> faces_around(int vertex) const {
    return {faces_of_vertex.data() + first_face_of_vertex[vertex],
            faces_of_vertex.data() + first_face_of_vertex[vertex + 1]};
  }
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> corners;   // per face, in the mesh's order; {-1, -1, -1} if deleted
  std::vector<Vec3> doubled_normal;          // (b − a) × (c − a)
  std::vector<int> first_face_of_vertex;     // faces around v: faces_of_vertex[first[v] .. first[v + 1])
  std::vector<int> faces_of_vertex;
};

// Planar regions that can serve as bases (§4.1: adjacent planes within θcrit, no neighbouring face
// below), in the randomised area order u_i^(a_max/a_i), largest first.
std::vector<PlanarRegion> candidate_bases(const Mesh& part, const ProcedureContext& ctx, Rng& rng);
// Its two steps: the regions that can serve as bases (in a fixed order), and the randomised order
// (indices into them, first to try first).
std::vector<PlanarRegion> usable_bases(const Mesh& part, const ProcedureContext& ctx);
// The same on the part's graph, when the caller keeps one per piece for all its procedures.
std::vector<PlanarRegion> usable_bases(const Mesh& part, const FaceGraph& graph, const ProcedureContext& ctx);
std::vector<std::size_t> randomised_area_order(const std::vector<PlanarRegion>& bases, Rng& rng);

// Priority-queue growth (§4.1 step 1 and Algorithm 2's PRINTABLEPART): starting from `seeds`, visit
// faces in order of height along `direction` above `reference`, while they are printable from it.
struct Growth {
  // Height along direction where growth stopped: the cut plane {direction·x = stop_height} (absolute,
  // like Plane::offset, not relative to the reference).
  double stop_height = 0.0;
  std::optional<Mesh::FaceHandle> limiting_face;  // the first face that was not printable
  std::optional<Mesh::VertexHandle> limiting_vertex;  // its vertex closest to the reference
  bool exhausted = false;  // every reachable face was printable: the whole component is printable
  // Volume enclosed by the visited faces and the plane {direction·x = stop_height} (faces crossing
  // that plane count whole, so it is an estimate); exact for an exhausted closed component. 0 when
  // the growth was asked not to measure it.
  double volume = 0.0;
};
Growth grow_printable_region(const Mesh& part, std::span<const Mesh::FaceHandle> seeds,
                             const Vec3& direction, double reference_height, const ProcedureContext& ctx);
// The same growth when the sweep (queue order, stop plane) and the build direction differ, as after
// Algorithm 1's plane rotations: faces are visited by height along `sweep` and checked for
// printability along `build_direction` from the bed plane {build_direction·x = bed_height}.
// stop_height is then measured along `sweep`. The first form is this one with sweep = direction.
Growth grow_printable_region(const Mesh& part, std::span<const Mesh::FaceHandle> seeds,
                             const Vec3& build_direction, double bed_height, const Vec3& sweep,
                             const ProcedureContext& ctx);

// Whether a growth measures Growth::volume (tip extraction measures its own on a voxel grid).
enum class GrowthVolume { measured, not_needed };
Growth grow_printable_region(const FaceGraph& part, std::span<const Mesh::FaceHandle> seeds,
                             const Vec3& build_direction, double bed_height, const Vec3& sweep,
                             const ProcedureContext& ctx, GrowthVolume volume = GrowthVolume::measured);

// §4.1 Algorithm 1: the largest printable sub-part above `base`, with plane rotations towards the
// limiting vertex (15° halving to 0.1°): the union of every rotation's sub-part (the plane of the
// largest, union_with the others). The build direction of the result is -base.normal.
std::optional<CutProposal> extract_base(const Mesh& part, const PlanarRegion& base, const ProcedureContext& ctx);
std::optional<CutProposal> extract_base(const Mesh& part, const FaceGraph& graph, const PlanarRegion& base,
                                        const ProcedureContext& ctx);

// §4.2: tips found by multi-scale template matching on a voxel grid of the part.
struct Tip {
  Vec3 position;
  Vec3 direction;  // unit vector pointing out of the tip
};
std::vector<Tip> detect_tips(const Mesh& part, const ProcedureContext& ctx);
// The same on the part's detection_grid (voxel_grid.hpp), which a piece asked for both tips and
// T-junctions voxelises once.
class VoxelGrid;
std::vector<Tip> detect_tips(const VoxelGrid& detection, TaskPool* pool = nullptr);
// Algorithm 2: the largest printable sub-part grown from the tip over 30 sampled cap normals, the 5
// best refined towards their limiting faces.
std::optional<CutProposal> extract_tip(const Mesh& part, const Tip& tip, const ProcedureContext& ctx, Rng& rng);
// The coarse voxel grid extract_tip measures a candidate's volume on: a piece's tips can share one.
// Voxelised in chunks on `pool` when given (the same grid).
class TipVolumeGrid;
std::shared_ptr<const TipVolumeGrid> tip_volume_grid(const Mesh& part, TaskPool* pool = nullptr);
std::optional<CutProposal> extract_tip(const Mesh& part, const FaceGraph& graph, const Tip& tip,
                                       const TipVolumeGrid& volumes, const ProcedureContext& ctx, Rng& rng);

// §4.3: T-junction centres from the voxel graph, and the split they suggest (narrow component's
// initial cut, base extraction on the wide side from it, initial cut undone).
struct TJunction {
  Vec3 narrow_centre;
  Vec3 wide_centre;
};
std::vector<TJunction> detect_t_junctions(const Mesh& part, const ProcedureContext& ctx);
std::vector<TJunction> detect_t_junctions(const VoxelGrid& detection, TaskPool* pool = nullptr);
std::optional<CutProposal> split_t_junction(const Mesh& part, const TJunction& junction,
                                            const ProcedureContext& ctx, Rng& rng);

}  // namespace splitprint::core::partition

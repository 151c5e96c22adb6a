// §4.3: T-junctions from distance shells on the voxel graph, and their split: an initial cut through
// the narrow branch, base extraction on the wide side from the new cut face, the initial cut undone.

#include "partition/procedures.hpp"
#include "partition/task_pool.hpp"
#include "partition/voxel_grid.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>

namespace splitprint::core::partition {

namespace {

constexpr int kSampleStride = 5;     // every fifth voxel along each axis
constexpr int kMaxDistance = 20;     // largest shell radius, in graph steps
constexpr double kComponentRatio = 3.0;
// Shell components smaller than this are staircase noise where the shell grazes the surface, not a
// branch of the shape (a branch's cross-section at radius k has at least about k voxels).
constexpr std::size_t kMinComponentVoxels = 4;
// Samples that see the same junction report narrow centres a sample stride or two apart.
constexpr double kMergeDistanceVoxels = 2.0 * kSampleStride;

struct Detection {
  TJunction junction;
  double ratio;
};

// The first shell (k = 1..20) around `start` whose two largest components differ by the ratio, the
// smaller one leading into a branch that goes on (not a patch cut off by a convex corner, which ends
// within k/2 steps of a shell that isolates it).
std::optional<Detection> junction_at(ShellWalk& walk, const VoxelGrid& grid, const VoxelCoord& start) {
  walk.start(start);
  for (int k = 1; k <= kMaxDistance; ++k) {
    if (walk.next_shell() == 0) return std::nullopt;
    const std::vector<std::size_t>& sizes = walk.shell_components();
    // Components are sorted by size: skip the noise at the end.
    std::size_t significant = 0;
    while (significant < sizes.size() && sizes[significant] >= kMinComponentVoxels) ++significant;
    if (significant < 2) continue;
    const double ratio = static_cast<double>(sizes[0]) / static_cast<double>(sizes[1]);
    if (ratio < kComponentRatio) continue;
    const int persistence = k / 2 + 1;
    if (walk.reach_beyond(1, persistence) < persistence) continue;
    return Detection{{grid.centre(walk.component_mean(1)), grid.centre(walk.component_mean(0))}, ratio};
  }
  return std::nullopt;
}

// The cap faces of `piece` lying in `plane` with outward normal along the plane's normal, as the
// connected planar region nearest `point`; its squared distance to the point comes with it.
std::optional<std::pair<PlanarRegion, double>> cap_region_near(const Mesh& piece, const Plane& plane,
                                                               const Vec3& point, double tolerance) {
  std::vector<char> in_cap(piece.n_faces(), 0);
  for (auto f : piece.faces()) {
    if (face_unit_normal(piece, f).dot(plane.normal) < 1.0 - 1e-6) continue;
    bool on_plane = true;
    for (auto v : piece.fv_range(f)) on_plane = on_plane && std::abs(plane.signed_distance(piece.point(v))) <= tolerance;
    in_cap[f.idx()] = on_plane;
  }
  std::optional<std::pair<PlanarRegion, double>> best;
  std::vector<char> seen(piece.n_faces(), 0);
  for (auto f0 : piece.faces()) {
    if (!in_cap[f0.idx()] || seen[f0.idx()]) continue;
    PlanarRegion region{{}, plane.normal, plane.offset, 0.0};
    double nearest = std::numeric_limits<double>::infinity();
    std::vector<Mesh::FaceHandle> stack{f0};
    seen[f0.idx()] = 1;
    while (!stack.empty()) {
      const auto f = stack.back();
      stack.pop_back();
      region.faces.push_back(f);
      region.area += face_area(piece, f);
      Vec3 centroid = Vec3::Zero();
      for (auto v : piece.fv_range(f)) centroid += piece.point(v) / 3.0;
      nearest = std::min(nearest, (centroid - point).squaredNorm());
      for (auto g : piece.ff_range(f)) {
        if (in_cap[g.idx()] && !seen[g.idx()]) {
          seen[g.idx()] = 1;
          stack.push_back(g);
        }
      }
    }
    if (!best || nearest < best->second) best.emplace(std::move(region), nearest);
  }
  return best;
}

// Shell walks lent to the sample planes searched side by side: one per thread at work, each made
// when first asked for (a walk holds a stamp per voxel of the grid).
class ShellWalks {
 public:
  explicit ShellWalks(const VoxelGrid& grid) : grid_(grid) {}

  std::unique_ptr<ShellWalk> take() {
    {
      const std::lock_guard lock(mutex_);
      if (!free_.empty()) {
        std::unique_ptr<ShellWalk> walk = std::move(free_.back());
        free_.pop_back();
        return walk;
      }
    }
    return std::make_unique<ShellWalk>(grid_);
  }

  void give_back(std::unique_ptr<ShellWalk> walk) {
    const std::lock_guard lock(mutex_);
    free_.push_back(std::move(walk));
  }

 private:
  const VoxelGrid& grid_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<ShellWalk>> free_;
};

}  // namespace

std::vector<TJunction> detect_t_junctions(const Mesh& part, const ProcedureContext& ctx) {
  return detect_t_junctions(detection_grid(part, ctx.pool), ctx.pool);
}

std::vector<TJunction> detect_t_junctions(const VoxelGrid& grid, TaskPool* pool) {
  const VoxelCoord& n = grid.dims();
  // Sample on the lattice offset by half a stride, so that thin shapes are not missed by the origin.
  // The planes of samples are independent of each other; their detections join in plane order.
  const int first = kSampleStride / 2;
  const auto planes = static_cast<std::size_t>(n[2] > first ? (n[2] - first + kSampleStride - 1) / kSampleStride : 0);
  std::vector<std::vector<Detection>> found(planes);
  ShellWalks walks(grid);
  for_each_index(pool, planes, [&](std::size_t plane) {
    const int z = first + static_cast<int>(plane) * kSampleStride;
    std::unique_ptr<ShellWalk> walk = walks.take();
    for (int y = first; y < n[1]; y += kSampleStride) {
      for (int x = first; x < n[0]; x += kSampleStride) {
        const VoxelCoord c{x, y, z};
        if (!grid.inside(c)) continue;
        if (auto d = junction_at(*walk, grid, c)) found[plane].push_back(*d);
      }
    }
    walks.give_back(std::move(walk));
  });
  std::vector<Detection> detections;
  for (const std::vector<Detection>& in_plane : found) detections.insert(detections.end(), in_plane.begin(), in_plane.end());
  // Keep the clearest detection among those naming the same narrow branch.
  std::stable_sort(detections.begin(), detections.end(),
                   [](const Detection& a, const Detection& b) { return a.ratio > b.ratio; });
  const double merge = kMergeDistanceVoxels * grid.spacing();
  std::vector<TJunction> junctions;
  for (const Detection& d : detections) {
    const bool duplicate = std::any_of(junctions.begin(), junctions.end(), [&](const TJunction& j) {
      return (j.narrow_centre - d.junction.narrow_centre).norm() <= merge;
    });
    if (!duplicate) junctions.push_back(d.junction);
  }
  return junctions;
}

std::optional<CutProposal> split_t_junction(const Mesh& part, const TJunction& junction,
                                            const ProcedureContext& ctx, Rng& /*rng*/) {
  const Vec3 offset = junction.narrow_centre - junction.wide_centre;
  if (!(offset.norm() > 0.0)) return std::nullopt;
  // The initial cut through the narrow centre, its normal pointing to the narrow side.
  const Plane initial = Plane::through_point(offset, junction.narrow_centre);
  CutResult cut;
  try {
    cut = plane_cut(part, initial, -1.0, parallel_for(ctx.pool));
  } catch (const InvalidMesh&) {
    return std::nullopt;  // the section cannot be capped (the part touches itself there): no split
  }
  const double tolerance = 1e-6 * std::max(bounding_box(part).diagonal(), ctx.model_size);

  // The wide side is the piece below the plane whose new cap face passes nearest the narrow centre.
  const Mesh* wide = nullptr;
  std::optional<PlanarRegion> base;
  double nearest = std::numeric_limits<double>::infinity();
  for (const Mesh& piece : cut.below) {
    auto region = cap_region_near(piece, initial, junction.narrow_centre, tolerance);
    if (region && region->second < nearest) {
      nearest = region->second;
      wide = &piece;
      base = std::move(region->first);
    }
  }
  if (!wide) return std::nullopt;  // the plane missed the part: nothing to split
  const auto extracted = extract_base(*wide, *base, ctx);
  if (!extracted) return std::nullopt;

  // Volume of the narrow side of the initial cut (the piece capped nearest the narrow centre).
  double narrow_volume = 0.0;
  nearest = std::numeric_limits<double>::infinity();
  for (const Mesh& piece : cut.above) {
    auto region = cap_region_near(piece, initial.flipped(), junction.narrow_centre, tolerance);
    if (region && region->second < nearest) {
      nearest = region->second;
      narrow_volume = signed_volume(piece);
    }
  }

  // Everything on the wide side prints from the cap: the initial cut itself is the split, and the
  // wide side's build direction is known.
  auto on_extracted_side = [&](const Plane& plane, const Vec3& p) {
    return plane.signed_distance(p) * extracted->extracted_side > 0.0;
  };
  const bool whole = std::all_of(wide->vertices().begin(), wide->vertices().end(), [&](auto v) {
    const Vec3& p = wide->point(v);
    return on_extracted_side(extracted->plane, p) ||
           std::any_of(extracted->union_with.begin(), extracted->union_with.end(),
                       [&](const Plane& plane) { return on_extracted_side(plane, p); });
  });
  CutProposal proposal;
  if (whole) {
    proposal.plane = initial;
    proposal.extracted_side = -1;
    proposal.anchor = junction.narrow_centre - 1e-3 * ctx.model_size * initial.normal;
    proposal.build_direction = -initial.normal;
    proposal.extracted_volume = extracted->extracted_volume;
    return proposal;
  }
  // Undo the initial cut: on the whole part, the plane the base extraction found separates the narrow
  // branch (with the residue grown over from the cap) from the wide one. The narrow centre lies on
  // the base's side of that plane, inside the part; that side's printability is not known.
  if (!on_extracted_side(extracted->plane, junction.narrow_centre)) return std::nullopt;
  proposal.plane = extracted->plane;
  proposal.union_with = extracted->union_with;  // its pieces were the wide side's, not the part's
  proposal.extracted_side = extracted->extracted_side;
  proposal.anchor = junction.narrow_centre;
  proposal.extracted_volume = narrow_volume + extracted->extracted_volume;
  return proposal;
}

}  // namespace splitprint::core::partition

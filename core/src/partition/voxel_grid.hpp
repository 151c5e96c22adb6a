#pragma once
// Private to the partitioner: a ±1 voxelisation of a closed mesh and the voxel graph walks the tip
// and T-junction detectors (§4.2, §4.3) run on it.

#include <splitprint/core/mesh.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace splitprint::core::partition {

class TaskPool;

using VoxelCoord = std::array<int, 3>;

// A regular grid of cubic voxels; a voxel is inside (+1) when its centre is inside the mesh, else
// outside (-1). Voxels beyond the grid read as outside.
class VoxelGrid {
 public:
  VoxelGrid(VoxelCoord dims, const Vec3& origin, double spacing);

  const VoxelCoord& dims() const { return dims_; }
  double spacing() const { return spacing_; }
  std::size_t size() const { return values_.size(); }

  bool in_bounds(const VoxelCoord& c) const {
    return c[0] >= 0 && c[1] >= 0 && c[2] >= 0 && c[0] < dims_[0] && c[1] < dims_[1] && c[2] < dims_[2];
  }
  // x varies fastest, then y, then z: a z column is strided by dims[0]*dims[1].
  std::size_t index(const VoxelCoord& c) const {
    return static_cast<std::size_t>(c[0]) +
           static_cast<std::size_t>(dims_[0]) * (static_cast<std::size_t>(c[1]) +
                                                  static_cast<std::size_t>(dims_[1]) * static_cast<std::size_t>(c[2]));
  }
  VoxelCoord coord(std::size_t index) const;
  std::int8_t value(const VoxelCoord& c) const { return in_bounds(c) ? values_[index(c)] : std::int8_t{-1}; }
  bool inside(const VoxelCoord& c) const { return value(c) > 0; }
  bool inside(std::size_t index) const { return values_[index] > 0; }
  void set(std::size_t index, std::int8_t v) { values_[index] = v; }
  std::span<const std::int8_t> values() const { return values_; }

  Vec3 centre(const VoxelCoord& c) const;
  // Centre of a point given in fractional voxel coordinates (as an average of voxel coordinates is).
  Vec3 centre(const Vec3& fractional) const;
  // The voxel containing p, clamped into the grid.
  VoxelCoord voxel_of(const Vec3& p) const;
  std::size_t inside_count() const;
  double voxel_volume() const { return spacing_ * spacing_ * spacing_; }

 private:
  VoxelCoord dims_;
  Vec3 origin_;  // corner of voxel (0,0,0)
  double spacing_;
  std::vector<std::int8_t> values_;
};

// Voxelises a closed mesh with `resolution` voxels along its longest side by parity along z columns:
// each column's ray through the voxel centres is intersected with the triangles above/below it
// (bucketed by their xy bounds), with a consistent tie rule so that a ray through a shared edge
// counts exactly one crossing. Throws InvalidMesh for an empty or flat mesh. Faces and columns are
// taken in chunks on `pool` (when given); the grid is the same either way.
VoxelGrid voxelise(const Mesh& mesh, int resolution = 100, TaskPool* pool = nullptr);

// The grid tips (§4.2) and T-junctions (§4.3) are detected on: 100 voxels along the part's longest
// side, as in the paper.
constexpr int kDetectionResolution = 100;
VoxelGrid detection_grid(const Mesh& part, TaskPool* pool = nullptr);

// The 26 offsets to a voxel's neighbours across faces, edges and corners.
std::span<const VoxelCoord> neighbour_offsets26();

// Breadth-first distance shells over the 6-connected graph of inside voxels: shell k holds the inside
// voxels at graph distance exactly k from the start. Reusable across starts without clearing. Works
// on a copy of the grid padded by one outside voxel, so the walks need no bounds checks.
class ShellWalk {
 public:
  static constexpr int kMaxDistance = 100;  // a walk ends after this many shells

  explicit ShellWalk(const VoxelGrid& grid);
  ~ShellWalk();  // its stamp array goes to the next walk
  ShellWalk(const ShellWalk&) = delete;
  ShellWalk& operator=(const ShellWalk&) = delete;
  void start(const VoxelCoord& voxel);  // the start voxel must be inside
  // Advances to the next shell and returns its size: 0 once no voxel is farther away.
  std::size_t next_shell();
  int distance() const { return distance_; }
  // The sizes of the current shell's connected components, largest first (ties in the order
  // labelled). The 6-graph is bipartite (x+y+z changes parity at every step), so voxels of one shell
  // touch only across edges: 12-neighbour linking gives the same components as 26-neighbour
  // linking, at half the cost.
  const std::vector<std::size_t>& shell_components();
  // The mean voxel coordinate of component `index` of the current shell's components.
  Vec3 component_mean(std::size_t index) const;
  // How many further graph steps the inside voxels reach beyond component `index` of the current
  // shell's components, away from the start, counted up to `limit`: a branch of the shape goes on,
  // a patch cut off by a convex corner ends at once.
  int reach_beyond(std::size_t index, int limit);

 private:
  // One stamp per padded voxel holds all a walk asks of it (one array of two bytes a voxel: the walk
  // is bound by memory access, and four-byte stamps took up to 1.14× the time). Walk w owns the
  // stamps from base_ = w * kStampSpan: base_ + k for a voxel reached at distance k, base_ +
  // kLabelled once the component pass of its shell has labelled it. Everything at or above base_ is
  // closed to the walk, so outside voxels hold the largest stamp. Each reach_beyond probe marks the
  // voxels it crosses, which the walk has not reached, with a stamp of its own just below base_ and
  // above every stamp of the walk before: they stay open to the walk.
  using Stamp = std::uint16_t;
  static constexpr Stamp kStampSpan = 256;
  static constexpr Stamp kLabelled = kMaxDistance + 1;
  static constexpr Stamp kProbes = kStampSpan - kLabelled - 1;  // below base_, above the last walk's
  static constexpr Stamp kOutside = 0xffffu;
  VoxelCoord padded_;
  std::vector<Stamp> stamp_;
  Stamp base_ = 0;
  Stamp probes_ = 0;  // reach_beyond calls in the current walk
  int distance_ = 0;
  int labelled_distance_ = -1;  // the shell the components below belong to
  // Whether every shell so far is the whole sphere |x| + |y| + |z| = distance around the start (the
  // walk has met no outside voxel yet): such a shell is one component, so it needs no labelling.
  bool whole_spheres_ = true;
  std::array<std::ptrdiff_t, 6> steps_{};
  std::array<std::ptrdiff_t, 12> links_{};
  std::vector<std::uint32_t> shell_;
  std::vector<std::uint32_t> next_;
  std::vector<std::uint32_t> queue_;
  // The current shell's voxels by component in labelling order: component c holds
  // labelled_voxels_[component_start_[c], component_start_[c + 1]).
  std::vector<std::uint32_t> labelled_voxels_;
  std::vector<std::size_t> component_start_;
  std::vector<std::size_t> order_;  // sorted position -> labelling order
  std::vector<std::size_t> sizes_;  // sorted
  VoxelCoord unpad(std::size_t padded_index) const;
};

}  // namespace splitprint::core::partition

#pragma once
// Private to the partitioner: the cut §4.1 ends with. Base extraction finds one printable sub-part
// per rotation of its cut plane, all printable from the same base and connected through it; the
// paper outputs their union, a sub-part bounded by several planes.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace splitprint::core::detail {
class UnbuiltSide;
}

namespace splitprint::core::partition {

class TaskPool;

struct UnionCut {
  Mesh extracted;          // the union of the sub-parts
  std::vector<Mesh> rest;  // what remains, one mesh per connected piece
};

// The part cut into cells by planes added one at a time (cells a plane misses are shared, not
// copied), so a union can grow plane by plane.
class CellComplex {
 public:
  explicit CellComplex(const Mesh& part);
  // The same with the part itself, not a copy, as its first cell: for a complex (and what it is
  // cut into) that does not outlive the part.
  static CellComplex borrowing(const Mesh& part);
  // This complex cut by one more plane; nullopt when a cut fails. The cells it crosses are cut on
  // `pool` (when given) side by side. With `sub_parts_side` (+1 or -1), a cell on that side of no
  // plane so far leaves its piece on the other side of this one unbuilt: no union without the rest
  // (unite's with_rest false) reads it. Every cell must be built.
  std::optional<CellComplex> cut(const Plane& plane, TaskPool* pool = nullptr, int sub_parts_side = 0) const;
  // Builds the cells cut() left unbuilt, in their places: the cells are then those a cut without
  // `sub_parts_side` makes. False when a cell's meshes fail to build (that cut would have failed).
  bool build_cells();
  // union_cut over the planes cut so far; `rest` is left empty unless `with_rest`, which needs
  // every cell built.
  std::optional<UnionCut> unite(int side, const Vec3& anchor, double length_scale, bool with_rest) const;

  struct Cell {
    std::shared_ptr<const Mesh> mesh;  // null while unbuilt
    std::vector<signed char> sides;    // per plane: +1 on its normal side, -1 on the other
    // While unbuilt: what builds its meshes (one cell each).
    std::shared_ptr<const detail::UnbuiltSide> unbuilt;
  };
  const std::vector<Cell>& cells() const { return cells_; }
  const std::vector<Plane>& planes() const { return planes_; }
  double on_plane_tolerance() const { return on_plane_; }

 private:
  CellComplex() = default;
  // One tolerance for every cell, plane_cut's default for the part: the copies of a cap that two
  // cells share must be split alike by the planes after it.
  double on_plane_ = 0.0;
  std::vector<Plane> planes_;
  std::vector<Cell> cells_;
};

// A complex's cells over one welded point list (exact coordinates), with the caps they share.
class WeldedCells {
 public:
  // `only`, when given, names the cells to weld (the others hold no triangles and neighbour none).
  explicit WeldedCells(const CellComplex& complex, const std::vector<char>* only = nullptr);
  // The cells sharing a cap with cell c.
  const std::vector<int>& neighbours(std::size_t c) const { return neighbours_[c]; }
  // The triangles of the cells with in_group[c] == group, less the caps two of them share (as
  // indices into the welded points).
  std::vector<std::array<int, 3>> soup(const std::vector<char>& in_group, char group) const;
  // has_needle_at at any of the planes for the meshes the soup glues into, without gluing it.
  bool has_needle_at(const std::vector<std::array<int, 3>>& soup, std::span<const Plane> planes,
                     double length_scale) const;
  // The soup as closed meshes; throws InvalidMesh when it does not glue into closed 2-manifolds.
  std::vector<Mesh> glue(const std::vector<std::array<int, 3>>& soup) const;

 private:
  std::vector<Vec3> points_;
  std::vector<std::vector<std::array<int, 3>>> triangles_;  // per cell
  // For each cell's triangle, the cell holding the same triangle the other way round, or -1.
  std::vector<std::vector<int>> twin_cell_;
  std::vector<std::vector<int>> neighbours_;
};

// Squared distance from p to the nearest of the mesh's triangles, when that is at most `limit2`;
// else some value above limit2.
double surface_distance_squared(const Vec3& p, const Mesh& mesh,
                                double limit2 = std::numeric_limits<double>::infinity());
// 0 when p is inside the closed mesh (its winding number about p is 1), else p's distance to its
// surface.
double distance_to_cell(const Vec3& p, const Mesh& mesh);

// For each plane, the sub-part is the connected component of `part` on the `side` (+1 normal side,
// -1 the other) of the plane that holds the anchor: the cut's cell holding it, or else nearest to
// it, among the cells on that side of some plane. The part is cut by every plane into cells, and
// the cells of each side glued back along the caps they share (plane_cut gives both sides of a
// section the same triangles, and later cuts split both copies alike), so the result has the
// cells' surface triangles and no others. Empty when a cut fails, no cell is on `side` of any plane,
// the cells do not glue into closed 2-manifolds (a vertex one cell put in a plane and its
// neighbour beside it), or a needle triangle (has_needle_at, relative to `length_scale`) is left
// where planes cross the surface close together.
std::optional<UnionCut> union_cut(const Mesh& part, std::span<const Plane> planes, int side, const Vec3& anchor,
                                  double length_scale, TaskPool* pool = nullptr);

}  // namespace splitprint::core::partition

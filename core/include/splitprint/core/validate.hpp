#pragma once
// Validation and safe repair of triangle soups read from files.

#include <splitprint/core/mesh.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace splitprint::core {

struct ValidationReport {
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  std::size_t non_finite_vertices = 0;
  std::size_t out_of_range_indices = 0;
  std::size_t degenerate_triangles = 0;   // zero area (relative to the model size) or repeated index
  std::size_t duplicate_triangles = 0;    // same three vertices as another triangle
  std::size_t boundary_edges = 0;         // edges with one incident triangle
  std::size_t non_manifold_edges = 0;     // edges with more than two incident triangles
  std::size_t non_manifold_vertices = 0;  // vertices whose triangle fan is not one disc
  std::size_t inconsistent_edges = 0;     // edges whose two triangles traverse it the same way
  std::size_t components = 0;
  double signed_volume = 0.0;
  BoundingBox bounds;  // of the finite vertices (empty, min above max, when there are none)
  // True when every problem above is absent and the volume is positive. Several components are
  // reported but allowed.
  bool ok() const;
  // One line per problem, each with its count, e.g. "12 boundary edges (the mesh is open)".
  std::vector<std::string> problems() const;
};

ValidationReport validate(const TriangleSoup& soup);

// The sizes the geometry's double precision is made for, in mm, with room to spare both ways: the
// products of lengths that normals, areas and volumes take overflow far above ±1e9 mm (at 1e300 a
// model's volume is infinite and no face overhangs) and underflow to zero far below a longest
// side of 1e-6 mm (1 nm, no print either way).
inline constexpr double kMaxCoordinateMm = 1e9;
inline constexpr double kMinLongestSideMm = 1e-6;

// What keeps a model within `bounds` from those sizes, for the user (e.g. "coordinates reach
// 1e+300 mm, beyond the 1e+09 mm splitprint handles"); empty when nothing does.
std::string extent_problem(const BoundingBox& bounds);

struct RepairLog {
  std::size_t welded_vertices = 0;
  std::size_t dropped_degenerate = 0;
  std::size_t dropped_duplicate = 0;
  std::size_t flipped_triangles = 0;  // made consistent with their neighbours
  std::size_t flipped_components = 0; // turned outward
  std::vector<std::string> lines() const;  // what was changed, for the user
};

// Welds coincident vertices (tolerance relative to the model size), drops degenerate and duplicate
// triangles, makes orientation consistent and outward. Never closes holes: an open mesh stays open
// and validate() still says so.
RepairLog repair(TriangleSoup& soup);

// Reads, validates (optionally repairs), and builds the mesh; throws InvalidMesh naming the file
// and every problem when the result is not a closed, oriented, manifold, positive-volume mesh.
// Vertices at exactly the same position are merged first, whatever the file's indexing: they are
// one point of the solid (two cubes indexed apart but sharing an edge are non-manifold there).
// Vertices no triangle uses are left out of the mesh.
struct LoadOptions {
  bool repair = false;
};
struct LoadedMesh {
  Mesh mesh;
  ValidationReport report;
  RepairLog repairs;
};
LoadedMesh load_mesh(const std::filesystem::path& path, const LoadOptions& options = {});

}  // namespace splitprint::core

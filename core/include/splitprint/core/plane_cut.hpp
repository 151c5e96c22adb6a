#pragma once
// Cutting a closed mesh by a plane into closed, capped parts.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>

#include <cstddef>
#include <functional>
#include <vector>

namespace splitprint::core {

struct CutResult {
  std::vector<Mesh> above;  // connected components on the normal's side, each closed and oriented
  std::vector<Mesh> below;
  // Area of the cap measured in the plane (the section's area); both sides get the same cap
  // surface, facing opposite ways.
  double cap_area = 0.0;
};

// The input must be a closed, consistently oriented 2-manifold. The section is capped by a
// constrained Delaunay triangulation of its loops (holes and islands handled). A plane that misses
// the mesh yields the whole mesh on one side.
// Vertices within 1e-6 of the bounding-box diagonal from the plane count as lying in it; faces
// lying in the plane stay with the side their material is on. Where the material of one side
// touches itself only at a point of the section, that point is duplicated so each part stays a
// 2-manifold. Throws InvalidMesh when the input is not closed and oriented, or intersects itself
// in the plane.
CutResult plane_cut(const Mesh& mesh, const Plane& plane);
// The same with vertices within `on_plane_tolerance` (a length; negative: the default above) counting as lying in the plane.
// Meshes that share faces (the two sides of an earlier cut) are split alike only under one
// tolerance: the default depends on each mesh's bounding box.
CutResult plane_cut(const Mesh& mesh, const Plane& plane, double on_plane_tolerance);
// Calls body(i) for every i in [0, n), independent calls, on whichever threads it has (in order on
// one thread will do), and returns when every call has returned.
using ParallelFor = std::function<void(std::size_t n, const std::function<void(std::size_t)>& body)>;
// The same cut with its independent steps run through `parallel` (capping the section beside
// pairing the whole faces, then the parts above beside those below): the same result, bit for bit,
// and the same error as without it.
CutResult plane_cut(const Mesh& mesh, const Plane& plane, double on_plane_tolerance, const ParallelFor& parallel);

// The section of the mesh by the plane, by the same splitting plane_cut uses: closed polylines (the
// last point joins the first), each running counter-clockwise around the material seen from the
// normal's side (so holes run clockwise). Empty when the plane misses the mesh or only grazes it.
std::vector<std::vector<Vec3>> section_loops(const Mesh& mesh, const Plane& plane);

}  // namespace splitprint::core

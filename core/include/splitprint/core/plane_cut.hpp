#pragma once
// Cutting a closed mesh by a plane into closed, capped parts.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>

#include <vector>

namespace splitprint::core {

struct CutResult {
  std::vector<Mesh> above;  // connected components on the normal's side, each closed and oriented
  std::vector<Mesh> below;
};

// The input must be a closed, consistently oriented 2-manifold. The section is capped by a
// constrained Delaunay triangulation of its loops (holes and islands handled). A plane that misses
// the mesh yields the whole mesh on one side.
CutResult plane_cut(const Mesh& mesh, const Plane& plane);

}  // namespace splitprint::core

#pragma once
// Private to the plane cut: the section of a cut as closed loops, and the cap that fills it.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>

#include <array>
#include <vector>

namespace splitprint::core::detail {

// Chains directed segments (point ids) into closed loops of ids (the last id joins the first).
// Where loops touch at a point, any pairing of the segments there is taken. Throws InvalidMesh
// when the segments do not close up.
std::vector<std::vector<int>> chain_loops(const std::vector<std::array<int, 2>>& segments);

// Triangles over `points` filling the region the loops enclose (odd nesting depth), from a
// constrained Delaunay triangulation in the plane. Counter-clockwise seen from the normal's side
// when the loops run counter-clockwise around the material. Uses only the loops' own points, so the
// cap meets the cut surface without T-junctions. Throws InvalidMesh when loops cross or two distinct
// loop points coincide in the plane (the mesh intersects or touches itself there).
std::vector<std::array<int, 3>> triangulate_section(const std::vector<Vec3>& points,
                                                    const std::vector<std::vector<int>>& loops,
                                                    const Plane& plane);

}  // namespace splitprint::core::detail

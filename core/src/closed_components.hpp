#pragma once
// Private to the plane cut: turns a closed, consistently oriented triangle soup into one OpenMesh
// mesh per edge-connected component, building the halfedge connectivity directly (much cheaper than
// add_face, which re-searches every vertex's fan).

#include <splitprint/core/mesh.hpp>

#include <array>
#include <vector>

namespace splitprint::core::detail {

// `triangles` index into `points`; unused points are dropped. A vertex where one component's faces
// form several separate fans (two caps touching at a point) is given one copy per fan, so every
// result is a 2-manifold. Throws InvalidMesh when an edge is not shared by exactly two triangles
// traversing it in opposite directions (the soup is open, non-manifold or inconsistently oriented).
std::vector<Mesh> closed_components(const std::vector<Vec3>& points,
                                    const std::vector<std::array<int, 3>>& triangles);

}  // namespace splitprint::core::detail

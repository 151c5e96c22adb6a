#pragma once
// Private to the plane cut: turns a closed, consistently oriented triangle soup into one OpenMesh
// mesh per edge-connected component, building the halfedge connectivity directly (much cheaper than
// add_face, which re-searches every vertex's fan).

#include <splitprint/core/mesh.hpp>

#include <array>
#include <span>
#include <vector>

namespace splitprint::core::detail {

// Working arrays, kept between calls so repeated cuts reuse their memory instead of faulting in
// fresh pages every time (the cut is the partition search's inner loop).
struct ComponentScratch {
  struct Outgoing {
    int to;
    int halfedge;
  };
  std::vector<int> unpaired;  // halfedges without a known opposite
  std::vector<int> first_out;
  std::vector<Outgoing> outgoing;
  std::vector<int> opposite;
  std::vector<int> component;
  std::vector<int> first_tri;
  std::vector<int> by_component;
  std::vector<int> local_vertex;
  std::vector<int> om_halfedge;
  std::vector<int> source_point;
  std::vector<int> fan_start;
  std::vector<int> stack;
  std::vector<int> point_vertex;  // per point known to have one fan: its vertex in the component built, or -1
};

// `triangles` index into `points`; unused points are dropped. A vertex where one component's faces
// form several separate fans (two caps touching at a point) is given one copy per fan, so every
// result is a 2-manifold. Throws InvalidMesh when an edge is not shared by exactly two triangles
// traversing it in opposite directions (the soup is open, non-manifold or inconsistently oriented).
std::vector<Mesh> closed_components(const std::vector<Vec3>& points,
                                    const std::vector<std::array<int, 3>>& triangles,
                                    ComponentScratch& scratch);
// The same where the caller knows the opposite of some halfedges (halfedge 3t + k runs from corner k
// to corner k + 1 of triangle t): known_opposite holds it for each halfedge, or -1, and must pair
// them both ways. Only the others are searched for. And where it knows that some points' triangles
// form a single fan in each component (a plane cut's vertices off the plane): one_fan[p] non-zero
// for such a point p (points from one_fan.size() on are not known). Their vertices are then looked up rather than
// found by walking around them; the result is the same.
std::vector<Mesh> closed_components(const std::vector<Vec3>& points,
                                    const std::vector<std::array<int, 3>>& triangles,
                                    ComponentScratch& scratch, const std::vector<int>& known_opposite,
                                    std::span<const signed char> one_fan);

}  // namespace splitprint::core::detail

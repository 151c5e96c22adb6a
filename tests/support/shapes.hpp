#pragma once
// Mesh factories for tests: small closed, outward-oriented solids whose right answers are known.

#include <splitprint/core/mesh.hpp>

#include <string>
#include <vector>

namespace splitprint::test {

// Axis-aligned box [0,sx]×[0,sy]×[0,sz].
core::Mesh box(double sx, double sy, double sz);

// A profile drawn in the xz-plane and extruded along y from 0 to depth. rows[0] is the top row;
// '#' marks a filled cell of size cell×cell. Cells may touch by whole sides only (no diagonal-only
// contact, which would be non-manifold). Example, an L lying on the bed:
//   {"#  ",
//    "###"}
core::Mesh extruded_bitmap(const std::vector<std::string>& rows, double cell, double depth);

// A cone with its apex down at the origin and its flat base at z = height: a downward tip.
core::Mesh downward_cone(double radius, double height, int segments);

}  // namespace splitprint::test

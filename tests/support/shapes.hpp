#pragma once
// Mesh factories for tests: small closed, outward-oriented solids whose right answers are known.

#include <splitprint/core/mesh.hpp>

#include <array>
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

// A convex polygon drawn in the xz-plane (counter-clockwise with x to the right and z up) and
// extruded along y from 0 to depth. Example, a ramp whose right side overhangs by 45°:
//   {{0, 0}, {1, 0}, {2, 1}, {0, 1}}
core::Mesh extruded_convex_profile(const std::vector<std::array<double, 2>>& xz, double depth);

// A slab with a flat top at z = top over the grid [0, nx·cell] × [0, ny·cell] and a bottom that is a
// height field: bottom[j][i] is the height at (i·cell, j·cell) (ny+1 rows of nx+1 values, all below
// top). Zero heights rest on the bed; a dip surrounded by higher points hangs in the air, e.g. a
// downward tip in the ceiling of a vault.
core::Mesh bottom_heightfield_slab(const std::vector<std::vector<double>>& bottom, double cell,
                                   double top);

// The box [0,sx]×[0,sy]×[0,sz] with a closed box-shaped void inside, `wall` thick on every side
// (two components: the outer surface, and the void's surface facing into the void).
core::Mesh hollow_box(double sx, double sy, double sz, double wall);

// A cone standing on its flat base at z = 0 with its apex up at z = height: an upward spike.
core::Mesh upward_cone(double radius, double height, int segments);

// Two cones sharing their base circle (radius, at z = lower_height): apexes at z = 0 (pointing down)
// and z = lower_height + upper_height (pointing up). Flat cones overhang at the lower one's faces.
core::Mesh bicone(double radius, double lower_height, double upper_height, int segments);

// A torus around the z axis: tube centre circle of radius `major` in the plane z = 0, tube radius
// `minor`; n_major × n_minor quads (split into triangles). Vertex (i, j) sits at angles 2πi/n_major
// around the axis and 2πj/n_minor around the tube (j = 0 on the outer equator), so with both counts
// divisible by 4 there are vertices exactly at the top, bottom, inner and outer extremes.
core::Mesh torus(double major, double minor, int n_major, int n_minor);

// The union of unit cubes at the given integer cells, scaled by `cell`. Cells may touch by whole
// faces only (no edge- or corner-only contact, which would be non-manifold).
core::Mesh voxel_solid(const std::vector<std::array<int, 3>>& cells, double cell);

// Three orthogonal square bars, `length` long and length/5 thick, crossing at their centres: whichever
// way it lies, bars overhang, so it needs cutting (like examples/jack.obj).
core::Mesh jack(double length);

// The mesh type keeps no status flags; a test that deletes elements requests them on its mesh first.
void request_status_flags(core::Mesh& mesh);

}  // namespace splitprint::test

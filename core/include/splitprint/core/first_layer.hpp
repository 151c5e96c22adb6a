#pragma once
// Whether a part in its print pose gives a slicer a first layer to extrude. A part resting on a
// point, an edge or a sliver meets the printability conditions, yet PrusaSlicer drops its thin
// first island and prints the next layers in the air.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>

#include <optional>
#include <vector>

namespace splitprint::core {

struct FirstLayerRule {
  // Every island of the first layer's section at least this thick, in mm, measured as
  // 2·area ÷ perimeter (a strip's width, a disc's radius). 0: no rule.
  double min_thickness = 0.0;
  double probe_height = 0.1;  // where the first layer's section is taken: its middle
  double max_trim = 2.0;      // how much of the base may be cut away to reach such a section
  double step = 0.02;         // the trims tried: 0, step, 2·step, …
  bool active() const { return min_thickness > 0.0; }
};

struct SectionIsland {
  double area = 0.0;
  double perimeter = 0.0;
  double thickness() const { return perimeter > 0.0 ? 2.0 * area / perimeter : 0.0; }
};

// The outer loops of the section of `mesh` by `plane`. Holes are left out, which overrates a
// ring's thickness a little.
std::vector<SectionIsland> section_islands(const Mesh& mesh, const Plane& plane);

// Whether the section of a posed mesh (build direction +z) at height z has islands, each at least
// `min_thickness` thick.
bool thick_section(const Mesh& posed, double z, double min_thickness);

// The least trim (0, rule.step, … up to rule.max_trim) that leaves a thick section at
// trim + rule.probe_height: how much of its base a posed part must lose for a first layer. nullopt
// when none does.
std::optional<double> first_layer_trim(const Mesh& posed, const FirstLayerRule& rule);

}  // namespace splitprint::core

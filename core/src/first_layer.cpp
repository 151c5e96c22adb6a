#include <splitprint/core/first_layer.hpp>

#include <splitprint/core/plane_cut.hpp>

#include <algorithm>
#include <cmath>

namespace splitprint::core {

std::vector<SectionIsland> section_islands(const Mesh& mesh, const Plane& plane) {
  std::vector<SectionIsland> islands;
  for (const auto& loop : section_loops(mesh, plane)) {
    SectionIsland island;
    Vec3 doubled_area = Vec3::Zero();
    for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
      doubled_area += loop[j].cross(loop[i]);
      island.perimeter += (loop[i] - loop[j]).norm();
    }
    island.area = 0.5 * plane.normal.dot(doubled_area);
    if (island.area > 0.0) islands.push_back(island);  // holes run clockwise
  }
  return islands;
}

bool thick_section(const Mesh& posed, double z, double min_thickness) {
  const std::vector<SectionIsland> islands = section_islands(posed, Plane{Vec3::UnitZ(), z});
  return !islands.empty() && std::all_of(islands.begin(), islands.end(), [&](const SectionIsland& island) {
           return island.thickness() >= min_thickness;
         });
}

std::optional<double> first_layer_trim(const Mesh& posed, const FirstLayerRule& rule) {
  const int steps = static_cast<int>(std::floor(rule.max_trim / rule.step + 1e-9));
  for (int k = 0; k <= steps; ++k) {
    if (thick_section(posed, k * rule.step + rule.probe_height, rule.min_thickness)) return k * rule.step;
  }
  return std::nullopt;
}

}  // namespace splitprint::core

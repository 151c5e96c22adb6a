#pragma once
// Checks shared by the plane-cut tests (test_plane_cut.cpp, test_plane_cut_properties.cpp).

#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <numeric>
#include <vector>

namespace splitprint::test {

inline double total_volume(const std::vector<core::Mesh>& parts) {
  return std::accumulate(parts.begin(), parts.end(), 0.0,
                         [](double sum, const core::Mesh& m) { return sum + core::signed_volume(m); });
}

// Halfedge structure of a closed 2-manifold: no boundary, triangles, opposite halfedges running
// the other way, and every vertex's faces one fan. Then the independent soup validator agrees
// (no degenerate, duplicate, open, non-manifold or inconsistent triangles, positive volume, one
// component).
inline void expect_closed_part(const core::Mesh& part) {
  ASSERT_GT(part.n_faces(), 0u);
  for (auto h : part.halfedges()) {
    ASSERT_FALSE(part.is_boundary(h));
    ASSERT_EQ(part.next_halfedge_handle(part.next_halfedge_handle(part.next_halfedge_handle(h))), h);
    ASSERT_EQ(part.to_vertex_handle(h), part.from_vertex_handle(part.next_halfedge_handle(h)));
    ASSERT_EQ(part.from_vertex_handle(part.opposite_halfedge_handle(h)), part.to_vertex_handle(h));
    ASSERT_EQ(part.prev_halfedge_handle(part.next_halfedge_handle(h)), h);
  }
  std::vector<int> outgoing(part.n_vertices(), 0);
  for (auto h : part.halfedges()) ++outgoing[part.from_vertex_handle(h).idx()];
  for (auto v : part.vertices()) {
    int fan = 0;
    for (auto h : part.voh_range(v)) {
      (void)h;
      ++fan;
    }
    ASSERT_EQ(fan, outgoing[v.idx()]) << "vertex " << v.idx() << " has several fans";
  }
  const core::ValidationReport report = core::validate(core::soup_from_mesh(part));
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.problems());
  EXPECT_EQ(report.components, 1u);
}

// Signed area of the section polylines (holes count negative), measured in the plane.
inline double section_area(const core::Mesh& mesh, const core::Plane& p) {
  double area = 0.0;
  for (const auto& loop : core::section_loops(mesh, p)) {
    core::Vec3 twice_area = core::Vec3::Zero();
    for (std::size_t i = 0; i < loop.size(); ++i) twice_area += loop[i].cross(loop[(i + 1) % loop.size()]);
    area += 0.5 * twice_area.dot(p.normal);
  }
  return area;
}

// The checks every cut must pass: closed parts, volume conserved and cap area equal to the section's
// area, to `tolerance` relative. Returns the result for case-specific checks.
inline core::CutResult checked_cut(const core::Mesh& mesh, const core::Plane& p, double tolerance = 1e-9) {
  core::CutResult cut = core::plane_cut(mesh, p);
  for (const core::Mesh& m : cut.above) expect_closed_part(m);
  for (const core::Mesh& m : cut.below) expect_closed_part(m);
  const double volume = core::signed_volume(mesh);
  EXPECT_NEAR(total_volume(cut.above) + total_volume(cut.below), volume, tolerance * volume);
  EXPECT_NEAR(cut.cap_area, section_area(mesh, p), tolerance * cut.cap_area + 1e-12 * volume);
  return cut;
}

}  // namespace splitprint::test

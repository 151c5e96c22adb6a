// Plane cut on small solids whose answers are known: exact volumes, part counts and cap areas, and
// the degenerate placements (planes through vertices, along edges, containing faces, grazing,
// missing) that a cut must survive.

#include "../../core/src/closed_components.hpp"
#include "../../core/src/deferred_cut.hpp"
#include "same_mesh.hpp"
#include "shapes.hpp"
#include "test_plane_cut_checks.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

namespace splitprint {
namespace {

using core::CutResult;
using core::Mesh;
using core::Plane;
using core::Vec3;
using test::checked_cut;

Plane plane(double nx, double ny, double nz, double d) {
  return Plane::from_normal_offset(Vec3(nx, ny, nz), d);
}

TEST(PlaneCut, BoxAcrossTheMiddle) {
  const Mesh b = test::box(2, 3, 4);
  const CutResult cut = checked_cut(b, plane(0, 0, 1, 1));
  ASSERT_EQ(cut.above.size(), 1u);
  ASSERT_EQ(cut.below.size(), 1u);
  EXPECT_NEAR(core::signed_volume(cut.above[0]), 18.0, 1e-12);
  EXPECT_NEAR(core::signed_volume(cut.below[0]), 6.0, 1e-12);
  EXPECT_NEAR(cut.cap_area, 6.0, 1e-12);
  const auto top = core::bounding_box(cut.above[0]);
  EXPECT_NEAR(top.min.z(), 1.0, 1e-12);
  EXPECT_NEAR(top.max.z(), 4.0, 1e-12);
}

TEST(PlaneCut, ObliquePlaneCutsEveryWay) {
  const Mesh b = test::box(1, 1, 1);
  const CutResult cut = checked_cut(b, plane(0.3, -0.5, 0.8, 0.2));
  EXPECT_EQ(cut.above.size(), 1u);
  EXPECT_EQ(cut.below.size(), 1u);
  EXPECT_GT(cut.cap_area, 0.0);
}

TEST(PlaneCut, DiagonalPlaneAlongEdges) {
  // x = y contains two vertical box edges and the bottom and top faces' diagonals.
  const Mesh b = test::box(2, 2, 2);
  const CutResult cut = checked_cut(b, plane(1, -1, 0, 0));
  ASSERT_EQ(cut.above.size(), 1u);
  ASSERT_EQ(cut.below.size(), 1u);
  EXPECT_NEAR(core::signed_volume(cut.above[0]), 4.0, 1e-12);
  EXPECT_NEAR(core::signed_volume(cut.below[0]), 4.0, 1e-12);
  EXPECT_NEAR(cut.cap_area, 4.0 * std::sqrt(2.0), 1e-12);
}

TEST(PlaneCut, PlaneThroughThreeVertices) {
  // x + y + z = 2 passes exactly through three corners of the 2-cube: a corner tetrahedron below.
  const Mesh b = test::box(2, 2, 2);
  const CutResult cut = checked_cut(b, plane(1, 1, 1, 2));
  ASSERT_EQ(cut.above.size(), 1u);
  ASSERT_EQ(cut.below.size(), 1u);
  EXPECT_NEAR(core::signed_volume(cut.below[0]), 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(cut.cap_area, 2.0 * std::sqrt(3.0), 1e-12);
}

TEST(PlaneCut, PlaneContainingFacesKeepsThemWithTheirMaterial) {
  const Mesh b = test::box(1, 2, 3);
  for (double d : {0.0, 3.0}) {
    const CutResult cut = checked_cut(b, plane(0, 0, 1, d));
    EXPECT_EQ(cut.above.size(), d == 0.0 ? 1u : 0u);
    EXPECT_EQ(cut.below.size(), d == 0.0 ? 0u : 1u);
    EXPECT_EQ(cut.cap_area, 0.0);
    const Mesh& whole = d == 0.0 ? cut.above[0] : cut.below[0];
    EXPECT_EQ(whole.n_faces(), b.n_faces());
  }
}

TEST(PlaneCut, StepFaceInThePlane) {
  // An L: the plane z = 1 contains the top of the long bar beside the upright cell.
  const Mesh l = test::extruded_bitmap({"#  ", "###"}, 1.0, 1.0);
  const CutResult cut = checked_cut(l, plane(0, 0, 1, 1));
  ASSERT_EQ(cut.above.size(), 1u);
  ASSERT_EQ(cut.below.size(), 1u);
  EXPECT_NEAR(core::signed_volume(cut.above[0]), 1.0, 1e-12);
  EXPECT_NEAR(core::signed_volume(cut.below[0]), 3.0, 1e-12);
  EXPECT_NEAR(cut.cap_area, 1.0, 1e-12);
  // Seen upside down the same plane has the step's faces on the other side.
  const CutResult flipped = checked_cut(l, plane(0, 0, -1, -1));
  ASSERT_EQ(flipped.below.size(), 1u);
  EXPECT_NEAR(core::signed_volume(flipped.below[0]), 1.0, 1e-12);
}

TEST(PlaneCut, GrazingPlanesLeaveTheMeshWhole) {
  const Mesh b = test::box(1, 1, 1);
  const double volume = core::signed_volume(b);
  // Touching the corner at the origin only, then the edge along z only, from below and above.
  for (const Plane& p : {plane(1, 1, 1, 0), plane(1, 1, 0, 0), plane(-1, -1, -1, 0), plane(-1, -1, 0, 0)}) {
    const CutResult cut = checked_cut(b, p);
    const bool above = p.normal.x() > 0;
    ASSERT_EQ(cut.above.size(), above ? 1u : 0u);
    ASSERT_EQ(cut.below.size(), above ? 0u : 1u);
    EXPECT_NEAR(core::signed_volume(above ? cut.above[0] : cut.below[0]), volume, 1e-12);
    EXPECT_EQ(cut.cap_area, 0.0);
    EXPECT_TRUE(core::section_loops(b, p).empty());
  }
}

TEST(PlaneCut, GrazingTorusAlongACircle) {
  // The plane z = minor touches the torus along its whole top circle of vertices.
  const Mesh t = test::torus(3.0, 1.0, 32, 16);
  const CutResult cut = checked_cut(t, plane(0, 0, 1, 1.0));
  EXPECT_TRUE(cut.above.empty());
  ASSERT_EQ(cut.below.size(), 1u);
  EXPECT_EQ(cut.below[0].n_faces(), t.n_faces());
}

TEST(PlaneCut, MissingPlanesKeepEveryComponent) {
  // A ring with a separate block in its hole: two components.
  const Mesh m = test::extruded_bitmap({"#####", "#   #", "# # #", "#   #", "#####"}, 1.0, 2.0);
  const CutResult high = checked_cut(m, plane(0, 0, 1, 10));
  EXPECT_TRUE(high.above.empty());
  EXPECT_EQ(high.below.size(), 2u);
  const CutResult low = checked_cut(m, plane(0, 0, 1, -10));
  EXPECT_EQ(low.above.size(), 2u);
  EXPECT_TRUE(low.below.empty());
}

TEST(PlaneCut, RingAcrossItsHole) {
  const Mesh ring = test::extruded_bitmap({"###", "# #", "###"}, 1.0, 1.0);
  // Horizontally through the hole: an arch above, a cup below, a cap of two separate loops.
  const CutResult across = checked_cut(ring, plane(0, 0, 1, 1.5));
  EXPECT_EQ(across.above.size(), 1u);
  EXPECT_EQ(across.below.size(), 1u);
  EXPECT_EQ(core::section_loops(ring, plane(0, 0, 1, 1.5)).size(), 2u);
  EXPECT_NEAR(across.cap_area, 2.0, 1e-12);
  // Across the extrusion: the cap is a square with a square hole.
  const CutResult through = checked_cut(ring, plane(0, 1, 0, 0.5));
  EXPECT_EQ(through.above.size(), 1u);
  EXPECT_EQ(through.below.size(), 1u);
  EXPECT_NEAR(through.cap_area, 8.0, 1e-12);
  EXPECT_NEAR(core::signed_volume(through.above[0]), 4.0, 1e-12);
}

TEST(PlaneCut, SectionLoopsRunAroundTheMaterial) {
  const Mesh ring = test::extruded_bitmap({"###", "# #", "###"}, 1.0, 1.0);
  const Plane p = plane(0, 1, 0, 0.5);
  const auto loops = core::section_loops(ring, p);
  ASSERT_EQ(loops.size(), 2u);
  std::vector<double> areas;
  for (const auto& loop : loops) {
    Vec3 twice = Vec3::Zero();
    for (std::size_t i = 0; i < loop.size(); ++i) twice += loop[i].cross(loop[(i + 1) % loop.size()]);
    areas.push_back(0.5 * twice.dot(p.normal));
    for (const Vec3& x : loop) EXPECT_NEAR(p.signed_distance(x), 0.0, 1e-12);
  }
  std::sort(areas.begin(), areas.end());
  EXPECT_NEAR(areas[0], -1.0, 1e-12);  // the hole, clockwise
  EXPECT_NEAR(areas[1], 9.0, 1e-12);   // the outline, counter-clockwise
}

TEST(PlaneCut, TwoProngsAboveOneBaseBelow) {
  const Mesh u = test::extruded_bitmap({"# #", "###"}, 1.0, 1.0);
  const CutResult cut = checked_cut(u, plane(0, 0, 1, 1.5));
  EXPECT_EQ(cut.above.size(), 2u);
  EXPECT_EQ(cut.below.size(), 1u);
  for (const Mesh& prong : cut.above) EXPECT_NEAR(core::signed_volume(prong), 0.5, 1e-12);
}

TEST(PlaneCut, IslandInsideAHole) {
  const Mesh m = test::extruded_bitmap({"#####", "#   #", "# # #", "#   #", "#####"}, 1.0, 2.0);
  const Plane p = plane(0, 1, 0, 0.7);
  const CutResult cut = checked_cut(m, p);
  EXPECT_EQ(cut.above.size(), 2u);
  EXPECT_EQ(cut.below.size(), 2u);
  EXPECT_EQ(core::section_loops(m, p).size(), 3u);
  EXPECT_NEAR(cut.cap_area, 25.0 - 9.0 + 1.0, 1e-12);
}

TEST(PlaneCut, SaddleVertexInThePlane) {
  // The torus stood on its side: z = major - minor touches the top of the hole at a saddle vertex.
  // Below, the material meets itself only at that point; each side must still be a 2-manifold.
  Mesh t = test::torus(3.0, 1.0, 32, 16);
  Eigen::Matrix3d stand_up;
  stand_up << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  core::transform(t, stand_up, Vec3::Zero());
  const CutResult cut = checked_cut(t, plane(0, 0, 1, 2.0));
  EXPECT_EQ(cut.above.size(), 1u);
  ASSERT_EQ(cut.below.size(), 1u);
  int at_saddle = 0;
  for (auto v : cut.below[0].vertices()) at_saddle += (cut.below[0].point(v) - Vec3(0, 0, 2)).norm() < 1e-9;
  EXPECT_EQ(at_saddle, 2) << "one copy of the saddle vertex per fan below";
}

// The i-th of 24 planes at many angles and offsets through test::torus(3.0, 1.0, …).
Plane torus_plane(int i) {
  const double a = 0.37 * i;
  return plane(std::cos(a) * std::sin(1.3 * a), std::sin(a) * std::sin(1.3 * a), std::cos(1.3 * a), -3.5 + 0.3 * i);
}

TEST(PlaneCut, TorusAtManyAngles) {
  const Mesh t = test::torus(3.0, 1.0, 40, 20);
  for (int i = 0; i < 24; ++i) {
    SCOPED_TRACE(i);
    checked_cut(t, torus_plane(i));
  }
}

TEST(PlaneCut, VerticesWithinToleranceCountAsInThePlane) {
  // A cut a hair above the box's middle row of vertices shares them instead of making slivers.
  const Mesh b = test::extruded_bitmap({"#", "#"}, 1.0, 1.0);
  const CutResult cut = checked_cut(b, plane(0, 0, 1, 1.0 + 1e-12));
  ASSERT_EQ(cut.above.size(), 1u);
  ASSERT_EQ(cut.below.size(), 1u);
  EXPECT_EQ(cut.above[0].n_vertices(), 8u);
  EXPECT_EQ(cut.below[0].n_vertices(), 8u);
}

TEST(PlaneCut, OpenMeshIsRejected) {
  Mesh b = test::box(1, 1, 1);
  test::request_status_flags(b);
  b.delete_face(*b.faces_begin(), false);
  b.garbage_collection();
  EXPECT_THROW(core::plane_cut(b, plane(0, 0, 1, 0.5)), core::InvalidMesh);
  // Also where every face goes whole to one side and the mesh's own halfedge pairs are kept: the
  // hole's border has no pair there, and is searched for.
  EXPECT_THROW(core::plane_cut(b, plane(0, 0, 1, 5.0)), core::InvalidMesh);
  EXPECT_THROW(core::plane_cut(b, plane(0, 0, 1, -5.0)), core::InvalidMesh);
}

// Runs the indices on threads of their own, last first, so that a step reading what another
// writes would show.
void on_threads(std::size_t n, const std::function<void(std::size_t)>& body) {
  std::vector<std::thread> threads;
  for (std::size_t i = n; i-- > 0;) threads.emplace_back([&body, i] { body(i); });
  for (std::thread& t : threads) t.join();
}

// Calls check(torus, i, plane, cut) for the torus cut plainly by each of the 24 test planes.
void for_each_torus_cut(const std::function<void(const Mesh&, int, const Plane&, const CutResult&)>& check) {
  const Mesh t = test::torus(3.0, 1.0, 40, 20);
  for (int i = 0; i < 24; ++i) {
    SCOPED_TRACE(i);
    const Plane p = torus_plane(i);
    check(t, i, p, core::plane_cut(t, p));
  }
}

TEST(PlaneCut, StepsSideBySideGiveTheSameCut) {
  for_each_torus_cut([](const Mesh& t, int, const Plane& p, const CutResult& alone) {
    const CutResult side_by_side = core::plane_cut(t, p, -1.0, on_threads);
    test::expect_same_meshes(alone.above, side_by_side.above);
    test::expect_same_meshes(alone.below, side_by_side.below);
    EXPECT_EQ(alone.cap_area, side_by_side.cap_area);
  });
}

TEST(PlaneCut, OneSideBuiltAndTheOtherLaterGiveTheSameCut) {
  for_each_torus_cut([](const Mesh& t, int i, const Plane& p, const CutResult& whole) {
    for (const int built : {+1, -1}) {
      core::detail::UnbuiltSide other;
      const CutResult one = core::detail::plane_cut_building_one_side(t, p, -1.0, on_threads, built, other);
      // Another cut in between: the unbuilt side keeps its own makings.
      (void)core::plane_cut(t, torus_plane(i + 1));
      const std::vector<Mesh> later = other.build();
      test::expect_same_meshes(built > 0 ? one.above : one.below, built > 0 ? whole.above : whole.below);
      EXPECT_TRUE((built > 0 ? one.below : one.above).empty());
      test::expect_same_meshes(later, built > 0 ? whole.below : whole.above);
      EXPECT_EQ(one.cap_area, whole.cap_area);
    }
  });
}

// The soup of `meshes`: their points, those at the same place as one point, and their triangles in
// face order.
struct Soup {
  std::vector<Vec3> points;
  std::vector<std::array<int, 3>> triangles;
};

Soup soup_of(const std::vector<Mesh>& meshes) {
  Soup soup;
  std::map<std::array<double, 3>, int> id_of;
  for (const Mesh& m : meshes) {
    std::vector<int> id(m.n_vertices());
    for (auto v : m.vertices()) {
      const Vec3& p = m.point(v);
      const auto [it, added] = id_of.try_emplace({p.x(), p.y(), p.z()}, static_cast<int>(soup.points.size()));
      if (added) soup.points.push_back(p);
      id[static_cast<std::size_t>(v.idx())] = it->second;
    }
    for (auto f : m.faces()) {
      std::array<int, 3> t{};
      int k = 0;
      for (auto v : m.fv_range(f)) t[static_cast<std::size_t>(k++)] = id[static_cast<std::size_t>(v.idx())];
      soup.triangles.push_back(t);
    }
  }
  return soup;
}

Mesh shifted(Mesh m, const Vec3& by) {
  for (auto v : m.vertices()) m.set_point(v, m.point(v) + by);
  return m;
}

TEST(ClosedComponents, PointsKnownToHaveOneFanGiveTheSameMeshesAsTheWalk) {
  // Three components, two of them boxes touching at a corner: that point is in both, one fan in
  // each, so the per-point vertex table must start afresh for each component. The points known
  // to have one fan are a prefix, so that both kinds meet in one mesh.
  const Soup soup = soup_of({shifted(test::torus(3.0, 1.0, 24, 12), Vec3(-10, 0, 0)), test::box(1, 1, 1),
                             shifted(test::box(1, 1, 1), Vec3(1, 1, 1))});
  ASSERT_EQ(soup.points.size(), 24u * 12u + 8u + 7u);
  core::detail::ComponentScratch scratch;
  const std::vector<Mesh> walked = core::detail::closed_components(soup.points, soup.triangles, scratch);
  ASSERT_EQ(walked.size(), 3u);
  const std::vector<int> unknown(3 * soup.triangles.size(), -1);
  for (const std::size_t known : {soup.points.size(), soup.points.size() - 4, soup.points.size() / 2, std::size_t{0}}) {
    const std::vector<signed char> one_fan(known, 1);
    const std::vector<Mesh> looked_up =
        core::detail::closed_components(soup.points, soup.triangles, scratch, unknown, one_fan);
    test::expect_same_meshes(walked, looked_up);
  }
}

TEST(PlaneCut, StepsSideBySideGiveTheSameError) {
  Mesh b = test::box(1, 1, 1);
  test::request_status_flags(b);
  b.delete_face(*b.faces_begin(), false);
  b.garbage_collection();
  auto message = [&](const core::ParallelFor* parallel) {
    try {
      if (parallel) {
        core::plane_cut(b, plane(0, 0, 1, 0.5), -1.0, *parallel);
      } else {
        core::plane_cut(b, plane(0, 0, 1, 0.5));
      }
    } catch (const core::InvalidMesh& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const core::ParallelFor threads = on_threads;
  EXPECT_NE(message(nullptr), "no error");
  EXPECT_EQ(message(nullptr), message(&threads));
}

}  // namespace
}  // namespace splitprint

#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh.hpp>
#include <splitprint/core/printability.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>

#include "shapes.hpp"

using namespace splitprint;
using core::Vec3;

namespace {

const Vec3 kUp{0, 0, 1};

core::PrintabilityReport check(const core::Mesh& m, const Vec3& d, double theta,
                               const core::PrintabilityTolerance& tol = {}) {
  return core::check_printable(m, core::bed_plane(m, d), theta, tol);
}

std::set<std::array<double, 3>> positions(const core::Mesh& m,
                                          const std::vector<core::Mesh::VertexHandle>& vs) {
  std::set<std::array<double, 3>> out;
  for (auto v : vs) out.insert({m.point(v).x(), m.point(v).y(), m.point(v).z()});
  return out;
}

double area_around(const core::Mesh& m, core::Mesh::VertexHandle v) {
  double a = 0.0;
  for (auto f : m.vf_range(v)) a += core::face_area(m, f);
  return a;
}

// The T of a letter standing on its stem: arms 1×1 sticking out at height 2..3.
core::Mesh t_on_its_stem() { return test::extruded_bitmap({"###", " # ", " # "}, 1.0, 1.0); }

// The paper's Figure 3 convex arch: the ceiling dips to a tip at height 1 from a ring at 2-2.5.
core::Mesh figure3_vault() {
  return test::bottom_heightfield_slab({{0, 0, 0, 0, 0},
                                        {0, 2.5, 2, 2.5, 0},
                                        {0, 2, 1, 2, 0},
                                        {0, 2.5, 2, 2.5, 0},
                                        {0, 0, 0, 0, 0}},
                                       1.0, 3.0);
}

}  // namespace

TEST(BedPlane, LowestPlaneAlongTheDirection) {
  const auto b = test::box(2, 3, 4);
  const auto up = core::bed_plane(b, kUp);
  EXPECT_EQ(up.normal, kUp);
  EXPECT_DOUBLE_EQ(up.offset, 0.0);
  const auto down = core::bed_plane(b, Vec3(0, 0, -5));  // normalised
  EXPECT_EQ(down.normal, Vec3(0, 0, -1));
  EXPECT_DOUBLE_EQ(down.offset, -4.0);
  EXPECT_THROW(core::bed_plane(b, Vec3::Zero()), std::invalid_argument);
  EXPECT_THROW(core::bed_plane(core::Mesh{}, kUp), core::InvalidMesh);
}

TEST(Printability, BoxIsPrintableUprightAndUpsideDown) {
  const auto b = test::box(2, 3, 4);
  for (const Vec3& d : {kUp, Vec3(0, 0, -1), Vec3(1, 0, 0)}) {
    const auto r = check(b, d, 135);
    EXPECT_TRUE(r.printable);
    EXPECT_TRUE(r.overhang_faces.empty());
    EXPECT_TRUE(r.unsupported_vertices.empty());
    EXPECT_TRUE(r.unsupported_edges.empty());
    EXPECT_DOUBLE_EQ(r.overhang_area, 0.0);
    EXPECT_DOUBLE_EQ(r.weighted_violation_area, 0.0);
    EXPECT_NEAR(r.worst_angle_deg, 90.0, 1e-9);  // the walls; the bed face is not judged
  }
}

TEST(Printability, TiltedBoxOverhangsBeyondTheAngleOfItsLowFace) {
  // Resting on an edge, tilted 30°: its two lower faces are at 150° and 120° from d.
  const auto b = test::box(2, 3, 4);
  const Vec3 d(0, std::sin(std::numbers::pi / 6), std::cos(std::numbers::pi / 6));
  const auto r = check(b, d, 135);
  EXPECT_FALSE(r.printable);
  EXPECT_NEAR(r.worst_angle_deg, 150.0, 1e-9);  // the face z = 0, no longer on the bed
  EXPECT_EQ(r.overhang_faces.size(), 2u);
  EXPECT_NEAR(r.overhang_area, 6.0, 1e-9);
  EXPECT_TRUE(check(b, d, 150).printable);
}

TEST(Printability, UprightLIsPrintableAndItsMirrorOverhangIsNot) {
  const auto l = test::extruded_bitmap({"#  ", "#  ", "###"}, 1.0, 2.0);
  EXPECT_TRUE(check(l, kUp, 135).printable);
  EXPECT_TRUE(check(l, kUp, 91).printable);
  const auto gamma = test::extruded_bitmap({"###", "#  ", "#  "}, 1.0, 2.0);
  const auto r = check(gamma, kUp, 135);
  EXPECT_FALSE(r.printable);
  EXPECT_EQ(r.overhang_faces.size(), 4u);  // the underside of the arm, 2 cells × 2 triangles
  EXPECT_NEAR(r.overhang_area, 4.0, 1e-12);
  EXPECT_NEAR(r.worst_angle_deg, 180.0, 1e-9);
}

TEST(Printability, TOnItsStemHasOverhangsAndHangingCorners) {
  const auto t = t_on_its_stem();
  const auto r = check(t, kUp, 135);
  EXPECT_FALSE(r.printable);
  EXPECT_EQ(r.overhang_faces.size(), 4u);
  EXPECT_NEAR(r.overhang_area, 2.0, 1e-12);
  EXPECT_NEAR(r.worst_angle_deg, 180.0, 1e-9);
  // The outer bottom corners of both arms hang; the corners at the stem rest on its walls.
  const std::set<std::array<double, 3>> corners{{0, 0, 2}, {0, 1, 2}, {3, 0, 2}, {3, 1, 2}};
  EXPECT_EQ(positions(t, r.unsupported_vertices), corners);
  ASSERT_EQ(r.unsupported_edges.size(), 2u);  // the arms' outer bottom edges, along y
  for (auto e : r.unsupported_edges) {
    const auto h = t.halfedge_handle(e, 0);
    const Vec3 a = t.point(t.from_vertex_handle(h));
    const Vec3 b = t.point(t.to_vertex_handle(h));
    EXPECT_EQ(a.x(), b.x());
    EXPECT_EQ(a.z(), 2.0);
    EXPECT_EQ(b.z(), 2.0);
  }
  // Even a printer that bridges anything (θ = 180) cannot start the arms in mid-air.
  const auto any_angle = check(t, kUp, 180);
  EXPECT_TRUE(any_angle.overhang_faces.empty());
  EXPECT_FALSE(any_angle.printable);
  // Upside down (the bar on the bed) or lying on its face, it prints.
  EXPECT_TRUE(check(t, Vec3(0, 0, -1), 135).printable);
  EXPECT_TRUE(check(t, Vec3(0, 1, 0), 135).printable);
  EXPECT_TRUE(check(t, Vec3(0, -1, 0), 91).printable);
}

TEST(Printability, ResultsDoNotDependOnTheFrame) {
  const auto t = t_on_its_stem();
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  auto turned = t;
  core::transform(turned, rot, Vec3(5, -3, 11));
  for (const Vec3& d : {kUp, Vec3(0, 0, -1), Vec3(0, 1, 0), Vec3(1, 1, 1).normalized()}) {
    const auto a = check(t, d, 135);
    const auto b = check(turned, rot * d, 135);
    EXPECT_EQ(a.printable, b.printable);
    EXPECT_EQ(a.overhang_faces.size(), b.overhang_faces.size());
    EXPECT_EQ(a.unsupported_vertices.size(), b.unsupported_vertices.size());
    EXPECT_EQ(a.unsupported_edges.size(), b.unsupported_edges.size());
    EXPECT_NEAR(a.overhang_area, b.overhang_area, 1e-9);
    EXPECT_NEAR(a.worst_angle_deg, b.worst_angle_deg, 1e-6);
    EXPECT_NEAR(a.weighted_violation_area, b.weighted_violation_area, 1e-7);
  }
}

TEST(Printability, ConeOnItsTipIsSupportedByTheBedButNotInTheAir) {
  // Each side face rises from the tip to a rim chord at distance cos(π/32) from the axis:
  // about 108.4° from the build direction.
  const auto cone = test::downward_cone(1.0, 3.0, 32);
  const auto standing = check(cone, kUp, 135);
  EXPECT_TRUE(standing.printable);
  const double side_angle = 90.0 + std::atan(std::cos(std::numbers::pi / 32) / 3.0) * 180 / std::numbers::pi;
  EXPECT_NEAR(standing.worst_angle_deg, side_angle, 1e-9);
  EXPECT_FALSE(check(cone, kUp, 100).printable);
  // The same cone above the bed: its tip is a local minimum with material above.
  const auto lifted = core::check_printable(cone, core::Plane{kUp, -1.0}, 135);
  EXPECT_FALSE(lifted.printable);
  EXPECT_TRUE(lifted.overhang_faces.empty());
  ASSERT_EQ(lifted.unsupported_vertices.size(), 1u);
  EXPECT_EQ(cone.point(lifted.unsupported_vertices[0]), Vec3::Zero());
  EXPECT_NEAR(lifted.weighted_violation_area,
              100.0 * area_around(cone, lifted.unsupported_vertices[0]), 1e-9);
}

TEST(Printability, TipInAVaultCeilingIsUnsupportedThoughNoFaceOverhangs) {
  const auto vault = figure3_vault();
  const auto r = check(vault, kUp, 150);
  EXPECT_TRUE(r.overhang_faces.empty());
  // The steepest ceiling faces, between the ring's corners and middles, have normal (±½, ±½, -1).
  EXPECT_NEAR(r.worst_angle_deg, std::acos(-std::sqrt(2.0 / 3.0)) * 180 / std::numbers::pi, 1e-9);
  EXPECT_FALSE(r.printable);
  ASSERT_EQ(r.unsupported_vertices.size(), 1u);
  EXPECT_EQ(vault.point(r.unsupported_vertices[0]), Vec3(2, 2, 1));
  EXPECT_TRUE(r.unsupported_edges.empty());
  EXPECT_NEAR(r.weighted_violation_area, 100.0 * area_around(vault, r.unsupported_vertices[0]),
              1e-9);
  // Upside down the ceiling is a floor of valleys and hills, all printable.
  EXPECT_TRUE(check(vault, Vec3(0, 0, -1), 150).printable);
}

// Whether a vertex without a lower neighbour holds material above it: its faces' area-weighted
// normal points down by more than down_slack of their area. The vault's tip's faces lean 35-48°
// from straight down, so theirs points down by 0.67-0.82 of it.
TEST(Printability, ATipHangsWhenItsFacesPointDownByMoreThanTheSlack) {
  const auto vault = figure3_vault();
  core::PrintabilityTolerance slack;
  slack.down_slack = 0.6;
  EXPECT_EQ(check(vault, kUp, 150, slack).unsupported_vertices.size(), 1u);
  slack.down_slack = 0.9;
  EXPECT_TRUE(check(vault, kUp, 150, slack).unsupported_vertices.empty());
  // Upside down the ring's corners are the bottoms of valleys, their faces' normals pointing up by
  // 0.4-0.5 of their area; a negative slack is a margin that must be cleared (the search keeps one).
  const Vec3 down(0, 0, -1);
  EXPECT_TRUE(check(vault, down, 150).printable);
  slack.down_slack = -0.4;
  EXPECT_TRUE(check(vault, down, 150, slack).unsupported_vertices.empty());
  slack.down_slack = -0.5;
  EXPECT_EQ(positions(vault, check(vault, down, 150, slack).unsupported_vertices),
            (std::set<std::array<double, 3>>{{1, 1, 2.5}, {1, 3, 2.5}, {3, 1, 2.5}, {3, 3, 2.5}}));
}

TEST(Printability, AVertexWithinTheCheckersToleranceAboveItsLowestNeighbourHangs) {
  // The vault's tip at height 1 with one neighbour lowered to just below it.
  auto vault_with_neighbour_at = [](double height) {
    return test::bottom_heightfield_slab({{0, 0, 0, 0, 0},
                                          {0, 2.5, height, 2.5, 0},
                                          {0, 2, 1, 2, 0},
                                          {0, 2.5, 2, 2.5, 0},
                                          {0, 0, 0, 0, 0}},
                                         1.0, 3.0);
  };
  const std::set<std::array<double, 3>> tip{{2, 2, 1}};
  // 70 nm below: the slab's diagonal is √41 mm, so the heights count as equal within
  // 1e-5 · √41 + 1e-5 = 74 nm (verify-partition's tolerance): the tip has no lower neighbour and
  // hangs. Within 1e-5 · √41 = 64 nm alone it passed as supported.
  const auto vault = vault_with_neighbour_at(1.0 - 7e-5);
  EXPECT_EQ(positions(vault, check(vault, kUp, 150).unsupported_vertices), tip);
  // 0.1 µm lower, the neighbour holds the tip up.
  const auto lower = vault_with_neighbour_at(1.0 - 1e-4);
  EXPECT_TRUE(check(lower, kUp, 150).unsupported_vertices.empty());
  // The partitioner's margin against float32 rounding takes 50 nm more before a neighbour holds.
  core::PrintabilityTolerance with_margin;
  with_margin.support_margin = 5e-5;
  EXPECT_EQ(positions(lower, check(lower, kUp, 150, with_margin).unsupported_vertices), tip);
}

TEST(Printability, DomeCeilingRisingToItsCentreIsSupported) {
  const auto dome = test::bottom_heightfield_slab({{0, 0, 0, 0, 0},
                                                   {0, 1.5, 2, 1.5, 0},
                                                   {0, 2, 2.5, 2, 0},
                                                   {0, 1.5, 2, 1.5, 0},
                                                   {0, 0, 0, 0, 0}},
                                                  1.0, 3.0);
  const auto r = check(dome, kUp, 150);  // the steepest ceiling faces are at 144.7°
  EXPECT_TRUE(r.printable);
  EXPECT_TRUE(r.unsupported_vertices.empty());
  EXPECT_FALSE(check(dome, kUp, 140).printable);
}

TEST(Printability, LowestEdgeOfAConvexArchIsUnsupported) {
  // A vault whose ceiling is a V along y with its horizontal bottom edge at height 1.
  const std::vector<double> v_profile{0, 2, 1, 2, 0};
  const auto arch = test::bottom_heightfield_slab({v_profile, v_profile, v_profile}, 1.0, 3.0);
  const auto r = check(arch, kUp, 150);
  EXPECT_TRUE(r.overhang_faces.empty());
  EXPECT_FALSE(r.printable);
  EXPECT_EQ(positions(arch, r.unsupported_vertices),
            (std::set<std::array<double, 3>>{{2, 0, 1}, {2, 1, 1}, {2, 2, 1}}));
  EXPECT_EQ(r.unsupported_edges.size(), 2u);
  // Tilted along y, the edge is no longer horizontal: only its lowest end hangs.
  const auto sloped = test::bottom_heightfield_slab(
      {{0, 2, 1, 2, 0}, {0, 2, 1.2, 2, 0}, {0, 2, 1.4, 2, 0}}, 1.0, 3.0);
  const auto s = check(sloped, kUp, 150);
  EXPECT_TRUE(s.unsupported_edges.empty());
  EXPECT_EQ(positions(sloped, s.unsupported_vertices),
            (std::set<std::array<double, 3>>{{2, 0, 1}}));
}

TEST(Printability, BridgeOfAnArchHangsAboveTheBed) {
  const auto arch = test::extruded_bitmap({"#####", "#   #", "#   #"}, 1.0, 1.0);
  const auto r = check(arch, kUp, 150);
  EXPECT_FALSE(r.printable);
  EXPECT_EQ(r.overhang_faces.size(), 6u);  // the ceiling under the bridge, 3 cells
  EXPECT_NEAR(r.overhang_area, 3.0, 1e-12);
  // Away from the legs, the ceiling's vertices and edges have nothing below them.
  EXPECT_EQ(positions(arch, r.unsupported_vertices),
            (std::set<std::array<double, 3>>{{2, 0, 2}, {2, 1, 2}, {3, 0, 2}, {3, 1, 2}}));
  EXPECT_EQ(r.unsupported_edges.size(), 5u);  // 4 sides of the inner square and its diagonal
  EXPECT_GT(r.weighted_violation_area, 100.0 * 1.0);  // at least the middle ceiling cell
}

TEST(Printability, FortyFiveDegreeOverhangSitsExactlyAtThetaOneThirtyFive) {
  const auto ramp = test::extruded_convex_profile({{0, 0}, {1, 0}, {2, 1}, {0, 1}}, 3.0);
  const auto at = check(ramp, kUp, 135);
  EXPECT_TRUE(at.printable);
  EXPECT_NEAR(at.worst_angle_deg, 135.0, 1e-9);
  EXPECT_TRUE(check(ramp, kUp, 136).printable);
  const auto below = check(ramp, kUp, 134);
  EXPECT_FALSE(below.printable);
  EXPECT_EQ(below.overhang_faces.size(), 2u);
  EXPECT_NEAR(below.overhang_area, std::sqrt(2.0) * 3.0, 1e-12);
  EXPECT_NEAR(below.weighted_violation_area, below.overhang_area, 1e-12);  // no hanging vertex
  EXPECT_TRUE(below.unsupported_vertices.empty());
}

TEST(Printability, PaperToleranceAcceptsATinyOverhangThatStrictRejects) {
  // A 10.15-wide plate with a 45° chamfer 0.15 high at its bottom right, checked at θ = 130.
  const auto small = test::extruded_convex_profile(
      {{0, 0}, {10, 0}, {10.15, 0.15}, {10.15, 10}, {0, 10}}, 0.4);
  const double chamfer_area = 0.15 * std::sqrt(2.0) * 0.4;
  const auto paper = core::PrintabilityTolerance::paper(10.15);
  const auto strict = check(small, kUp, 130);
  EXPECT_FALSE(strict.printable);
  EXPECT_NEAR(strict.overhang_area, chamfer_area, 1e-12);
  const auto lenient = check(small, kUp, 130, paper);
  EXPECT_TRUE(lenient.printable);  // 0.085 < 0.001 · 10.15²
  EXPECT_NEAR(lenient.weighted_violation_area, chamfer_area, 1e-12);
  EXPECT_EQ(lenient.overhang_faces.size(), 2u);

  // A chamfer entirely within 1% of L above the bed is exempt.
  const auto exempt = test::extruded_convex_profile(
      {{0, 0}, {10, 0}, {10.05, 0.05}, {10.05, 10}, {0, 10}}, 0.4);
  EXPECT_FALSE(check(exempt, kUp, 130).printable);
  const auto e = check(exempt, kUp, 130, core::PrintabilityTolerance::paper(10.05));
  EXPECT_TRUE(e.printable);
  EXPECT_TRUE(e.overhang_faces.empty());
  EXPECT_DOUBLE_EQ(e.weighted_violation_area, 0.0);

  // A larger chamfer exceeds the allowance.
  const auto large = test::extruded_convex_profile(
      {{0, 0}, {10, 0}, {10.6, 0.6}, {10.6, 10}, {0, 10}}, 0.4);
  EXPECT_FALSE(check(large, kUp, 130, core::PrintabilityTolerance::paper(10.6)).printable);
}

TEST(Printability, PaperToleranceWeighsHangingVerticesAHundredfold) {
  const auto t = t_on_its_stem();
  const auto r = check(t, kUp, 135, core::PrintabilityTolerance::paper(3.0));
  EXPECT_FALSE(r.printable);
  // Every overhanging face touches a hanging corner, so all of them count 100 times.
  EXPECT_GE(r.weighted_violation_area, 100.0 * r.overhang_area);
  // Scaled up a thousandfold, the same hanging corners are still far beyond the allowance.
  auto big = t;
  core::scale_uniform(big, 1000.0);
  EXPECT_FALSE(check(big, kUp, 135, core::PrintabilityTolerance::paper(3000.0)).printable);
}

TEST(Printability, VerticesBelowTheBedAreUnsupported) {
  const auto b = test::box(1, 1, 1);
  const auto r = core::check_printable(b, core::Plane{kUp, 0.5}, 135);
  EXPECT_FALSE(r.printable);
  EXPECT_EQ(r.unsupported_vertices.size(), 4u);
  // All of them, not only the lowest.
  const auto cone = test::downward_cone(1.0, 3.0, 16);
  EXPECT_EQ(core::check_printable(cone, core::Plane{kUp, 3.5}, 135).unsupported_vertices.size(), 18u);
}

TEST(Printability, DeletedFacesAreNotJudged) {
  // A caller that keeps status flags and deletes a face without collecting the garbage: the stray
  // face below the bed, facing down, would make the box unprintable if it were judged.
  auto b = test::box(1, 1, 1);
  test::request_status_flags(b);
  const auto u = b.add_vertex(Vec3(5, 0, -5));
  const auto v = b.add_vertex(Vec3(6, 0, -5));
  const auto w = b.add_vertex(Vec3(5, 1, -5));
  const auto stray = b.add_face(u, w, v);
  EXPECT_FALSE(core::check_printable(b, core::Plane{kUp, 0.0}, 135).printable);
  b.delete_face(stray, true);
  const auto r = core::check_printable(b, core::Plane{kUp, 0.0}, 135);
  EXPECT_TRUE(r.printable);
  EXPECT_TRUE(r.overhang_faces.empty());
  EXPECT_TRUE(r.unsupported_vertices.empty());
}

TEST(Printability, RejectsMeaninglessAngles) {
  const auto b = test::box(1, 1, 1);
  const auto bed = core::bed_plane(b, kUp);
  EXPECT_THROW(core::check_printable(b, bed, 0.0), std::invalid_argument);
  EXPECT_THROW(core::check_printable(b, bed, 181.0), std::invalid_argument);
  EXPECT_THROW(core::check_printable(b, bed, std::nan("")), std::invalid_argument);
}

namespace {

// A keel: a V profile (its two lower faces lean 31° from vertical) extruded along y, its build
// direction tilted about x so that the keel line rises from the bed.
core::Mesh keel() { return test::extruded_convex_profile({{0, 0}, {3, 5}, {3, 10}, {-3, 10}, {-3, 5}}, 40); }

Vec3 tilted_about_x(double deg) {
  const double a = deg * std::numbers::pi / 180.0;
  return {0.0, -std::sin(a), std::cos(a)};
}

core::PrintabilityTolerance faces_and_vertices_only() {
  core::PrintabilityTolerance t = core::PrintabilityTolerance::strict();
  t.check_ridges = false;
  return t;
}

}  // namespace

TEST(Ridges, AKeelLyingNearlyFlatIsAnUnsupportedRidge) {
  const core::Mesh m = keel();
  const Vec3 d = tilted_about_x(4);  // the keel line leans 86° from vertical
  const auto faces_only = check(m, d, 135, faces_and_vertices_only());
  ASSERT_TRUE(faces_only.printable) << "every face is within 45°, the keel's lowest point is on the bed";
  EXPECT_TRUE(faces_only.unsupported_ridges.empty());
  EXPECT_TRUE(check(m, d, 135, core::PrintabilityTolerance::paper(40)).printable) << "not a paper condition";
  const auto r = check(m, d, 135);
  EXPECT_FALSE(r.printable);
  ASSERT_EQ(r.unsupported_ridges.size(), 1u);
  const auto e = r.unsupported_ridges.front();
  const auto h = m.halfedge_handle(e, 0);
  EXPECT_NEAR(m.point(m.from_vertex_handle(h)).x(), 0.0, 1e-12);  // the keel line x = 0, z = 0
  EXPECT_NEAR(m.point(m.to_vertex_handle(h)).z(), 0.0, 1e-12);
}

TEST(Ridges, AKeelStandingSteeplyIsFine) {
  const core::Mesh m = keel();
  // At θcrit 150° (60° from vertical allowed), tilted 30°: the keel line leans 60°, the end face
  // that now looks down leans 30°.
  const auto r = check(m, tilted_about_x(30), 150);
  EXPECT_TRUE(r.printable);
  EXPECT_TRUE(r.unsupported_ridges.empty());
  // Leaning 79° is within the slack a corner gets (tan 79° = 5.1 ≤ tan 60° + 3.94 = 5.7)...
  EXPECT_TRUE(check(m, tilted_about_x(11), 150).unsupported_ridges.empty());
  // ...leaning 81° (tan 6.3) is not, while every face is still within θcrit.
  const auto flatter = check(m, tilted_about_x(9), 150);
  EXPECT_TRUE(flatter.overhang_faces.empty());
  EXPECT_FALSE(flatter.unsupported_ridges.empty());
  EXPECT_FALSE(flatter.printable);
}

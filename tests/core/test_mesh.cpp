#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "shapes.hpp"

using namespace splitprint;

namespace {
bool closed(const core::Mesh& m) {
  for (auto e : m.edges())
    if (m.is_boundary(e)) return false;
  return true;
}
}  // namespace

TEST(Mesh, BoxVolumeAreaAndBounds) {
  const auto m = test::box(2, 3, 4);
  EXPECT_TRUE(closed(m));
  EXPECT_NEAR(core::signed_volume(m), 24.0, 1e-12);
  EXPECT_NEAR(core::surface_area(m), 2 * (6 + 8 + 12), 1e-12);
  const auto bb = core::bounding_box(m);
  EXPECT_EQ(bb.extent(), core::Vec3(2, 3, 4));
  EXPECT_DOUBLE_EQ(bb.longest_side(), 4.0);
}

TEST(Mesh, ExtrudedBitmapIsClosedWithCellVolume) {
  const auto l = test::extruded_bitmap({"#  ", "###"}, 2.0, 5.0);
  EXPECT_TRUE(closed(l));
  EXPECT_NEAR(core::signed_volume(l), 4 * 4.0 * 5.0, 1e-9);
  const auto arch = test::extruded_bitmap({"#####", "#   #", "#   #"}, 1.0, 1.0);
  EXPECT_TRUE(closed(arch));
  EXPECT_NEAR(core::signed_volume(arch), 9.0, 1e-9);
}

TEST(Mesh, DownwardConeVolumeApproachesTheCircle) {
  const auto c = test::downward_cone(1.0, 3.0, 256);
  EXPECT_TRUE(closed(c));
  EXPECT_NEAR(core::signed_volume(c), std::numbers::pi * 1.0 * 3.0 / 3.0, 1e-3);
  // Side faces point downward: the apex is a tip.
  for (auto f : c.faces()) {
    const auto n = core::face_unit_normal(c, f);
    EXPECT_TRUE(n.z() < 0 || n.z() > 0.999);
  }
}

TEST(Mesh, SoupRoundTripAndBadIndex) {
  const auto m = test::box(1, 1, 1);
  const auto soup = core::soup_from_mesh(m);
  EXPECT_EQ(soup.vertices.size(), 8u);
  EXPECT_EQ(soup.triangles.size(), 12u);
  auto bad = soup;
  bad.triangles[3][1] = 99;
  EXPECT_THROW(core::mesh_from_soup(bad), core::InvalidMesh);
}

TEST(Mesh, SoupLeavesOutDeletedElements) {
  // The mesh type stores no status flags; a caller that requests them and deletes elements without
  // collecting the garbage gets a soup without them.
  auto m = test::box(1, 1, 1);
  test::request_status_flags(m);
  const auto a = m.add_vertex(core::Vec3(5, 0, 0));
  const auto b = m.add_vertex(core::Vec3(6, 0, 0));
  const auto c = m.add_vertex(core::Vec3(5, 1, 0));
  const auto stray = m.add_face(a, b, c);
  m.delete_face(stray, true);
  ASSERT_EQ(m.n_faces(), 13u);  // still stored: no garbage collection
  const auto soup = core::soup_from_mesh(m);
  EXPECT_EQ(soup.vertices.size(), 8u);
  EXPECT_EQ(soup.triangles.size(), 12u);
}

TEST(Mesh, TransformAndScale) {
  auto m = test::box(1, 2, 3);
  core::scale_uniform(m, 2.0);
  EXPECT_NEAR(core::signed_volume(m), 48.0, 1e-12);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(std::numbers::pi / 2, core::Vec3::UnitZ()).toRotationMatrix();
  core::transform(m, r, core::Vec3(10, 0, 0));
  EXPECT_NEAR(core::signed_volume(m), 48.0, 1e-9);
  EXPECT_NEAR(core::bounding_box(m).min.x(), 6.0, 1e-12);
}

TEST(Plane, NormalisesAndMeasures) {
  const auto p = core::Plane::from_normal_offset(core::Vec3(0, 0, 2), 4);
  EXPECT_DOUBLE_EQ(p.offset, 2.0);
  EXPECT_DOUBLE_EQ(p.signed_distance(core::Vec3(1, 1, 5)), 3.0);
  EXPECT_DOUBLE_EQ(p.flipped().signed_distance(core::Vec3(1, 1, 5)), -3.0);
  EXPECT_THROW(core::Plane::from_normal_offset(core::Vec3::Zero(), 1), std::invalid_argument);
  EXPECT_THROW(core::Plane::from_normal_offset(core::Vec3(NAN, 0, 1), 1), std::invalid_argument);
}

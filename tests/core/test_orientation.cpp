#include <splitprint/core/orientation.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <cmath>

#include "../../core/src/resting_regions.hpp"
#include "paths.hpp"
#include "shapes.hpp"

using namespace splitprint;
using core::Vec3;

TEST(Orientation, BoxRestsOnItsLargestFaceFirst) {
  const auto b = test::box(1, 4, 6);  // largest faces: x = 0 and x = 1
  const auto r = core::find_build_direction(b, 135);
  EXPECT_TRUE(r.printable);
  EXPECT_EQ(r.candidates_tried, 1);
  EXPECT_NEAR(std::abs(r.build_direction.x()), 1.0, 1e-12);
  EXPECT_TRUE(r.report.printable);
}

// A caller that turns down the box's largest faces (as one whose printer they do not fit on would)
// gets the first printable direction it accepts: the next largest faces.
TEST(Orientation, GoesOnPastAPrintableDirectionTheCallerTurnsDown) {
  const auto b = test::box(1, 4, 6);
  core::OrientationOptions options;
  int asked = 0;
  options.accept = [&](const Vec3& d) {
    ++asked;
    return std::abs(d.x()) < 0.5;
  };
  const auto r = core::find_build_direction(b, 135, options);
  ASSERT_TRUE(r.printable);
  EXPECT_GE(asked, 2);
  EXPECT_NEAR(std::abs(r.build_direction.y()), 1.0, 1e-12);
  EXPECT_TRUE(core::check_printable(b, core::bed_plane(b, r.build_direction), 135).printable);
  ASSERT_TRUE(r.turned_down);
  EXPECT_NEAR(std::abs(r.turned_down->x()), 1.0, 1e-12);

  options.accept = [](const Vec3&) { return false; };
  EXPECT_FALSE(core::find_build_direction(b, 135, options).printable);
}

TEST(Orientation, TOnItsStemIsTurnedOntoAFace) {
  const auto t = test::extruded_bitmap({"###", " # ", " # "}, 1.0, 1.0);
  const auto r = core::find_build_direction(t, 135);
  ASSERT_TRUE(r.printable);
  const auto again = core::check_printable(t, core::bed_plane(t, r.build_direction), 135);
  EXPECT_TRUE(again.printable);
  EXPECT_NEAR(r.build_direction.norm(), 1.0, 1e-12);
}

TEST(Orientation, HollowBoxHasNoPrintableDirectionAndReportsTheLeastViolating) {
  const auto h = test::hollow_box(10, 10, 10, 2);
  core::OrientationOptions options;
  options.sphere_samples = 200;
  const auto r = core::find_build_direction(h, 120, options);
  EXPECT_FALSE(r.printable);
  EXPECT_FALSE(r.report.printable);
  EXPECT_GE(r.candidates_tried, 200);
  // The faces' inward normals are candidates: none of them does better than the one returned.
  for (const Vec3& d : {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0)}) {
    const auto other = core::check_printable(h, core::bed_plane(h, d), 120);
    EXPECT_LE(r.report.weighted_violation_area, other.weighted_violation_area + 1e-9);
  }
}

TEST(RestingCandidates, ByShareThresholdsOnTheSurfaceAreaToTheBit) {
  // The direction search asks for regions of at least a share of the surface area; measuring both in
  // one pass must give what the threshold on surface_area gives, region for region and bit for bit.
  std::vector<core::Mesh> meshes{test::box(3, 2, 1)};
  for (const auto& path : test::shared_models("paper")) meshes.push_back(core::load_mesh(path).mesh);
  for (const auto& path : test::shared_models("cad")) meshes.push_back(core::load_mesh(path).mesh);
  ASSERT_GT(meshes.size(), 10u);
  for (const core::Mesh& mesh : meshes) {
    for (double share : {0.0, 0.002, 0.05}) {
      const auto by_share = core::resting_candidates_by_share(mesh, share);
      const auto by_area = core::resting_candidates(mesh, share * core::surface_area(mesh));
      ASSERT_EQ(by_share.size(), by_area.size()) << share;
      for (std::size_t i = 0; i < by_share.size(); ++i) {
        EXPECT_EQ(by_share[i].area, by_area[i].area);
        EXPECT_EQ(by_share[i].direction, by_area[i].direction);
      }
    }
  }
}

TEST(FaceMeasures, AreaAndUnitNormalAreMadeOfTheDoubledNormalBitForBit) {
  const core::Mesh mesh = test::box(3, 2, 1);
  for (auto f : mesh.faces()) {
    const Vec3 n = core::doubled_face_normal(mesh, f);
    EXPECT_EQ(core::face_area(mesh, f), 0.5 * n.norm());
    EXPECT_EQ(core::face_unit_normal(mesh, f), Vec3(n / n.norm()));
  }
}

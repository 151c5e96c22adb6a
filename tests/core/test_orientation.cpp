#include <splitprint/core/orientation.hpp>

#include <gtest/gtest.h>

#include <cmath>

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

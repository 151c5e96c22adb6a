#include <splitprint/printer/toolpath.hpp>

#include <splitprint/core/errors.hpp>

#include "paths.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

namespace splitprint::printer {
namespace {

Toolpath parse(const std::string& gcode) {
  std::istringstream in(gcode);
  auto path = parse_toolpath(in, "test.gcode");
  EXPECT_TRUE(path) << path.error().message;
  return path ? *path : Toolpath{};
}

// A closed square perimeter of side `size` with its lower-left corner at (x, y), absolute E.
std::string square(double x, double y, double size, double z, double& e) {
  std::ostringstream out;
  out << "G1 Z" << z << " F600\nG0 X" << x << " Y" << y << "\n";
  const double corners[4][2] = {{x + size, y}, {x + size, y + size}, {x, y + size}, {x, y}};
  for (const auto& c : corners) {
    e += size * 0.05;
    out << "G1 X" << c[0] << " Y" << c[1] << " E" << e << "\n";
  }
  return out.str();
}

TEST(Toolpath, AbsoluteExtrusionRetractionsAndTravel) {
  const auto path = parse(
      "G21\nG90\nM82\nG92 E0\n"
      "G1 Z0.2\n"
      "G0 X10 Y10\n"                   // travel
      "G1 X20 Y10 E1.0 ; extrude\n"    // 10 mm
      "G1 E-1 F2400\n"                 // retract: no move, no extrusion
      "G1 X30 Y10\n"                   // travel
      "G1 E1.0\n"                      // unretract
      "G1 X30 Y20 E2.0\n"              // 10 mm
      "G92 E0\n"
      "G1 X40 Y20 E0.5\n");            // 10 mm after the reset
  ASSERT_EQ(path.layers.size(), 1u);
  EXPECT_EQ(path.layers[0].segments.size(), 3u);
  EXPECT_NEAR(path.extruded_path_length, 30.0, 1e-9);
  EXPECT_NEAR(path.filament_length, 2.5, 1e-9);
  ASSERT_TRUE(path.extruded_extents);
  EXPECT_DOUBLE_EQ(path.extruded_extents->min_x, 10.0);
  EXPECT_DOUBLE_EQ(path.extruded_extents->max_x, 40.0);
}

TEST(Toolpath, RelativeExtrusionAndRelativeMoves) {
  const auto path = parse(
      "M83\nG1 Z0.3\nG0 X5 Y5\n"
      "G1 X15 E0.4\nG1 X25 E0.4\n"  // relative E: both extrude
      "G91\nG1 Y10 E0.4\n"          // relative XY: to (25, 15)
      "G90\nM82\nG92 E0\nG1 X35 E0.1\n");
  ASSERT_EQ(path.layers.size(), 1u);
  ASSERT_EQ(path.layers[0].segments.size(), 4u);
  EXPECT_DOUBLE_EQ(path.layers[0].segments[2].to.y, 15.0);
  EXPECT_NEAR(path.filament_length, 1.3, 1e-9);
}

TEST(Toolpath, LayersAreSortedByHeight) {
  const auto path = parse("G1 Z0.4\nG1 X10 E1\nG1 Z0.2\nG1 X20 E2\nG1 Z0.4\nG1 X30 E3\n");
  ASSERT_EQ(path.layers.size(), 2u);
  EXPECT_DOUBLE_EQ(path.layers[0].z, 0.2);
  EXPECT_EQ(path.layers[1].segments.size(), 2u);
}

TEST(Toolpath, ArcsAreFollowed) {
  // A quarter circle of radius 10 counter-clockwise from (10, 0) to (0, 10) about the origin.
  const auto path = parse("G1 Z0.2\nG0 X10 Y0\nG3 X0 Y10 I-10 J0 E1\nG0 X10 Y0\nG2 X0 Y10 R10 E2\n");
  ASSERT_EQ(path.layers.size(), 1u);
  EXPECT_NEAR(path.extruded_path_length, 2 * 10 * std::numbers::pi / 2, 0.01);
  ASSERT_TRUE(path.extruded_extents);
  EXPECT_NEAR(path.extruded_extents->max_x, 10.0, 1e-9);
  EXPECT_GT(path.extruded_extents->max_y, 9.99);
}

TEST(Toolpath, InchesAreConverted) {
  const auto path = parse("G20\nG1 Z0.01\nG1 X1 E0.1\n");
  EXPECT_NEAR(path.extruded_path_length, 25.4, 1e-9);
}

TEST(Toolpath, MalformedLineNamesItsNumber) {
  std::istringstream in("G1 X10\nG1 X=5\n");
  const auto path = parse_toolpath(in, "bad.gcode");
  ASSERT_FALSE(path);
  EXPECT_EQ(path.error().code, make_error_code(Errc::malformed_gcode));
  EXPECT_NE(path.error().message.find("bad.gcode:2"), std::string::npos) << path.error().message;
}

TEST(Toolpath, MissingFileIsAnError) {
  const auto path = read_toolpath("/nonexistent/file.gcode");
  ASSERT_FALSE(path);
  EXPECT_NE(path.error().message.find("/nonexistent/file.gcode"), std::string::npos);
}

TEST(Overhang, ShiftedWallIsFoundWhereItIs) {
  // Layer 2 moves 1 mm in +x over a 0.2 mm layer: its right wall hangs 1 mm out, atan(1 / 0.2) ≈ 79°.
  double e = 0;
  const auto path = parse(square(10, 10, 10, 0.2, e) + square(11, 10, 10, 0.4, e));
  const auto report = analyse_overhangs(path, {135.0, 0.45, -1.0});
  ASSERT_FALSE(report.support_free());
  // The right wall, plus the ends of the front and back walls beyond the lower corner.
  EXPECT_GT(report.unsupported_length, 10.0);
  EXPECT_LT(report.unsupported_length, 12.0);
  const auto& worst = report.violations.front();
  EXPECT_EQ(worst.layer, 1);
  EXPECT_DOUBLE_EQ(worst.z, 0.4);
  EXPECT_NEAR(worst.from.x, 21.0, 1e-9);
  EXPECT_NEAR(worst.to.x, 21.0, 1e-9);
  EXPECT_NEAR(worst.worst_offset, 1.0, 0.06);
  EXPECT_NEAR(worst.worst_angle_deg, std::atan(1.0 / 0.2) * 180 / std::numbers::pi, 1.0);
  ASSERT_EQ(report.layers.size(), 1u);
  EXPECT_EQ(report.layers[0].layer, 1);
}

TEST(Overhang, SmallShiftWithinThetaCritPasses) {
  // 0.1 mm over 0.2 mm layers is 27° from vertical, inside the 45° that θcrit = 135° allows.
  double e = 0;
  const auto path = parse(square(10, 10, 10, 0.2, e) + square(10.1, 10, 10, 0.4, e) + square(10.2, 10, 10, 0.6, e));
  const auto report = analyse_overhangs(path, {135.0, 0.45, -1.0});
  EXPECT_TRUE(report.support_free()) << report.unsupported_length;
  // 26.6° plus the grid's error (a quarter of the bead width at most).
  EXPECT_GT(report.worst_angle_deg, 20.0);
  EXPECT_LT(report.worst_angle_deg, 45.0);
  // A stricter θcrit of 100° (10° from vertical) rejects the same walls.
  EXPECT_FALSE(analyse_overhangs(path, {100.0, 0.45, 0.0}).support_free());
}

TEST(Overhang, WhatPerimetersEncloseSupportsTheLayerAbove) {
  // A bare 20 mm perimeter, then a line across its middle: sparse infill and bridges over an
  // enclosed area are supported.
  double e = 0;
  std::string gcode = square(0, 0, 20, 0.2, e);
  gcode += "G1 Z0.4\nG0 X0 Y10\nG1 X20 Y10 E" + std::to_string(e + 1) + "\n";
  const auto report = analyse_overhangs(parse(gcode), {135.0, 0.45, -1.0});
  EXPECT_TRUE(report.support_free());
}

TEST(Overhang, LineOutsideTheLowerLayerIsUnsupported) {
  double e = 0;
  std::string gcode = square(0, 0, 20, 0.2, e);
  gcode += "G1 Z0.4\nG0 X0 Y30\nG1 X20 Y30 E" + std::to_string(e + 1) + "\n";
  const auto report = analyse_overhangs(parse(gcode), {135.0, 0.45, -1.0});
  EXPECT_NEAR(report.unsupported_length, 20.0, 1e-6);
  EXPECT_GT(report.violations.front().worst_angle_deg, 85.0);
}

TEST(Overhang, FirstLayerRestsOnTheBed) {
  double e = 0;
  const auto report = analyse_overhangs(parse(square(10, 10, 10, 0.2, e)), {});
  EXPECT_TRUE(report.support_free());
  EXPECT_DOUBLE_EQ(report.extruded_length, 0.0);
}

TEST(Overhang, CancelledByItsProgressCallback) {
  double e = 0;
  const auto path = parse(square(10, 10, 10, 0.2, e) + square(10, 10, 10, 0.4, e));
  EXPECT_THROW(analyse_overhangs(path, {}, [](double, std::string_view) { return false; }), core::Cancelled);
}

TEST(Overhang, HomerWithoutSupportShowsItsOverhangs) {
  const auto path = read_toolpath(test::shared_path("gcode/homer-60mm-nosupport.gcode"));
  ASSERT_TRUE(path) << path.error().message;
  EXPECT_GT(path->layers.size(), 50u);
  EXPECT_NEAR(path->filament_length, 1801.97, 20.0);  // the slicer's own figure
  ASSERT_TRUE(path->extrusion_width);
  EXPECT_DOUBLE_EQ(*path->extrusion_width, 0.45);
  const auto report = analyse_overhangs(*path, {135.0, 0.0, -1.0});
  EXPECT_FALSE(report.support_free());
  EXPECT_GT(report.unsupported_length, 100.0);
  EXPECT_GT(report.violations.front().worst_angle_deg, 60.0);
  // A laxer θcrit finds less.
  const auto lax = analyse_overhangs(*path, {160.0, 0.0, -1.0});
  EXPECT_LT(lax.unsupported_length, report.unsupported_length);
}

}  // namespace
}  // namespace splitprint::printer

#include <splitprint/printer/slicer.hpp>

#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/printability.hpp>

#include "paths.hpp"
#include "shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

namespace splitprint::printer {
namespace {

const std::filesystem::path profiles_dir = std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "profiles";

bool on_path(const std::string& program) { return test::run_command("command -v " + program + " >/dev/null") == 0; }

PrinterProfile mk3s() {
  auto p = load_profile(profiles_dir / "prusa-mk3s.json");
  EXPECT_TRUE(p) << p.error().message;
  return *p;
}

// A 10 mm block whose right face leans out by `overhang_deg` from vertical (a chamfer seen from
// below), placed at (x, y) on the bed.
core::Mesh leaning_block(double overhang_deg, double x, double y) {
  const double h = 10, top = 10 + h * std::tan(overhang_deg * std::numbers::pi / 180.0), depth = 10;
  const double profile[4][2] = {{0, 0}, {10, 0}, {top, h}, {0, h}};  // counter-clockwise in (x, z)
  core::TriangleSoup soup;
  for (double side : {0.0, depth})
    for (const auto& p : profile) soup.vertices.push_back({x + p[0], y + side, p[1]});
  soup.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}};
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    soup.triangles.push_back({i, 4 + i, 4 + j});
    soup.triangles.push_back({i, 4 + j, j});
  }
  return core::mesh_from_soup(soup);
}

std::filesystem::path write_mesh(const test::TempDir& dir, const std::string& name, const core::Mesh& mesh) {
  const auto path = dir.path() / name;
  core::write_stl_binary(path, mesh);
  return path;
}

core::Mesh moved(core::Mesh mesh, double x, double y) {
  core::transform(mesh, Eigen::Matrix3d::Identity(), {x, y, 0});
  return mesh;
}

class Slicer : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!on_path("prusa-slicer")) GTEST_SKIP() << "prusa-slicer is not installed (scripts/install-deps.sh installs it)";
  }
  test::TempDir dir;
};

TEST(SlicerArguments, ComeFromTheProfile) {
  const PrinterProfile p = mk3s();
  const SliceRequest r{{"a.stl", "b.stl"}, "out.gcode", false, std::chrono::seconds(5), {}};
  const auto args = slicer_arguments(p, r, "tmp.gcode");
  auto after = [&](const std::string& flag) {
    const auto it = std::find(args.begin(), args.end(), flag);
    return it == args.end() || it + 1 == args.end() ? std::string("(absent)") : *(it + 1);
  };
  EXPECT_EQ(args.front(), "prusa-slicer");
  EXPECT_EQ(after("--bed-shape"), "0x0,250x0,250x210,0x210");
  EXPECT_EQ(after("--temperature"), "215");
  EXPECT_EQ(after("--start-gcode"), p.start_gcode);
  EXPECT_EQ(after("--output"), "tmp.gcode");
  EXPECT_NE(std::find(args.begin(), args.end(), "--no-support-material"), args.end());
  EXPECT_EQ(args.back(), "b.stl");

  auto ender = load_profile(profiles_dir / "ender3-v2.json");
  ASSERT_TRUE(ender);
  const auto cura = slicer_arguments(*ender, SliceRequest{{"a.stl"}, "o.gcode", true, {}, {}}, "tmp.gcode");
  EXPECT_EQ(cura.front(), "CuraEngine");
  EXPECT_NE(std::find(cura.begin(), cura.end(), "support_enable=true"), cura.end());
  EXPECT_NE(std::find(cura.begin(), cura.end(), "machine_width=220"), cura.end());
}

TEST(SlicerTime, ParsesPrusaSlicerEstimates) {
  EXPECT_EQ(parse_prusaslicer_time("; estimated printing time (normal mode) = 33m 3s"), 33 * 60 + 3);
  EXPECT_EQ(parse_prusaslicer_time("; estimated printing time (normal mode) = 1d 2h 0m 5s"), 86400 + 7200 + 5);
  EXPECT_FALSE(parse_prusaslicer_time("; estimated printing time (silent mode) = 34m 14s"));
  EXPECT_FALSE(parse_prusaslicer_time("; estimated printing time (normal mode) = soon"));
}

TEST(BedCheck, ExtrusionOutsideTheBedIsNamed) {
  Toolpath path;
  path.extruded_extents = Extents{-3, 10, 0.2, 100, 100, 5};
  const auto error = check_inside_bed(path, mk3s(), "plate-0.gcode");
  ASSERT_TRUE(error);
  EXPECT_EQ(error->code, make_error_code(SlicerErrc::outside_bed));
  EXPECT_NE(error->message.find("plate-0.gcode"), std::string::npos);
  path.extruded_extents = Extents{3, 10, 0.2, 100, 100, 5};
  EXPECT_FALSE(check_inside_bed(path, mk3s(), "plate-0.gcode"));
}

TEST_F(Slicer, PrintableBlockSlicesSupportFree) {
  const core::Mesh block = leaning_block(40, 100, 80);
  // It passes the mesh-level check at θcrit = 135°...
  ASSERT_TRUE(core::check_printable(block, core::bed_plane(block, {0, 0, 1}), 135.0).printable);
  SliceRequest r{{write_mesh(dir, "block.stl", block)}, dir.path() / "block.gcode", false, std::chrono::minutes(2), {}};
  const auto result = slice(mk3s(), r);
  ASSERT_TRUE(result) << result.error().message;
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "block.gcode"));
  ASSERT_TRUE(result->print_time_s);
  EXPECT_GT(*result->print_time_s, 60.0);
  EXPECT_GT(result->filament_mm, 50.0);
  // ...the slicer kept it where it was placed...
  const Extents& e = *result->toolpath.extruded_extents;
  EXPECT_NEAR(e.min_x, 100.0, 1.0);
  EXPECT_NEAR(e.min_y, 80.0, 1.0);
  // ...and its toolpath has no overhang beyond θcrit.
  const auto report = analyse_overhangs(result->toolpath, {135.0, 0.0, -1.0});
  EXPECT_TRUE(report.support_free()) << report.unsupported_length << " mm unsupported";
}

TEST_F(Slicer, SteepOverhangShowsInTheToolpath) {
  const core::Mesh block = leaning_block(70, 100, 80);
  const auto result =
      slice(mk3s(), {{write_mesh(dir, "steep.stl", block)}, dir.path() / "steep.gcode", false, std::chrono::minutes(2), {}});
  ASSERT_TRUE(result) << result.error().message;
  const auto report = analyse_overhangs(result->toolpath, {135.0, 0.0, -1.0});
  EXPECT_FALSE(report.support_free());
  EXPECT_GT(report.unsupported_length, 50.0);
}

TEST_F(Slicer, PlateOfSeveralPartsKeepsTheirPlaces) {
  const auto a = write_mesh(dir, "a.stl", moved(test::box(20, 20, 5), 10, 10));
  const auto b = write_mesh(dir, "b.stl", moved(test::box(20, 20, 8), 200, 150));
  const auto result = slice(mk3s(), {{a, b}, dir.path() / "plate.gcode", false, std::chrono::minutes(2), {}});
  ASSERT_TRUE(result) << result.error().message;
  const Extents& e = *result->toolpath.extruded_extents;
  EXPECT_NEAR(e.min_x, 10.0, 1.0);
  EXPECT_NEAR(e.max_x, 220.0, 1.0);
  EXPECT_NEAR(e.max_z, 8.0, 0.3);
}

TEST_F(Slicer, SupportsCostFilament) {
  // A T: a 40 mm top bar on a 10 mm stem, 15 mm of flat overhang on each side.
  const core::Mesh t = moved(test::extruded_bitmap({"####", " ## ", " ## "}, 10, 10), 80, 80);
  const auto mesh = write_mesh(dir, "t.stl", t);
  const auto without = slice(mk3s(), {{mesh}, dir.path() / "t0.gcode", false, std::chrono::minutes(2), {}});
  const auto with = slice(mk3s(), {{mesh}, dir.path() / "t1.gcode", true, std::chrono::minutes(2), {}});
  ASSERT_TRUE(without) << without.error().message;
  ASSERT_TRUE(with) << with.error().message;
  EXPECT_GT(with->filament_mm, without->filament_mm * 1.05);
}

TEST_F(Slicer, EmptyModelIsAnError) {
  const auto empty = dir.path() / "empty.stl";
  std::ofstream(empty) << "solid empty\nendsolid empty\n";
  const auto result = slice(mk3s(), {{empty}, dir.path() / "empty.gcode", false, std::chrono::minutes(1), {}});
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, make_error_code(SlicerErrc::failed));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "empty.gcode"));
}

TEST_F(Slicer, ModelLargerThanTheBedIsAnError) {
  const auto big = write_mesh(dir, "big.stl", test::box(300, 20, 10));
  const auto result = slice(mk3s(), {{big}, dir.path() / "big.gcode", false, std::chrono::minutes(1), {}});
  ASSERT_FALSE(result);
  // PrusaSlicer keeps our placement (--dont-arrange) and slices past the bed's edge; our own
  // bed check refuses the result.
  EXPECT_EQ(result.error().code, make_error_code(SlicerErrc::outside_bed));
  EXPECT_NE(result.error().message.find("big.gcode"), std::string::npos) << result.error().message;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "big.gcode"));
}

TEST_F(Slicer, MissingModelFileIsAnError) {
  const auto result = slice(mk3s(), {{dir.path() / "absent.stl"}, dir.path() / "x.gcode", false, std::chrono::minutes(1), {}});
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, make_error_code(SlicerErrc::bad_request));
}

TEST(SlicerProcess, MissingBinaryIsAnError) {
  test::TempDir dir;
  const auto model = write_mesh(dir, "box.stl", test::box(10, 10, 10));
  const auto result = slice(mk3s(), {{model}, dir.path() / "x.gcode", false, std::chrono::seconds(5), "/nonexistent/prusa-slicer"});
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, make_error_code(SlicerErrc::not_found));
  EXPECT_NE(result.error().message.find("/nonexistent/prusa-slicer"), std::string::npos);
}

TEST(SlicerProcess, HangingSlicerIsKilledAtTheTimeout) {
  test::TempDir dir;
  const auto model = write_mesh(dir, "box.stl", test::box(10, 10, 10));
  const auto script = dir.path() / "hang.sh";
  std::ofstream(script) << "#!/bin/sh\nexec sleep 30\n";
  std::filesystem::permissions(script, std::filesystem::perms::owner_all);
  const auto start = std::chrono::steady_clock::now();
  const auto result = slice(mk3s(), {{model}, dir.path() / "x.gcode", false, std::chrono::milliseconds(300), script});
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, make_error_code(SlicerErrc::timed_out));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
}

TEST(SlicerProcess, SlicerThatWritesNothingIsAnError) {
  test::TempDir dir;
  const auto model = write_mesh(dir, "box.stl", test::box(10, 10, 10));
  const auto script = dir.path() / "quiet.sh";
  std::ofstream(script) << "#!/bin/sh\necho 'all good' >&2\nexit 0\n";
  std::filesystem::permissions(script, std::filesystem::perms::owner_all);
  const auto result = slice(mk3s(), {{model}, dir.path() / "x.gcode", false, std::chrono::seconds(10), script});
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, make_error_code(SlicerErrc::no_output));
  EXPECT_NE(result.error().message.find("all good"), std::string::npos) << result.error().message;
}

TEST(CuraEngine, SlicesInsideTheBedAndItsOutputIsChecked) {
  if (!on_path("CuraEngine")) GTEST_SKIP() << "CuraEngine is not installed";
  auto ender = load_profile(profiles_dir / "ender3-v2.json");
  ASSERT_TRUE(ender) << ender.error().message;
  test::TempDir dir;
  const auto model = write_mesh(dir, "box.stl", moved(test::box(20, 20, 5), 100, 60));
  const auto result = slice(*ender, {{model}, dir.path() / "box.gcode", false, std::chrono::minutes(2), {}});
  ASSERT_TRUE(result) << result.error().message;
  const Extents& e = *result->toolpath.extruded_extents;
  EXPECT_NEAR(e.min_x, 100.0, 1.0);
  EXPECT_NEAR(e.min_y, 60.0, 1.0);
  EXPECT_GT(result->filament_mm, 10.0);
  ASSERT_TRUE(result->print_time_s);
  EXPECT_GT(*result->print_time_s, 10.0);
  // CuraEngine exits 0 on an empty model; the empty G-code is caught.
  const auto empty = dir.path() / "empty.stl";
  std::ofstream(empty) << "solid empty\nendsolid empty\n";
  const auto bad = slice(*ender, {{empty}, dir.path() / "empty.gcode", false, std::chrono::minutes(1), {}});
  ASSERT_FALSE(bad);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "empty.gcode"));
}

}  // namespace
}  // namespace splitprint::printer

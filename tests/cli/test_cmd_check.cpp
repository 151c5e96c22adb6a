// `splitprint check`, run as a user would: exit codes, text and JSON output, bad files.

#include <splitprint/core/mesh_io.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

#include "paths.hpp"
#include "shapes.hpp"

using namespace splitprint;

namespace {

constexpr int kNotPrintable = 4;

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Runs `splitprint check ARGS`; stdout only (stderr dropped) when json is wanted.
int check(const std::string& args, std::string* output, bool stdout_only = false) {
  const std::string command = quoted(test::cli_path()) + " check " + args;
  return test::run_command(stdout_only ? "{ " + command + " 2>/dev/null; }" : command, output);
}

class CheckCommand : public ::testing::Test {
 protected:
  std::filesystem::path write(const std::string& name, const core::Mesh& mesh) {
    const auto path = dir_.path() / name;
    core::write_stl_binary(path, mesh);
    return path;
  }
  test::TempDir dir_;
};

}  // namespace

TEST_F(CheckCommand, PrintableBoxExitsZero) {
  const auto box = write("box.stl", test::box(10, 20, 30));
  std::string out;
  EXPECT_EQ(check(quoted(box) + " --theta 135", &out), 0) << out;
  EXPECT_NE(out.find("valid, 8 vertices, 12 triangles"), std::string::npos) << out;
  EXPECT_NE(out.find("PRINTABLE without support"), std::string::npos) << out;
  EXPECT_EQ(out.find("NOT PRINTABLE"), std::string::npos) << out;
}

TEST_F(CheckCommand, TOnItsStemIsNotPrintableUnlessTurned) {
  const auto t = write("t.stl", test::extruded_bitmap({"###", " # ", " # "}, 10.0, 10.0));
  std::string out;
  EXPECT_EQ(check(quoted(t) + " --theta 135", &out), kNotPrintable) << out;
  EXPECT_NE(out.find("NOT PRINTABLE"), std::string::npos) << out;
  EXPECT_NE(out.find("CPA: 4 faces beyond theta_crit"), std::string::npos) << out;
  EXPECT_NE(out.find("SF: 4 unsupported vertices, 2 unsupported edges"), std::string::npos) << out;
  EXPECT_EQ(check(quoted(t) + " --theta 135 --up 0,0,-1", &out), 0) << out;
  EXPECT_EQ(check(quoted(t) + " --theta 135 --orient", &out), 0) << out;
  EXPECT_NE(out.find("printable along"), std::string::npos) << out;
}

TEST_F(CheckCommand, JsonReportsTheNumbersAndTheScale) {
  const auto t = write("t.stl", test::extruded_bitmap({"###", " # ", " # "}, 1.0, 1.0));
  std::string out;
  ASSERT_EQ(check(quoted(t) + " --theta 135 --size 30 --json", &out, true), kNotPrintable) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_FALSE(j["printable"].get<bool>());
  EXPECT_DOUBLE_EQ(j["scale"].get<double>(), 10.0);
  EXPECT_NEAR(j["validation"]["volume_mm3"].get<double>(), 5 * 1000.0, 1e-6);
  const auto& r = j["report"];
  EXPECT_EQ(r["overhang_faces"].get<int>(), 4);
  EXPECT_NEAR(r["overhang_area_mm2"].get<double>(), 200.0, 1e-9);
  EXPECT_NEAR(r["worst_angle_deg"].get<double>(), 180.0, 1e-9);
  EXPECT_EQ(r["unsupported_vertices"].get<int>(), 4);
  EXPECT_EQ(r["unsupported_edges"].get<int>(), 2);
  EXPECT_GE(r["weighted_violation_area_mm2"].get<double>(), 100 * 200.0);
  EXPECT_FALSE(j.contains("orientation"));
}

TEST_F(CheckCommand, OrientReportsWhenNoDirectionExists) {
  // A closed void inside: some face of its ceiling always overhangs by at least 125°.
  const auto hollow = write("hollow.stl", test::hollow_box(10, 10, 10, 2));
  std::string out;
  EXPECT_EQ(check(quoted(hollow) + " --theta 120 --orient --json", &out, true), kNotPrintable) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_FALSE(j["orientation"]["found"].get<bool>());
  EXPECT_GT(j["orientation"]["candidates_tried"].get<int>(), 100);
  EXPECT_EQ(check(quoted(hollow) + " --theta 120 --orient", &out), kNotPrintable) << out;
  EXPECT_NE(out.find("no printable direction found"), std::string::npos) << out;
}

// A bar 300 × 100 × 50 mm prints standing on any face, but on a 250 × 210 × 210 bed its 300 mm side
// fits neither across the bed nor up; tilted, its overhangs are past 150° before it fits.
TEST_F(CheckCommand, BedJudgesWhetherThePrintPoseFits) {
  const auto bar = write("bar.stl", test::box(300, 100, 50));
  std::string out;
  EXPECT_EQ(check(quoted(bar) + " --theta 150", &out), 0) << out;  // no --bed: size is not judged
  EXPECT_EQ(check(quoted(bar) + " --theta 150 --bed 250,210,210", &out), kNotPrintable) << out;
  EXPECT_NE(out.find("print pose 300 x 100 x 50 mm, DOES NOT FIT"), std::string::npos) << out;
  EXPECT_NE(out.find("does not fit the build volume along the given build direction"), std::string::npos) << out;
  EXPECT_EQ(check(quoted(bar) + " --theta 150 --bed 250,210,210 --orient", &out), kNotPrintable) << out;
  EXPECT_NE(out.find("does not fit the build volume in any pose that prints without support"), std::string::npos)
      << out;
  // A bed 310 mm long takes it as it lies.
  ASSERT_EQ(check(quoted(bar) + " --theta 150 --bed 310,210,210 --orient --json", &out, true), 0) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_TRUE(j["fit"]["fits"].get<bool>());
  EXPECT_TRUE(j["orientation"]["fit"]["fits"].get<bool>());
  EXPECT_NEAR(j["fit"]["posed_size_mm"][0].get<double>(), 300.0, 1e-9);
  EXPECT_EQ(check(quoted(bar) + " --theta 150 --bed 250,210", &out), 1) << out;
  EXPECT_NE(out.find("--bed wants three positive sizes"), std::string::npos) << out;
}

TEST_F(CheckCommand, PaperToleranceAcceptsWhatStrictRejects) {
  // A 45° chamfer 0.15 high on a 10-wide plate 0.4 deep, checked at θ = 130.
  const auto plate = write("plate.stl", test::extruded_convex_profile(
                                            {{0, 0}, {10, 0}, {10.15, 0.15}, {10.15, 10}, {0, 10}}, 0.4));
  std::string out;
  EXPECT_EQ(check(quoted(plate) + " --theta 130", &out), kNotPrintable) << out;
  EXPECT_EQ(check(quoted(plate) + " --theta 130 --tolerance paper", &out), 0) << out;
}

TEST_F(CheckCommand, RejectsBadArguments) {
  const auto box = write("box.stl", test::box(1, 1, 1));
  std::string out;
  EXPECT_NE(check(quoted(box) + " --theta 135 --up 0,0,0", &out), 0) << out;
  EXPECT_NE(check(quoted(box) + " --theta 200", &out), 0) << out;
  EXPECT_NE(check(quoted(box) + " --theta 135 --tolerance loose", &out), 0) << out;
  EXPECT_NE(check(quoted(box), &out), 0) << out;  // --theta is required
}

TEST_F(CheckCommand, AScaleBeyondWhatDoublesHoldIsAnError) {
  const auto box = write("box.stl", test::box(10, 10, 10));
  std::string out;
  // At 1e300 the volume overflowed and the check called the box printable with no overhang at all.
  EXPECT_EQ(check(quoted(box) + " --theta 150 --scale 1e300", &out), 3) << out;
  EXPECT_NE(out.find("box.stl scaled by 1e+300: coordinates reach 1e+301 mm, beyond the 1e+09 mm"), std::string::npos)
      << out;
  EXPECT_EQ(check(quoted(box) + " --theta 150 --size 1e-9", &out), 3) << out;
  EXPECT_NE(out.find("its longest side is 1e-09 mm, below the 1e-06 mm"), std::string::npos) << out;
  EXPECT_EQ(check(quoted(box) + " --theta 150 --size 1e6", &out), 0) << out;
}

TEST_F(CheckCommand, NumberOptionsSayWhatIsWrongWithTheValue) {
  const auto box = write("box.stl", test::box(1, 1, 1));
  std::string out;
  EXPECT_NE(check(quoted(box) + " --theta 150 --size 0", &out), 0) << out;
  EXPECT_NE(out.find("--size: must be a positive number, not '0'"), std::string::npos) << out;
  // CLI11's own checks printed the double range ("not in range 0.000000 to 179769...").
  EXPECT_EQ(out.find("not in range"), std::string::npos) << out;
  const std::string partition = quoted(test::cli_path()) + " partition " + quoted(box) + " --theta 150 --out " +
                                quoted(dir_.path() / "parts");
  EXPECT_NE(test::run_command(partition + " --cuts 0", &out), 0) << out;
  EXPECT_NE(out.find("--cuts: must be a positive number, not '0'"), std::string::npos) << out;
  EXPECT_NE(test::run_command(partition + " --threads -1", &out), 0) << out;
  EXPECT_NE(out.find("--threads: must be zero or a positive number, not '-1'"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "parts"));
}

TEST(CheckCommandFiles, BadFilesFailWithTheirNameAndReason) {
  for (const auto& path : test::shared_models("bad")) {
    const std::string name = path.filename().string();
    std::string out;
    const int status = check(quoted(path) + " --theta 150", &out);
    if (name == "binary-with-solid-header.stl") {
      EXPECT_EQ(status, 0) << name << ": " << out;  // a valid cube
      continue;
    }
    EXPECT_TRUE(status == 2 || status == 3) << name << " exited " << status << ": " << out;
    EXPECT_NE(out.find(name), std::string::npos) << name << ": " << out;
  }
}

TEST(CheckCommandFiles, RepairMakesAnInsideOutCubeCheckable) {
  std::string out;
  EXPECT_EQ(check(quoted(test::shared_path("models/bad/inside-out-cube.obj")) + " --theta 150 --repair", &out), 0)
      << out;
}

TEST(CheckCommandFiles, RealModelChecksAndReportsNumbers) {
  std::string out;
  const int status =
      check(quoted(test::shared_path("models/paper/homer.obj")) + " --theta 150 --size 150 --json", &out, true);
  ASSERT_TRUE(status == 0 || status == kNotPrintable) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["validation"]["triangles"].get<int>(), 10202);
  EXPECT_EQ(j["printable"].get<bool>(), status == 0);
  EXPECT_GT(j["report"]["worst_angle_deg"].get<double>(), 90.0);
}

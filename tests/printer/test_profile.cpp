#include <splitprint/printer/profile.hpp>

#include "paths.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <functional>

namespace splitprint::printer {
namespace {

const std::filesystem::path profiles_dir = std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "profiles";

nlohmann::json example_json() {
  std::ifstream in(profiles_dir / "prusa-mk3s.json");
  return nlohmann::json::parse(in);
}

std::filesystem::path write_json(const test::TempDir& dir, const std::string& name, const std::string& text) {
  const auto path = dir.path() / name;
  std::ofstream(path) << text;
  return path;
}

// Loads the example with one edit applied and returns the error message (empty when it loads).
std::string load_error_after(const std::function<void(nlohmann::json&)>& edit) {
  test::TempDir dir;
  nlohmann::json doc = example_json();
  edit(doc);
  const auto path = write_json(dir, "edited.json", doc.dump());
  const auto loaded = load_profile(path);
  if (loaded) return "";
  EXPECT_EQ(loaded.error().code, make_error_code(ProfileErrc::invalid_field));
  EXPECT_NE(loaded.error().message.find(path.string()), std::string::npos) << loaded.error().message;
  return loaded.error().message;
}

TEST(Profile, ExamplesLoad) {
  const auto mk3s = load_profile(profiles_dir / "prusa-mk3s.json");
  ASSERT_TRUE(mk3s) << mk3s.error().message;
  EXPECT_EQ(mk3s->bed_x, 250.0);
  EXPECT_EQ(mk3s->bed_y, 210.0);
  EXPECT_EQ(mk3s->slicer, SlicerEngine::prusaslicer);
  EXPECT_EQ(mk3s->theta_crit_deg, default_theta_crit_deg);
  EXPECT_FALSE(mk3s->theta_crit_measurement);
  EXPECT_NE(mk3s->start_gcode.find("G28"), std::string::npos);

  const auto ender = load_profile(profiles_dir / "ender3-v2.json");
  ASSERT_TRUE(ender) << ender.error().message;
  EXPECT_EQ(ender->slicer, SlicerEngine::curaengine);
  EXPECT_EQ(ender->bed_x, 220.0);
  EXPECT_EQ(ender->temperatures.nozzle_max, 260.0);
}

TEST(Profile, MissingFieldIsNamed) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["bed"].erase("x"); });
  EXPECT_NE(msg.find("\"bed.x\": missing"), std::string::npos) << msg;
}

TEST(Profile, WrongTypeIsNamed) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["nozzle_diameter"] = "0.4"; });
  EXPECT_NE(msg.find("\"nozzle_diameter\": must be a number"), std::string::npos) << msg;
}

TEST(Profile, TemperatureBeyondItsLimitIsRejected) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["temperatures"]["nozzle"] = 320; });
  EXPECT_NE(msg.find("\"temperatures.nozzle\": must be between 180 and 300 (got 320)"), std::string::npos) << msg;
}

TEST(Profile, LayerThickerThanNozzleIsRejected) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["layer_height"] = 0.5; });
  EXPECT_NE(msg.find("\"layer_height\""), std::string::npos) << msg;
}

TEST(Profile, ThetaCritOutOfRangeIsRejected) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["theta_crit"]["degrees"] = 45; });
  EXPECT_NE(msg.find("\"theta_crit.degrees\": must be between 90 and 180"), std::string::npos) << msg;
}

TEST(Profile, MeasurementNeedsWhenAndHow) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["theta_crit"]["measured"] = {{"when", "2026-12-13"}}; });
  EXPECT_NE(msg.find("\"theta_crit.measured.how\": missing"), std::string::npos) << msg;
}

TEST(Profile, UnknownFieldIsATypo) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["serial"]["bauds"] = 115200; });
  EXPECT_NE(msg.find("\"serial.bauds\": unknown field"), std::string::npos) << msg;
}

TEST(Profile, NonStandardBaudIsRejected) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["serial"]["baud"] = 115201; });
  EXPECT_NE(msg.find("\"serial.baud\""), std::string::npos) << msg;
}

TEST(Profile, UnknownSlicerIsRejected) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["slicer"]["engine"] = "slic3r"; });
  EXPECT_NE(msg.find("\"slicer.engine\": must be \"prusaslicer\" or \"curaengine\" (got \"slic3r\")"), std::string::npos)
      << msg;
}

TEST(Profile, MissingSlicerConfigFileIsRejected) {
  const auto msg = load_error_after([](nlohmann::json& d) { d["slicer"]["config"] = "no-such.ini"; });
  EXPECT_NE(msg.find("\"slicer.config\": no such file"), std::string::npos) << msg;
}

TEST(Profile, RelativeSlicerConfigIsResolvedAgainstTheProfile) {
  test::TempDir dir;
  write_json(dir, "base.ini", "layer_height = 0.2\n");
  nlohmann::json doc = example_json();
  doc["slicer"]["config"] = "base.ini";
  const auto loaded = load_profile(write_json(dir, "p.json", doc.dump()));
  ASSERT_TRUE(loaded) << loaded.error().message;
  EXPECT_EQ(*loaded->slicer_config, dir.path() / "base.ini");
}

TEST(Profile, NotJsonAndMissingFile) {
  test::TempDir dir;
  const auto broken = load_profile(write_json(dir, "broken.json", "{\"name\": "));
  ASSERT_FALSE(broken);
  EXPECT_EQ(broken.error().code, make_error_code(ProfileErrc::not_json));
  EXPECT_NE(broken.error().message.find("broken.json"), std::string::npos);

  const auto missing = load_profile(dir.path() / "absent.json");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, make_error_code(ProfileErrc::unreadable));
  EXPECT_NE(missing.error().message.find("absent.json"), std::string::npos);

  const auto array = load_profile(write_json(dir, "array.json", "[1, 2]"));
  ASSERT_FALSE(array);
  EXPECT_NE(array.error().message.find("must be a JSON object"), std::string::npos);
}

TEST(Profile, SaveRoundTripsAMeasuredThetaCrit) {
  test::TempDir dir;
  auto profile = load_profile(profiles_dir / "prusa-mk3s.json");
  ASSERT_TRUE(profile);
  profile->theta_crit_deg = 128.5;
  profile->theta_crit_measurement = ThetaCritMeasurement{"2026-12-13T18:00:00Z", "overhang fan, 0.2 mm layers"};
  const auto path = dir.path() / "saved.json";
  ASSERT_FALSE(save_profile(*profile, path));
  const auto again = load_profile(path);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->theta_crit_deg, 128.5);
  ASSERT_TRUE(again->theta_crit_measurement);
  EXPECT_EQ(again->theta_crit_measurement->how, "overhang fan, 0.2 mm layers");
  EXPECT_EQ(again->start_gcode, profile->start_gcode);
  // No temporary file is left beside it.
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
}

TEST(Profile, InvalidProfileIsNeverSaved) {
  test::TempDir dir;
  auto profile = load_profile(profiles_dir / "prusa-mk3s.json");
  ASSERT_TRUE(profile);
  const auto path = dir.path() / "p.json";
  ASSERT_FALSE(save_profile(*profile, path));
  profile->theta_crit_deg = 200.0;
  const auto refused = save_profile(*profile, path);
  ASSERT_TRUE(refused);
  EXPECT_NE(refused->message.find("theta_crit.degrees"), std::string::npos);
  const auto kept = load_profile(path);
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->theta_crit_deg, 135.0);
}

}  // namespace
}  // namespace splitprint::printer

// printer::prepare_job end to end on small constructed models, through PrusaSlicer: the job folder's
// contents, the toolpath check of every plate, and that failures leave nothing behind.

#include <splitprint/printer/prepare_job.hpp>

#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/printability.hpp>

#include "paths.hpp"
#include "shapes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace splitprint::printer {
namespace {

namespace fs = std::filesystem;

const fs::path profiles_dir = fs::path(__FILE__).parent_path().parent_path().parent_path() / "profiles";

PrinterProfile mk3s() {
  auto p = load_profile(profiles_dir / "prusa-mk3s.json");
  EXPECT_TRUE(p) << p.error().message;
  return *p;
}

PrepareOptions small_job(const std::string& source) {
  PrepareOptions options;
  options.source = source;
  options.threads = 1;
  // The jack's fewest parts are found within a few hundred cuts; a full 3k budget only slows the
  // sanitizer run down.
  options.cut_budget = 300;
  options.slice_timeout = std::chrono::minutes(2);
  return options;
}

std::vector<fs::path> entries(const fs::path& folder) {
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(folder)) found.push_back(e.path().filename());
  std::sort(found.begin(), found.end());
  return found;
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

class PrepareJob : public ::testing::Test {
 protected:
  void SetUp() override {
    if (test::run_command("command -v prusa-slicer >/dev/null") != 0) GTEST_SKIP() << "prusa-slicer is not installed";
  }
  test::TempDir dir_;
};

// At θcrit 120° (30° from vertical) the jack overhangs whichever way it lies, also on a corner, so
// it is cut; θcrit given in the options overrides the profile's.
TEST_F(PrepareJob, JackIsCutAndEveryPlateIsSupportFree) {
  const fs::path out = dir_.path() / "job";
  PrepareOptions options = small_job("jack");
  options.theta_crit_deg = 120.0;
  const auto job = prepare_job(test::jack(25), mk3s(), out, options);
  ASSERT_TRUE(job) << job.error().message;
  EXPECT_EQ(job->folder, out);
  ASSERT_GE(job->parts.size(), 2u);
  ASSERT_EQ(job->plates.size(), 1u);  // a few parts under 25 mm share one plate
  EXPECT_TRUE(job->support_free);
  EXPECT_EQ(job->plates[0].check.runs_beyond_bridge, 0);
  EXPECT_GT(job->plates[0].check.checked_mm, 100.0);
  ASSERT_TRUE(job->print_time_s);
  EXPECT_GT(*job->print_time_s, 60.0);
  EXPECT_GT(job->filament_mm, 100.0);
  EXPECT_EQ(entries(dir_.path()), std::vector<fs::path>{"job"});  // no staging folder left
  ASSERT_EQ(job->attempts.size(), 1u);  // support-free at once: no retry
  EXPECT_EQ(job->seed, 1u);
  EXPECT_TRUE(job->attempts[0].support_free);

  for (const auto& part : job->parts) EXPECT_TRUE(fs::file_size(out / part.file) > 84) << part.file;
  EXPECT_GT(fs::file_size(out / "plate-0.gcode"), 1000u);
  EXPECT_FALSE(fs::exists(out / ".slicer-input"));

  const nlohmann::json json = read_json(out / "job.json");
  EXPECT_EQ(json["parts"].size(), job->parts.size());
  // Each part's ridge count is of the part as written, in its print pose.
  for (std::size_t i = 0; i < job->parts.size(); ++i) {
    const core::Mesh written = core::mesh_from_soup(core::read_soup(out / job->parts[i].file));
    const auto r = core::check_printable(written, {core::Vec3::UnitZ(), 0.0}, 120.0);
    EXPECT_EQ(json["parts"][i]["ridges"].get<int>(), static_cast<int>(r.unsupported_ridges.size())) << i;
  }
  EXPECT_EQ(json["plates"][0]["file"], "plate-0.gcode");
  EXPECT_EQ(json["plates"][0]["parts"].size(), job->parts.size());
  EXPECT_TRUE(json["plates"][0]["analysis"]["support_free"].get<bool>());
  EXPECT_DOUBLE_EQ(json["total"]["filament_mm"].get<double>(), job->filament_mm);
  EXPECT_EQ(json["theta_crit_deg"].get<double>(), 120.0);
  EXPECT_EQ(json["partition"]["seed"], 1);
  ASSERT_EQ(json["attempts"].size(), 1u);
  EXPECT_EQ(json["attempts"][0]["parts"].get<std::size_t>(), job->parts.size());
  EXPECT_EQ(json["plates"][0]["analysis"]["theta_crit_deg"].get<double>(), 120.0);

  // The comparison: one piece with support costs more filament, and its overhang faces are counted.
  ASSERT_TRUE(job->supported);
  EXPECT_TRUE(job->supported->error.empty()) << job->supported->error;
  EXPECT_EQ(job->supported->file, "supported.gcode");
  EXPECT_TRUE(fs::exists(out / "supported.gcode"));
  EXPECT_GT(job->supported->support_contact_area_mm2, 0.0);
  EXPECT_FALSE(job->supported->printable_without_support);
  EXPECT_GT(job->supported->filament_mm, 0.0);
  EXPECT_EQ(json["supported"]["plates"], 1);
}

// PrusaSlicer's default extrusion width is 1.125 nozzles; the first layer's middle is half a layer up,
// and at most 10 layers may be trimmed.
TEST(FirstLayerRule, FollowsTheProfile) {
  const core::FirstLayerRule rule = first_layer_rule(mk3s());
  EXPECT_NEAR(rule.min_thickness, 1.5 * 1.125 * mk3s().nozzle_diameter, 1e-12);
  EXPECT_NEAR(rule.probe_height, mk3s().layer_height / 2.0, 1e-12);
  EXPECT_NEAR(rule.max_trim, 10.0 * mk3s().layer_height, 1e-12);
  EXPECT_NEAR(rule.step, mk3s().layer_height / 10.0, 1e-12);
}

TEST_F(PrepareJob, SlicerFailureLeavesNoFolder) {
  PrepareOptions options = small_job("bicone");
  options.slicer_executable = dir_.path() / "no-such-slicer";
  const auto job = prepare_job(test::bicone(12, 4, 10, 48), mk3s(), dir_.path() / "job", options);
  ASSERT_FALSE(job);
  EXPECT_EQ(job.error().code, PrepareErrc::slice_failed);
  EXPECT_NE(job.error().message.find("plate-0.gcode"), std::string::npos) << job.error().message;
  EXPECT_TRUE(entries(dir_.path()).empty());
}

// A spike 1 mm across has no first layer whichever way it stands and nothing to cut off for one:
// every seed is tried, each named in the progress, and the job is refused with nothing written.
TEST(PrepareJobRequest, EverySeedWithoutAFirstLayerIsRefused) {
  test::TempDir dir;
  PrepareOptions options = small_job("spike");
  options.attempts = 2;
  std::vector<std::string> stages;
  options.progress = [&](double, std::string_view stage) {
    stages.emplace_back(stage);
    return true;
  };
  const auto job = prepare_job(test::downward_cone(0.5, 12, 48), mk3s(), dir.path() / "job", options);
  ASSERT_FALSE(job);
  EXPECT_EQ(job.error().code, PrepareErrc::no_first_layer);
  EXPECT_NE(job.error().message.find("part-000.stl"), std::string::npos) << job.error().message;
  EXPECT_TRUE(std::any_of(stages.begin(), stages.end(), [](const std::string& s) { return s.rfind("seed 2: ", 0) == 0; }));
  EXPECT_TRUE(entries(dir.path()).empty());
}

TEST(PrepareJobRequest, CancelledLeavesNothing) {
  test::TempDir dir;
  PrepareOptions options = small_job("bicone");
  int calls = 0;
  options.progress = [&](double, std::string_view) { return ++calls < 2; };
  const auto job = prepare_job(test::bicone(12, 4, 10, 48), mk3s(), dir.path() / "job", options);
  ASSERT_FALSE(job);
  EXPECT_EQ(job.error().code, PrepareErrc::cancelled);
  EXPECT_GE(calls, 2);
  EXPECT_TRUE(entries(dir.path()).empty());
}

TEST(PrepareJobRequest, UnrelatedFolderIsNotReplaced) {
  test::TempDir dir;
  fs::create_directory(dir.path() / "job");
  std::ofstream(dir.path() / "job" / "notes.txt") << "mine";
  const auto job = prepare_job(test::box(10, 10, 10), mk3s(), dir.path() / "job", small_job("box"));
  ASSERT_FALSE(job);
  EXPECT_EQ(job.error().code, PrepareErrc::unwritable);
  EXPECT_NE(job.error().message.find("not replacing"), std::string::npos) << job.error().message;
  EXPECT_TRUE(fs::exists(dir.path() / "job" / "notes.txt"));
  EXPECT_EQ(entries(dir.path()), std::vector<fs::path>{"job"});
}

TEST(PrepareJobRequest, ThetaCritOutOfRangeAndMissingParentAreRefused) {
  test::TempDir dir;
  PrepareOptions options = small_job("box");
  options.theta_crit_deg = 80.0;
  auto job = prepare_job(test::box(10, 10, 10), mk3s(), dir.path() / "job", options);
  ASSERT_FALSE(job);
  EXPECT_EQ(job.error().code, PrepareErrc::bad_request);

  job = prepare_job(test::box(10, 10, 10), mk3s(), dir.path() / "missing" / "job", small_job("box"));
  ASSERT_FALSE(job);
  EXPECT_EQ(job.error().code, PrepareErrc::bad_request);
  EXPECT_NE(job.error().message.find("missing"), std::string::npos) << job.error().message;
  EXPECT_TRUE(entries(dir.path()).empty());
}

}  // namespace
}  // namespace splitprint::printer

// `splitprint prepare`, run as a user would: the bundled example to G-code, and bad input ending
// with a message, a non-zero exit and no output folder.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "paths.hpp"

namespace {

namespace fs = std::filesystem;

const fs::path repo = fs::path(__FILE__).parent_path().parent_path().parent_path();

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

int prepare(const std::string& args, std::string* output) {
  return splitprint::test::run_command(quoted(splitprint::test::cli_path()) + " prepare " + args, output);
}

std::string mk3s() { return quoted(repo / "profiles" / "prusa-mk3s.json"); }

TEST(PrepareCommand, ExampleBecomesSupportFreeGcode) {
  if (splitprint::test::run_command("command -v prusa-slicer >/dev/null") != 0) GTEST_SKIP() << "no prusa-slicer";
  splitprint::test::TempDir dir;
  const fs::path out = dir.path() / "jack";
  std::string output;
  ASSERT_EQ(prepare(quoted(repo / "examples" / "jack.obj") + " --size 25 --threads 1 --profile " + mk3s() +
                        " --out " + quoted(out),
                    &output),
            0)
      << output;
  EXPECT_NE(output.find("support-free"), std::string::npos) << output;
  EXPECT_NE(output.find("supported (whole model)"), std::string::npos) << output;
  ASSERT_TRUE(fs::exists(out / "job.json"));
  EXPECT_TRUE(fs::exists(out / "plate-0.gcode"));
  EXPECT_TRUE(fs::exists(out / "part-000.stl"));
  std::ifstream in(out / "job.json");
  const auto json = nlohmann::json::parse(in);
  EXPECT_EQ(json["input"], (repo / "examples" / "jack.obj").string());
  EXPECT_EQ(json["profile"], "Original Prusa i3 MK3S");
  EXPECT_TRUE(json["total"]["support_free"].get<bool>());
  // Whole, the jack stands on a corner with every face within 135° but its arm ends hanging at
  // local minima: support touches the faces around them.
  EXPECT_GT(json["supported"]["support_contact_area_mm2"].get<double>(), 10.0);
}

TEST(PrepareCommand, MissingProfileIsNamed) {
  splitprint::test::TempDir dir;
  std::string output;
  EXPECT_EQ(prepare(quoted(repo / "examples" / "jack.obj") + " --profile " + quoted(dir.path() / "nope.json") +
                        " --out " + quoted(dir.path() / "job"),
                    &output),
            2);
  EXPECT_NE(output.find("nope.json"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(dir.path() / "job"));
}

TEST(PrepareCommand, UnreadableModelIsNamed) {
  splitprint::test::TempDir dir;
  std::ofstream(dir.path() / "broken.stl") << "solid nothing\nfacet normal 0 0\n";
  std::string output;
  EXPECT_NE(prepare(quoted(dir.path() / "broken.stl") + " --profile " + mk3s() + " --out " + quoted(dir.path() / "job"),
                    &output),
            0);
  EXPECT_NE(output.find("broken.stl"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(dir.path() / "job"));
}

TEST(PrepareCommand, ThetaOutOfRangeIsRefused) {
  splitprint::test::TempDir dir;
  std::string output;
  EXPECT_NE(prepare(quoted(repo / "examples" / "jack.obj") + " --theta 200 --profile " + mk3s() + " --out " +
                        quoted(dir.path() / "job"),
                    &output),
            0);
  EXPECT_NE(output.find("--theta"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(dir.path() / "job"));
}

}  // namespace

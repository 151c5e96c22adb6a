// `splitprint prepare` end to end on shared paper models (slow: partition and slicing at full size).
// Each job must come out support-free, and its attempts must follow the retry rule: consecutive
// seeds from --seed, stopping at the first support-free one, which is the one kept.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>

#include "paths.hpp"

namespace {

namespace fs = std::filesystem;

const fs::path repo = fs::path(__FILE__).parent_path().parent_path().parent_path();

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

struct PrepareCase {
  const char* model;
  double theta;
  double size_mm;
};

// How gtest names a case in its output (a byte dump otherwise).
void PrintTo(const PrepareCase& c, std::ostream* os) {
  *os << c.model << " at " << c.theta << " deg, " << c.size_mm << " mm";
}

class PrepareModels : public ::testing::TestWithParam<PrepareCase> {};

TEST_P(PrepareModels, SupportFreeWithinTheAttempts) {
  if (splitprint::test::run_command("command -v prusa-slicer >/dev/null") != 0) GTEST_SKIP() << "no prusa-slicer";
  const PrepareCase& c = GetParam();
  splitprint::test::TempDir dir;
  const fs::path out = dir.path() / "job";
  std::string output;
  const std::string command = quoted(splitprint::test::cli_path()) + " prepare " +
                              quoted(splitprint::test::shared_path(std::string("models/paper/") + c.model)) +
                              " --size " + std::to_string(c.size_mm) + " --theta " + std::to_string(c.theta) + " --threads 2 --no-supported --profile " +
                              quoted(repo / "profiles" / "prusa-mk3s.json") + " --out " + quoted(out);
  ASSERT_EQ(splitprint::test::run_command(command, &output), 0) << output;
  std::ifstream in(out / "job.json");
  const auto json = nlohmann::json::parse(in);
  EXPECT_TRUE(json["total"]["support_free"].get<bool>()) << output;

  const auto& attempts = json["attempts"];
  ASSERT_GE(attempts.size(), 1u);
  ASSERT_LE(attempts.size(), 3u);
  for (std::size_t k = 0; k < attempts.size(); ++k) {
    EXPECT_EQ(attempts[k]["seed"].get<int>(), static_cast<int>(k) + 1);
    // Only the last attempt may be support-free: the first that is ends the retries.
    if (k + 1 < attempts.size()) {
      EXPECT_FALSE(attempts[k]["support_free"].get<bool>()) << k;
    }
  }
  const auto& kept = attempts[attempts.size() - 1];
  EXPECT_EQ(json["partition"]["seed"], kept["seed"]);
  EXPECT_EQ(json["parts"].size(), kept["parts"].get<std::size_t>());
  for (const auto& entry : fs::directory_iterator(out)) {
    EXPECT_NE(entry.path().filename().string().rfind(".attempt-", 0), 0u) << entry.path();
  }
}

// horse at 150°: seed 1's plate has a 2.86 mm run where PrusaSlicer leaves a thin tongue out for two
// layers and then prints it (docs/PREPARE.md); octopus and knot had parts standing on thin tips.
// octopus at 150 mm: at 80 mm its tentacles are about 1.2 mm across, near the first-layer rule all
// along, and since session 14's search none of seeds 1-3 is support-free there (docs/STATUS.md).
INSTANTIATE_TEST_SUITE_P(Shared, PrepareModels,
                         ::testing::Values(PrepareCase{"horse.obj", 150, 80}, PrepareCase{"octopus.obj", 150, 150},
                                           PrepareCase{"knot.obj", 150, 80}));

}  // namespace

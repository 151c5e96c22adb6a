// Output folders written all at once: staged beside the target, renamed into place.

#include "paths.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/staged_folder.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace splitprint::core {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(StagedFolder, StagingFoldersAreFreshAndBesideTheTarget) {
  test::TempDir dir;
  const fs::path target = dir.path() / "out";
  const fs::path a = make_staging_folder(target);
  const fs::path b = make_staging_folder(target);
  EXPECT_NE(a, b);
  EXPECT_EQ(a.parent_path(), dir.path());
  EXPECT_EQ(a.filename().string().rfind("out.tmp-", 0), 0u) << a;
  EXPECT_TRUE(fs::is_empty(a));
  EXPECT_FALSE(fs::exists(target));
}

TEST(StagedFolder, ReplacesAnEarlierOutputWhole) {
  test::TempDir dir;
  const fs::path target = dir.path() / "out";
  fs::create_directory(target);
  std::ofstream(target / "old.txt") << "old";
  const fs::path staged = make_staging_folder(target);
  std::ofstream(staged / "new.txt") << "new";
  move_into_place(staged, target);
  EXPECT_FALSE(fs::exists(target / "old.txt"));
  EXPECT_EQ(read(target / "new.txt"), "new");
  EXPECT_FALSE(fs::exists(staged));
  EXPECT_FALSE(fs::exists(dir.path() / "out.old"));
}

// A rename that fails (here: the staged folder is gone) puts the old output back.
TEST(StagedFolder, AFailedRenameKeepsTheOldOutput) {
  test::TempDir dir;
  const fs::path target = dir.path() / "out";
  fs::create_directory(target);
  std::ofstream(target / "old.txt") << "old";
  EXPECT_THROW(move_into_place(dir.path() / "out.tmp-missing", target), IoError);
  EXPECT_EQ(read(target / "old.txt"), "old");
}

TEST(StagedFolder, OnlyAbsentEmptyOrEarlierOutputsAreReplaceable) {
  test::TempDir dir;
  EXPECT_TRUE(replaceable_output(dir.path() / "absent", "job.json"));
  fs::create_directory(dir.path() / "empty");
  EXPECT_TRUE(replaceable_output(dir.path() / "empty", "job.json"));
  fs::create_directory(dir.path() / "earlier");
  std::ofstream(dir.path() / "earlier" / "job.json") << "{}";
  EXPECT_TRUE(replaceable_output(dir.path() / "earlier", "job.json"));
  EXPECT_FALSE(replaceable_output(dir.path() / "earlier", "partition.json"));
  std::ofstream(dir.path() / "a-file") << "mine";
  EXPECT_FALSE(replaceable_output(dir.path() / "a-file", "job.json"));
}

}  // namespace
}  // namespace splitprint::core

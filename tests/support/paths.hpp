#pragma once
// Where the tests find the shared models and tools, and the built CLI.

#include <filesystem>
#include <string>
#include <vector>

namespace splitprint::test {

// ../shared beside the checkout (as CI has it); SPLITPRINT_SHARED_DIR in the environment overrides.
std::filesystem::path shared_dir();
std::filesystem::path shared_path(const std::string& relative);
std::filesystem::path cli_path();

// Every mesh file in ../shared/models/<folder>, sorted by name.
std::vector<std::filesystem::path> shared_models(const std::string& folder);

// A fresh empty temporary directory, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Runs a shell command, returns its exit status; stdout+stderr captured into *output if given.
int run_command(const std::string& command, std::string* output = nullptr);

}  // namespace splitprint::test

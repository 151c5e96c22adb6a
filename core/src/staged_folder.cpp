#include <splitprint/core/staged_folder.hpp>

#include <splitprint/core/errors.hpp>

#include <cstdio>
#include <random>
#include <system_error>

namespace splitprint::core {

namespace fs = std::filesystem;

fs::path make_staging_folder(const fs::path& target) {
  std::random_device device;
  std::uniform_int_distribution<unsigned> digits(0, 0xffffff);
  for (int attempt = 0; attempt < 100; ++attempt) {
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, ".tmp-%06x", digits(device));
    fs::path candidate = target;
    candidate += suffix;
    std::error_code ec;
    if (fs::create_directory(candidate, ec)) return candidate;
    if (ec) throw IoError("cannot create " + candidate.string() + ": " + ec.message());
  }
  throw IoError("cannot create a temporary folder beside " + target.string());
}

bool replaceable_output(const fs::path& target, const fs::path& marker) {
  std::error_code ec;
  if (!fs::exists(target, ec)) return true;
  return fs::is_directory(target, ec) && (fs::is_empty(target, ec) || fs::exists(target / marker, ec));
}

void move_into_place(const fs::path& staged, const fs::path& target) {
  std::error_code ec;
  fs::path old = target;
  old += ".old";
  const bool replacing = fs::exists(target, ec);
  if (replacing) {
    fs::remove_all(old, ec);
    fs::rename(target, old, ec);
    if (ec) throw IoError("cannot move the old " + target.string() + " aside: " + ec.message());
  }
  fs::rename(staged, target, ec);
  if (ec) {
    std::error_code restore;
    if (replacing) fs::rename(old, target, restore);
    throw IoError("cannot rename " + staged.string() + " to " + target.string() + ": " + ec.message());
  }
  if (replacing) fs::remove_all(old, ec);
}

}  // namespace splitprint::core

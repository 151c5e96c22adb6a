#pragma once
// An output folder written all at once: everything goes into a fresh staging folder beside the
// target, which is renamed into place when complete, so a failure leaves nothing half-written.

#include <filesystem>

namespace splitprint::core {

// A new, empty folder beside `target` (target + ".tmp-XXXXXX") that no one else uses. Throws
// IoError.
std::filesystem::path make_staging_folder(const std::filesystem::path& target);

// Puts `staged` in place of `target`, which the caller has judged replaceable (absent, empty, or an
// earlier output of its own). An existing target is moved aside first and put back if the rename
// fails. Throws IoError.
void move_into_place(const std::filesystem::path& staged, const std::filesystem::path& target);

}  // namespace splitprint::core

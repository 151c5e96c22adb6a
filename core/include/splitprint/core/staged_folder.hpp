#pragma once
// An output folder written all at once: everything goes into a fresh staging folder beside the
// target, which is renamed into place when complete, so a failure leaves nothing half-written.

#include <filesystem>

namespace splitprint::core {

// A new, empty folder beside `target` (target + ".tmp-XXXXXX") that no one else uses. Throws
// IoError.
std::filesystem::path make_staging_folder(const std::filesystem::path& target);

// Whether `target` may be replaced by a new output: it is absent, an empty folder, or a folder
// holding `marker` (the file an earlier output of the same kind writes, e.g. "job.json").
bool replaceable_output(const std::filesystem::path& target, const std::filesystem::path& marker);

// Puts `staged` in place of `target`, which the caller has judged replaceable (absent, empty, or an
// earlier output of its own). An existing target is moved aside first and put back if the rename
// fails. Throws IoError.
void move_into_place(const std::filesystem::path& staged, const std::filesystem::path& target);

}  // namespace splitprint::core

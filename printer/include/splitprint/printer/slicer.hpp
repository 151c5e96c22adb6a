#pragma once
// The external slicer: PrusaSlicer's CLI (the default) or CuraEngine, as the profile chooses, run
// as a subprocess with a timeout. Its options are generated from the profile in one place
// (slicer_arguments); its output is checked (exit status, file present, something extruded, every
// extrusion inside the bed) and its estimates of time and filament are read back.

#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/profile.hpp>
#include <splitprint/printer/toolpath.hpp>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace splitprint::printer {

enum class SlicerErrc {
  not_found = 1,  // the slicer executable does not exist or cannot be run
  timed_out,      // killed after the timeout
  failed,         // non-zero exit or killed by a signal (PrusaSlicer exits 134 when objects don't fit)
  no_output,      // exited 0 but wrote no G-code file
  empty_output,   // the G-code extrudes nothing (CuraEngine exits 0 on several errors)
  outside_bed,    // an extrusion lies outside the profile's bed or above its build height
  bad_request,    // no models, or a model file that does not exist
};

const std::error_category& slicer_category() noexcept;
std::error_code make_error_code(SlicerErrc e) noexcept;

struct SliceRequest {
  // STL files already placed in bed coordinates (x, y in [0, bed], resting on z = 0): one plate.
  std::vector<std::filesystem::path> models;
  std::filesystem::path output;  // the G-code written (atomically: a temporary file, then rename)
  bool supports = false;
  std::chrono::milliseconds timeout = std::chrono::minutes(10);
  // The executable; empty means `prusa-slicer` or `CuraEngine` found on PATH.
  std::filesystem::path executable;
};

struct SliceResult {
  std::filesystem::path gcode;
  std::optional<double> print_time_s;  // the slicer's estimate
  double filament_mm = 0.0;            // the slicer's figure when it states one, else the toolpath's
  Toolpath toolpath;
  std::string slicer_log;  // the tail of the slicer's stdout+stderr
};

// The complete command line (argv[0] included) for the profile's slicer; the output goes to
// `gcode_path`. The only place slicer options are written.
std::vector<std::string> slicer_arguments(const PrinterProfile& profile, const SliceRequest& request,
                                          const std::filesystem::path& gcode_path);

// Runs the slicer and checks what it wrote.
Result<SliceResult> slice(const PrinterProfile& profile, const SliceRequest& request);

// An error naming `source` when an extrusion is outside [0, bed_x] × [0, bed_y] × [0, build_height].
std::optional<Error> check_inside_bed(const Toolpath& toolpath, const PrinterProfile& profile, const std::string& source);

// `; estimated printing time (normal mode) = 1d 2h 3m 4s` → seconds; nullopt when not that line.
std::optional<double> parse_prusaslicer_time(const std::string& line);

}  // namespace splitprint::printer

template <>
struct std::is_error_code_enum<splitprint::printer::SlicerErrc> : std::true_type {};

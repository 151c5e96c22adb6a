#pragma once
// A printer profile: one JSON file per printer (docs/PROFILES.md describes every field). Loading
// validates everything and reports the first problem naming the file, the field and the reason;
// saving writes atomically so calibration can update θcrit without risking a half-written file.

#include <splitprint/printer/errors.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <system_error>

namespace splitprint::printer {

enum class ProfileErrc {
  unreadable = 1,  // the file cannot be opened or read
  not_json,        // the text is not JSON
  invalid_field,   // a field is missing, has the wrong type, or is out of range
  unwritable,      // saving failed
};

const std::error_category& profile_category() noexcept;
std::error_code make_error_code(ProfileErrc e) noexcept;

enum class SlicerEngine { prusaslicer, curaengine };

// Temperatures in °C: what the print uses, and what the hardware allows.
struct TemperatureSettings {
  double nozzle = 0.0;
  double nozzle_first_layer = 0.0;
  double nozzle_min = 0.0;  // below this the filament does not flow (also the cold-extrusion guard)
  double nozzle_max = 0.0;  // the hot end's rating
  double bed = 0.0;
  double bed_first_layer = 0.0;
  double bed_max = 0.0;
};

// How θcrit was measured; absent while the profile still carries the default.
struct ThetaCritMeasurement {
  std::string when;  // ISO 8601 date or date-time
  std::string how;   // e.g. "splitprint calibrate, overhang fan 30°–60°, 0.2 mm layers"
};

struct PrinterProfile {
  std::string name;
  double bed_x = 0.0;         // mm, printable width from x = 0
  double bed_y = 0.0;         // mm, printable depth from y = 0
  double build_height = 0.0;  // mm
  double nozzle_diameter = 0.0;
  double filament_diameter = 0.0;
  std::string filament_material;
  TemperatureSettings temperatures;
  double layer_height = 0.0;
  double theta_crit_deg = 135.0;  // the paper's default for PLA when nothing was measured
  std::optional<ThetaCritMeasurement> theta_crit_measurement;
  std::string serial_port;
  int baud = 115200;
  SlicerEngine slicer = SlicerEngine::prusaslicer;
  // PrusaSlicer: an .ini loaded before our options. CuraEngine: the machine definition
  // (.def.json); absent means Debian's fdmprinter definition.
  std::optional<std::filesystem::path> slicer_config;
  std::string start_gcode;
  std::string end_gcode;
};

inline constexpr double default_theta_crit_deg = 135.0;

std::string to_string(SlicerEngine engine);

// Reads and validates. A relative slicer_config is resolved against the profile's folder.
Result<PrinterProfile> load_profile(const std::filesystem::path& file);

// Validates an in-memory profile; the message names `source` (a file name or a description).
std::optional<Error> validate_profile(const PrinterProfile& profile, const std::string& source);

// Writes the profile as JSON (temporary file in the same folder, then rename). Validates first:
// an invalid profile is never written.
std::optional<Error> save_profile(const PrinterProfile& profile, const std::filesystem::path& file);

}  // namespace splitprint::printer

template <>
struct std::is_error_code_enum<splitprint::printer::ProfileErrc> : std::true_type {};

#pragma once
// A print job from a model: partition it into support-free parts (θcrit and build volume from the
// printer profile), lay the parts out on as few plates as possible, slice every plate without
// support, check each plate's toolpath for overhangs, and, for comparison, slice the whole model
// with support in its best orientation. Everything lands in one folder (plate-N.gcode,
// part-NNN.stl, job.json; docs/PREPARE.md describes them), written beside the target and renamed
// into place only when complete. Used by `splitprint prepare` and meant for the daemon.

#include <splitprint/core/first_layer.hpp>
#include <splitprint/core/mesh.hpp>
#include <splitprint/core/progress.hpp>
#include <splitprint/printer/bed_layout.hpp>
#include <splitprint/printer/errors.hpp>
#include <splitprint/printer/profile.hpp>
#include <splitprint/printer/toolpath.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace splitprint::printer {

enum class PrepareErrc {
  bad_request = 1,  // θcrit out of range, or the output folder's parent is missing
  no_partition,     // the search found no support-free partition within its cut budget
  layout_failed,    // a part fits no plate (cannot happen when partitioning used the bed)
  slice_failed,     // the slicer failed on a plate (the message names the plate and the reason)
  unwritable,       // the output folder cannot be written or put in place
  cancelled,        // the progress callback asked to stop
  invalid_mesh,     // the model is not a closed oriented manifold
  no_first_layer,   // a part touches the bed so little that even trimming its base leaves no first layer
};

const std::error_category& prepare_category() noexcept;
std::error_code make_error_code(PrepareErrc e) noexcept;

struct PrepareOptions {
  std::string source;                     // the model's name, for messages and job.json
  std::optional<double> theta_crit_deg;   // absent: the profile's
  int cut_budget = 0;                     // 0: the partition's default
  std::uint64_t seed = 1;
  // Partitions tried (seeds seed, seed + 1, …) until every plate is support-free; the first such job
  // is kept, else the one with the shortest longest unsupported run.
  int attempts = 3;
  int threads = 0;                        // partition search threads; 0: every core
  double gap = 5.0;                       // mm between parts on a plate
  double edge_margin = 2.0;               // mm kept clear at the bed's edges
  bool compare_supported = true;          // also slice the whole model with support
  std::chrono::milliseconds slice_timeout = std::chrono::minutes(10);  // per slicer run
  std::filesystem::path slicer_executable;  // empty: the profile's slicer on PATH
  // Fraction of the whole job in [0, 1] and the stage; returning false cancels (nothing is written).
  core::ProgressCallback progress;
};

// The toolpath analyser's verdict on a plate. Its violations are runs along single segments;
// runs that meet on one layer are joined, and a joined run no longer than bridge_mm (three extrusion
// widths) is held by supported extrusion on both sides or is a speck on a thin feature's edge
// (docs/PREPARE.md). The plate is support-free when no joined run is longer.
struct PlateCheck {
  double theta_crit_deg = 0.0;
  double tolerance_mm = 0.0;      // the analyser's per-layer offset tolerance
  double bridge_mm = 0.0;
  double checked_mm = 0.0;
  double unsupported_mm = 0.0;    // every violating run, short ones included
  int violations = 0;             // the analyser's runs
  double longest_run_mm = 0.0;    // after joining
  int runs_beyond_bridge = 0;
  double worst_angle_deg = 0.0;
  bool support_free() const { return runs_beyond_bridge == 0; }
};

struct PreparedPart {
  std::string file;        // part-NNN.stl, in its print pose
  double volume_mm3 = 0.0;
  double overhang_area_mm2 = 0.0;  // faces beyond θcrit in its print pose (0 with the strict check)
  // Sliced with this much of its base cut off (a part resting on a point or an edge has no first
  // layer otherwise); 0 for most parts. The part file keeps the whole part.
  double base_trim_mm = 0.0;
  // Left out: a crumb under 1 mm³ with no printable base (docs/PREPARE.md); then no placement.
  bool skipped = false;
  Eigen::Matrix4d to_print = Eigen::Matrix4d::Identity();  // model coordinates to print pose
  core::Vec3 build_direction = core::Vec3::UnitZ();       // in model coordinates
  Placement placement;     // on its plate: rotate about z, then translate
  // Sharp ridges leaning beyond θcrit in its print pose (core::PrintabilityReport::unsupported_ridges):
  // Always 0 from prepare's strict partition; kept in job.json as a check of the posed parts.
  int ridges = 0;
};

struct PreparedPlate {
  std::string file;                     // plate-N.gcode
  std::vector<int> parts;               // indices into PreparedJob::parts
  double fill_ratio = 0.0;
  std::optional<double> print_time_s;   // the slicer's estimate
  double filament_mm = 0.0;
  PlateCheck check;
};

// The unpartitioned model, printed in one piece with support in its best orientation.
struct SupportedBaseline {
  core::Vec3 build_direction = core::Vec3::UnitZ();  // in the model's coordinates
  bool printable_without_support = false;
  // Faces of the model in that orientation beyond θcrit (they need support under them) and the
  // model's whole surface.
  double support_contact_area_mm2 = 0.0;
  double surface_area_mm2 = 0.0;
  std::string file;                     // supported.gcode
  std::optional<double> print_time_s;
  double filament_mm = 0.0;
  std::string error;                    // why it could not be sliced (then no file), else empty
};

// One partition seed's outcome: its parts and the plates' verdict, or why it failed (no partition, or
// a part without a first layer).
struct PrepareAttempt {
  std::uint64_t seed = 0;
  int parts = 0;
  bool support_free = false;
  double longest_run_mm = 0.0;  // the longest joined unsupported run over its plates
  std::string error;            // empty unless it failed
};

struct PreparedJob {
  std::filesystem::path folder;
  std::uint64_t seed = 0;              // the partition seed of the job kept
  std::vector<PrepareAttempt> attempts;
  double theta_crit_deg = 0.0;
  std::vector<PreparedPart> parts;
  std::vector<PreparedPlate> plates;
  std::optional<double> print_time_s;  // sum over plates; absent when a plate has no estimate
  double filament_mm = 0.0;
  double filament_cm3 = 0.0;
  bool support_free = false;           // every plate's check found nothing beyond θcrit
  int cuts = 0;
  double partition_seconds = 0.0;
  std::optional<SupportedBaseline> supported;  // when compare_supported
};

// What a part's base must give the profile's slicer for a first layer: islands 1.5 extrusion widths
// thick in the first layer's middle, after trimming at most 10 layers off (docs/PREPARE.md, "Bases").
// prepare partitions with this rule and trims each part's base by core::first_layer_trim.
core::FirstLayerRule first_layer_rule(const PrinterProfile& profile);

// `mesh` in millimetres. Writes `out_dir` (replacing an earlier prepare output there, never
// anything else) only when every step succeeded.
Result<PreparedJob> prepare_job(const core::Mesh& mesh, const PrinterProfile& profile,
                                const std::filesystem::path& out_dir, const PrepareOptions& options);

}  // namespace splitprint::printer

template <>
struct std::is_error_code_enum<splitprint::printer::PrepareErrc> : std::true_type {};

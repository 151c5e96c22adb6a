#pragma once
// What a G-code file makes the printer do: its extruded segments, layer by layer, and how far each
// one overhangs the material of the layer below. Independent of any mesh: it checks the toolpath
// the printer will really follow (docs/PREPARE.md explains the measure and its tolerance).

#include <splitprint/core/progress.hpp>
#include <splitprint/printer/errors.hpp>

#include <filesystem>
#include <istream>
#include <optional>
#include <string>
#include <vector>

namespace splitprint::printer {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
};

// A straight extruding move at its layer's height (arcs arrive here already split into chords).
struct ExtrudedSegment {
  Point2 from;
  Point2 to;
};

struct ToolpathLayer {
  double z = 0.0;
  std::vector<ExtrudedSegment> segments;
};

struct Extents {
  double min_x = 0.0, min_y = 0.0, min_z = 0.0;
  double max_x = 0.0, max_y = 0.0, max_z = 0.0;
};

struct Toolpath {
  std::vector<ToolpathLayer> layers;  // by increasing z, only heights where something is extruded
  double filament_length = 0.0;       // mm of filament pushed by extruding moves (retractions cancel out)
  double extruded_path_length = 0.0;  // mm of nozzle path while extruding
  std::optional<Extents> extruded_extents;  // of every extruded segment; absent when nothing is extruded
  std::optional<double> extrusion_width;    // as the slicer's header comments state it, when they do
  std::optional<double> last_time_elapsed;  // CuraEngine's last `;TIME_ELAPSED:` comment, seconds
};

// Follows every move: G0/G1, arcs G2/G3 (I/J or R), G90/G91, M82/M83, G92, G20/G21, G28. A line
// that cannot be parsed is an error naming the source and the line number.
Result<Toolpath> parse_toolpath(std::istream& in, const std::string& source_name);
Result<Toolpath> read_toolpath(const std::filesystem::path& file);

struct OverhangOptions {
  double theta_crit_deg = 135.0;
  double extrusion_width = 0.0;  // mm; 0 takes the toolpath's stated width, else 0.45
  double tolerance = -1.0;       // mm of extra offset allowed per layer; negative means width / 4
};

// A run of consecutive unsupported points along one extruded segment.
struct OverhangViolation {
  int layer = 0;  // index into Toolpath::layers
  double z = 0.0;
  Point2 from;
  Point2 to;
  double length = 0.0;           // mm
  double worst_offset = 0.0;     // mm, largest centreline offset from the material below
  double worst_angle_deg = 0.0;  // from vertical, atan(offset / layer height)
};

struct LayerOverhang {
  int layer = 0;
  double z = 0.0;
  double unsupported_length = 0.0;
};

struct OverhangReport {
  double theta_crit_deg = 0.0;
  double extrusion_width = 0.0;
  double tolerance = 0.0;
  double extruded_length = 0.0;     // mm checked (the first layer rests on the bed)
  double unsupported_length = 0.0;  // mm beyond what θcrit allows
  double worst_angle_deg = 0.0;     // over every checked point, supported or not
  std::vector<LayerOverhang> layers;          // only layers with unsupported extrusion
  std::vector<OverhangViolation> violations;  // longest first
  bool support_free() const { return violations.empty(); }
};

// For every point along every extruded segment above the first layer: its offset c from the lower
// layer's material (0 inside it; the lower region includes what its perimeters enclose, so sparse
// infill counts as support) and the angle atan(c / layer height). A point violates when
// c > layer height · tan(θcrit − 90°) + tolerance.
OverhangReport analyse_overhangs(const Toolpath& toolpath, const OverhangOptions& options,
                                 const core::ProgressCallback& progress = {});

}  // namespace splitprint::printer

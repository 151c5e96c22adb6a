// `splitprint analyze FILE.gcode --theta DEG [--json]`: the toolpath overhang check.

#include "commands.hpp"

#include <splitprint/printer/toolpath.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>

namespace splitprint::cli {
namespace {

struct AnalyzeOptions {
  std::string file;
  double theta_crit_deg = 135.0;
  double extrusion_width = 0.0;
  double tolerance = -1.0;
  bool json = false;
  int shown = 10;
};

nlohmann::json report_json(const std::string& file, const printer::Toolpath& path,
                           const printer::OverhangReport& r) {
  nlohmann::json layers = nlohmann::json::array();
  for (const auto& l : r.layers) layers.push_back({{"layer", l.layer}, {"z", l.z}, {"unsupported_mm", l.unsupported_length}});
  nlohmann::json violations = nlohmann::json::array();
  for (const auto& v : r.violations)
    violations.push_back({{"layer", v.layer},
                          {"z", v.z},
                          {"from", {v.from.x, v.from.y}},
                          {"to", {v.to.x, v.to.y}},
                          {"length_mm", v.length},
                          {"worst_offset_mm", v.worst_offset},
                          {"worst_angle_deg", v.worst_angle_deg}});
  return {{"file", file},
          {"theta_crit_deg", r.theta_crit_deg},
          {"extrusion_width_mm", r.extrusion_width},
          {"tolerance_mm", r.tolerance},
          {"layers", path.layers.size()},
          {"filament_mm", path.filament_length},
          {"extruded_mm", path.extruded_path_length},
          {"checked_mm", r.extruded_length},
          {"unsupported_mm", r.unsupported_length},
          {"worst_angle_deg", r.worst_angle_deg},
          {"support_free", r.support_free()},
          {"layers_with_overhangs", layers},
          {"violations", violations}};
}

void print_text(const AnalyzeOptions& o, const printer::Toolpath& path, const printer::OverhangReport& r) {
  std::printf("%s: %zu layers, %.1f mm extruded (%.1f mm of filament)\n", o.file.c_str(), path.layers.size(),
              path.extruded_path_length, path.filament_length);
  std::printf("theta_crit %.1f deg, extrusion width %.3f mm, tolerance %.3f mm per layer\n", r.theta_crit_deg,
              r.extrusion_width, r.tolerance);
  if (r.support_free()) {
    std::printf("support-free: no extrusion overhangs beyond theta_crit (worst %.1f deg from vertical)\n",
                r.worst_angle_deg);
    return;
  }
  std::printf("OVERHANGS: %.1f mm unsupported (%.2f%% of %.1f mm checked) in %zu runs on %zu layers\n",
              r.unsupported_length, 100.0 * r.unsupported_length / r.extruded_length, r.extruded_length,
              r.violations.size(), r.layers.size());
  const std::size_t shown = std::min<std::size_t>(r.violations.size(), static_cast<std::size_t>(std::max(0, o.shown)));
  if (shown > 0) std::printf("longest %zu:\n", shown);
  for (std::size_t i = 0; i < shown; ++i) {
    const auto& v = r.violations[i];
    std::printf("  layer %d z %.2f  (%.2f, %.2f) -> (%.2f, %.2f)  %.2f mm, offset %.2f mm, %.0f deg\n", v.layer, v.z,
                v.from.x, v.from.y, v.to.x, v.to.y, v.length, v.worst_offset, v.worst_angle_deg);
  }
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto options = std::make_shared<AnalyzeOptions>();
  CLI::App* cmd = app.add_subcommand("analyze", "Check a G-code file's extrusions for overhangs beyond theta_crit");
  cmd->add_option("file", options->file, "G-code file")->required();
  cmd->add_option("--theta", options->theta_crit_deg, "critical protrusion angle in degrees (135 = 45 deg overhang)")
      ->check(CLI::Range(90.0, 180.0));
  cmd->add_option("--width", options->extrusion_width, "extrusion width in mm (default: from the file, else 0.45)")
      ->check(positive_number());
  cmd->add_option("--tolerance", options->tolerance, "extra offset allowed per layer in mm (default: width / 4)")
      ->check(non_negative_number());
  cmd->add_option("--show", options->shown, "violations listed in the text report")->check(non_negative_number());
  cmd->add_flag("--json", options->json, "print the full report as JSON");
  cmd->callback([options] {
    const auto path = printer::read_toolpath(options->file);
    if (!path) throw CommandFailed(path.error().message, 2);
    const auto report = printer::analyse_overhangs(
        *path, {options->theta_crit_deg, options->extrusion_width, options->tolerance});
    if (options->json)
      std::cout << report_json(options->file, *path, report).dump(2) << "\n";
    else
      print_text(*options, *path, report);
  });
}

}  // namespace splitprint::cli

// `splitprint check MODEL --theta DEG [--up X,Y,Z] [--orient] [--bed X,Y,Z] [--tolerance strict|paper]
// [--json]`: validates the model and reports whether it prints without support (the paper's CPA and
// SF conditions), optionally searching for a build direction that makes it so; with --bed, also
// whether its print pose fits that build volume (and the search takes only poses that fit).

#include "commands.hpp"
#include "model_options.hpp"

#include <splitprint/core/orientation.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/printability.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace splitprint::cli {
namespace {

// Distinct from the read (2) and invalid-mesh (3) exits, so scripts can tell "bad file" from "needs
// cutting".
constexpr int kNotPrintableExit = 4;

struct CheckCommand {
  ModelOptions model;
  double theta_crit_deg = 0.0;
  std::vector<double> up{0.0, 0.0, 1.0};
  bool orient = false;
  std::string bed;  // empty: the build volume is not judged
  std::string tolerance = "strict";
  bool json = false;
};

// The model's size in its print pose along a direction, and whether that fits the build volume.
struct Fit {
  core::Vec3 posed_size;
  bool fits = false;
};

Fit fit_along(const core::Mesh& mesh, const core::Vec3& direction, const core::BuildVolume& bed) {
  core::Mesh posed = mesh;
  const Eigen::Matrix4d pose = core::print_pose(mesh, direction, bed);
  core::transform(posed, pose.topLeftCorner<3, 3>(), pose.topRightCorner<3, 1>());
  return {core::bounding_box(posed).extent(), core::fits_build_volume(posed, bed)};
}

nlohmann::json vec_json(const core::Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json fit_json(const Fit& f) { return {{"fits", f.fits}, {"posed_size_mm", vec_json(f.posed_size)}}; }

void print_fit(const Fit& f, const core::BuildVolume& bed) {
  std::printf("  build volume %g x %g x %g mm: print pose %.4g x %.4g x %.4g mm, %s\n", bed.x, bed.y, bed.z,
              f.posed_size.x(), f.posed_size.y(), f.posed_size.z(), f.fits ? "fits" : "DOES NOT FIT");
}

nlohmann::json report_json(const core::PrintabilityReport& r) {
  return {{"printable", r.printable},
          {"overhang_faces", r.overhang_faces.size()},
          {"overhang_area_mm2", r.overhang_area},
          {"worst_angle_deg", r.worst_angle_deg},
          {"unsupported_vertices", r.unsupported_vertices.size()},
          {"unsupported_edges", r.unsupported_edges.size()},
          {"unsupported_ridges", r.unsupported_ridges.size()},
          {"weighted_violation_area_mm2", r.weighted_violation_area}};
}

nlohmann::json validation_json(const LoadedModel& m) {
  const auto& v = m.report;
  return {{"vertices", v.vertices},   {"triangles", v.triangles},
          {"components", v.components}, {"volume_mm3", v.signed_volume * m.scale * m.scale * m.scale},
          {"problems", v.problems()}, {"repairs", m.repairs}};
}

void print_report(const core::PrintabilityReport& r) {
  std::printf("  %s\n", r.printable ? "PRINTABLE without support" : "NOT PRINTABLE without support");
  std::printf("  CPA: %zu faces beyond theta_crit, %.4g mm2 (worst face at %.2f deg from the build direction)\n",
              r.overhang_faces.size(), r.overhang_area, r.worst_angle_deg);
  std::printf("  SF: %zu unsupported vertices, %zu unsupported edges\n", r.unsupported_vertices.size(),
              r.unsupported_edges.size());
  std::printf("  ridges: %zu sharp edges leaning beyond theta_crit (strict tolerance only)\n",
              r.unsupported_ridges.size());
  std::printf("  weighted violation area %.4g mm2 (1 x overhangs + 100 x faces at unsupported minima)\n",
              r.weighted_violation_area);
}

void print_direction(const char* what, const core::Vec3& d) {
  std::printf("%s (%.6g, %.6g, %.6g)\n", what, d.x() + 0.0, d.y() + 0.0, d.z() + 0.0);  // no "-0"
}

void run(const CheckCommand& command) {
  if (!(command.theta_crit_deg > 0.0 && command.theta_crit_deg <= 180.0)) {
    throw CommandFailed("--theta must be an angle in (0, 180] degrees");
  }
  if (command.tolerance != "strict" && command.tolerance != "paper") {
    throw CommandFailed("--tolerance must be strict or paper, not \"" + command.tolerance + "\"");
  }
  const core::Vec3 up(command.up[0], command.up[1], command.up[2]);
  if (!(up.allFinite() && up.norm() > 0.0)) throw CommandFailed("--up must be a non-zero direction X,Y,Z");

  const LoadedModel loaded = command.model.load();
  const core::Mesh& mesh = loaded.mesh;
  const core::PrintabilityTolerance tolerance =
      command.tolerance == "paper" ? core::PrintabilityTolerance::paper(core::bounding_box(mesh).longest_side())
                                   : core::PrintabilityTolerance::strict();

  const std::optional<core::BuildVolume> bed =
      command.bed.empty() ? std::nullopt : std::optional<core::BuildVolume>(parse_bed(command.bed));

  const core::Vec3 given_direction = up.normalized();
  const core::PrintabilityReport given =
      core::check_printable(mesh, core::bed_plane(mesh, up), command.theta_crit_deg, tolerance);
  const std::optional<Fit> given_fit = bed ? std::optional<Fit>(fit_along(mesh, given_direction, *bed)) : std::nullopt;
  std::optional<core::OrientationResult> search;
  std::optional<Fit> search_fit;
  if (command.orient) {
    core::OrientationOptions options;
    options.tolerance = tolerance;
    if (bed) options.accept = [&](const core::Vec3& d) { return fit_along(mesh, d, *bed).fits; };
    search = core::find_build_direction(mesh, command.theta_crit_deg, options);
    if (bed) search_fit = fit_along(mesh, search->build_direction, *bed);
  }
  const bool printable =
      search ? search->printable : given.printable && (!given_fit || given_fit->fits);
  // Prints some way, but no such pose fits: the search names the first it turned down.
  const std::optional<core::Vec3> too_large = search && !search->printable ? search->turned_down : std::nullopt;

  if (command.json) {
    nlohmann::json out{{"file", command.model.model},
                       {"scale", loaded.scale},
                       {"validation", validation_json(loaded)},
                       {"theta_crit_deg", command.theta_crit_deg},
                       {"tolerance", command.tolerance},
                       {"build_direction", vec_json(given_direction)},
                       {"report", report_json(given)},
                       {"printable", printable}};
    if (bed) {
      out["bed_mm"] = {bed->x, bed->y, bed->z};
      out["fit"] = fit_json(*given_fit);
    }
    if (search) {
      out["orientation"] = {{"found", search->printable},
                            {"candidates_tried", search->candidates_tried},
                            {"full_checks", search->full_checks},
                            {"build_direction", vec_json(search->build_direction)},
                            {"report", report_json(search->report)}};
      if (bed) out["orientation"]["fit"] = fit_json(*search_fit);
      if (too_large) out["orientation"]["printable_but_too_large_along"] = vec_json(*too_large);
    }
    std::cout << out.dump(1) << "\n";
  } else {
    const auto& v = loaded.report;
    std::printf("%s: valid, %zu vertices, %zu triangles, %zu component%s, volume %.6g mm3", command.model.model.c_str(),
                v.vertices, v.triangles, v.components, v.components == 1 ? "" : "s",
                v.signed_volume * loaded.scale * loaded.scale * loaded.scale);
    if (loaded.scale != 1.0) std::printf(" (scaled by %.6g)", loaded.scale);
    std::printf("\n");
    for (const std::string& p : v.problems()) std::printf("  note: %s\n", p.c_str());
    std::printf("theta_crit %.4g deg, %s tolerance\n", command.theta_crit_deg, command.tolerance.c_str());
    print_direction("build direction", given_direction);
    print_report(given);
    if (bed) print_fit(*given_fit, *bed);
    if (search) {
      std::printf("orientation search: %d directions tried, %d fully checked\n", search->candidates_tried,
                  search->full_checks);
      print_direction(search->printable ? "printable along" : "no printable direction found; least violating",
                      search->build_direction);
      print_report(search->report);
      if (bed) print_fit(*search_fit, *bed);
      if (too_large) print_direction("prints without support, but in no pose that fits the build volume, along", *too_large);
    }
  }
  std::fflush(stdout);
  if (!printable) {
    std::string reason;
    if (too_large) {
      reason = " does not fit the build volume in any pose that prints without support";
    } else if (!search && given.printable) {
      reason = " does not fit the build volume along the given build direction";
    } else {
      reason = " does not print without support at theta " + std::to_string(command.theta_crit_deg) +
               (command.orient ? " in any direction tried" : " along the given build direction");
    }
    throw CommandFailed(command.model.model + reason, kNotPrintableExit);
  }
}

}  // namespace

void add_check_command(CLI::App& app) {
  auto command = std::make_shared<CheckCommand>();
  CLI::App* sub = app.add_subcommand(
      "check", "Validate a model and check that it prints without support (exit 4 when it does not)");
  command->model.add_to(*sub);
  sub->add_option("--theta", command->theta_crit_deg, "Critical protrusion angle θcrit in degrees (e.g. 150)")
      ->required()
      ->type_name("DEG");
  sub->add_option("--up", command->up, "Build direction X,Y,Z (default 0,0,1)")
      ->delimiter(',')
      ->expected(3)
      ->type_name("X,Y,Z");
  sub->add_flag("--orient", command->orient,
                "Also search for a build direction that makes the model printable (exit status follows it)");
  sub->add_option("--bed", command->bed,
                  "Build volume X,Y,Z in mm: also judge whether the print pose fits it (and --orient takes only "
                  "poses that fit)")
      ->type_name("X,Y,Z");
  sub->add_option("--tolerance", command->tolerance,
                  "strict (numerical tolerances only) or paper (the authors' implementation: faces within 1% of "
                  "the longest side above the bed exempt, a small weighted overhang area allowed)")
      ->type_name("strict|paper");
  sub->add_flag("--json", command->json, "Print the result as JSON");
  sub->callback([command] { run(*command); });
}

}  // namespace splitprint::cli

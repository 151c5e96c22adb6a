#include <splitprint/printer/prepare_job.hpp>

#include <splitprint/core/errors.hpp>
#include <splitprint/core/first_layer.hpp>
#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/orientation.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/staged_folder.hpp>
#include <splitprint/printer/slicer.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>

namespace splitprint::printer {
namespace {

namespace fs = std::filesystem;

class PrepareCategory : public std::error_category {
 public:
  const char* name() const noexcept override { return "splitprint.prepare"; }
  std::string message(int value) const override {
    switch (static_cast<PrepareErrc>(value)) {
      case PrepareErrc::bad_request: return "invalid prepare request";
      case PrepareErrc::no_partition: return "no support-free partition found";
      case PrepareErrc::layout_failed: return "a part fits no plate";
      case PrepareErrc::slice_failed: return "slicing a plate failed";
      case PrepareErrc::unwritable: return "the job folder cannot be written";
      case PrepareErrc::cancelled: return "cancelled";
      case PrepareErrc::invalid_mesh: return "the model is not a closed manifold";
      case PrepareErrc::no_first_layer: return "a part's base is too small for a first layer";
    }
    return "unknown prepare error";
  }
};

Error prepare_error(PrepareErrc e, std::string message) { return Error{make_error_code(e), std::move(message)}; }

// Thrown inside the job to end it with an Error; the entry point turns it into a Result.
struct JobFailed {
  Error error;
};

// Maps each stage's own progress onto the whole job's [0, 1]; a false answer cancels.
class JobProgress {
 public:
  explicit JobProgress(const core::ProgressCallback& callback) : callback_(callback) {}

  void at(double fraction, std::string_view stage) const {
    if (callback_ && !callback_(fraction, stage)) throw core::Cancelled();
  }
  core::ProgressCallback span(double begin, double end) const {
    return [this, begin, end](double fraction, std::string_view stage) {
      return !callback_ || callback_(fraction < 0 ? -1.0 : begin + (end - begin) * fraction, stage);
    };
  }

 private:
  const core::ProgressCallback& callback_;
};

// An unsupported run this many extrusion widths long or shorter counts as bridged (docs/PREPARE.md).
constexpr double bridgeable_run_widths = 3.0;

constexpr double supported_share = 0.15;         // the comparison slice at the end of the job's progress
constexpr double attempt_partition_share = 0.6;  // of an attempt's progress: the rest is slicing

std::string numbered(const char* pattern, std::size_t n) {
  char name[48];
  std::snprintf(name, sizeof name, pattern, n);
  return name;
}

Footprint footprint_of(const core::Mesh& mesh, std::string name) {
  Footprint footprint{std::move(name), {}};
  footprint.outline.reserve(mesh.n_vertices());
  for (const auto v : mesh.vertices()) footprint.outline.push_back({mesh.point(v).x(), mesh.point(v).y()});
  return footprint;
}

core::Mesh placed(core::Mesh mesh, const Placement& placement) {
  const double a = placement.rotation_deg * std::numbers::pi / 180.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  rotation << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  core::transform(mesh, rotation, {placement.dx, placement.dy, 0.0});
  return mesh;
}

// A part without a first layer is left out when it is a crumb below this volume (a sliver the
// partition left behind: nothing a printer could make); a larger one is an error.
constexpr double max_skipped_volume_mm3 = 1.0;

// A part that touches the bed at a point, an edge or a sliver has no first layer the slicer
// extrudes: PrusaSlicer then refuses the plate, or drops the thin first island and prints the next
// layers in the air. The partition stands or cuts parts so that at most max_base_trim_layers layers
// of the base must go (trimmed() below) for every island of the first layer's section to be
// min_base_thickness extrusion widths thick.
constexpr int max_base_trim_layers = 10;
constexpr double min_base_thickness = 1.5;

}  // namespace

core::FirstLayerRule first_layer_rule(const PrinterProfile& profile) {
  core::FirstLayerRule rule;
  rule.min_thickness = min_base_thickness * 1.125 * profile.nozzle_diameter;  // PrusaSlicer's default width
  rule.probe_height = profile.layer_height / 2.0;
  rule.max_trim = max_base_trim_layers * profile.layer_height;
  rule.step = profile.layer_height / 10.0;
  return rule;
}

namespace {

// prepare partitions strictly, and the search judges pieces at θcrit − 0.01°, so this is 0 (a check
// of each posed part at θcrit itself) unless no partition free of ridges was found and the search
// fell back to faces and vertices (core::RidgeRule::prefer); the toolpath check then judges them.
int ridge_count(const core::Mesh& posed, double theta_crit_deg) {
  const core::Plane bed{core::Vec3::UnitZ(), 0.0};
  return static_cast<int>(core::check_printable(posed, bed, theta_crit_deg).unsupported_ridges.size());
}

// The part with its lowest `trim` mm cut away, lowered back onto the bed (it may fall apart into
// several pieces, one per foot).
std::vector<core::Mesh> trimmed(const core::Mesh& mesh, double trim) {
  if (trim <= 0.0) return {mesh};
  std::vector<core::Mesh> pieces = core::plane_cut(mesh, core::Plane{core::Vec3::UnitZ(), trim}).above;
  for (core::Mesh& piece : pieces) core::transform(piece, Eigen::Matrix3d::Identity(), {0.0, 0.0, -trim});
  return pieces;
}

LayoutOptions layout_options(const PrinterProfile& profile, const PrepareOptions& options) {
  return {profile.bed_x, profile.bed_y, options.gap, options.edge_margin};
}

// Lengths of the unsupported runs after joining those on one layer whose ends meet (within half an
// extrusion width): the analyser reports a run per straight segment, and a curve is many segments.
std::vector<double> joined_run_lengths(const std::vector<OverhangViolation>& violations, double width) {
  std::vector<int> root(violations.size());
  for (std::size_t i = 0; i < root.size(); ++i) root[i] = static_cast<int>(i);
  const auto find = [&](int i) {
    while (root[i] != i) i = root[i] = root[root[i]];
    return i;
  };
  const auto near = [&](const Point2& a, const Point2& b) { return std::hypot(a.x - b.x, a.y - b.y) <= width / 2.0; };
  for (std::size_t i = 0; i < violations.size(); ++i) {
    for (std::size_t j = i + 1; j < violations.size(); ++j) {
      const OverhangViolation& a = violations[i];
      const OverhangViolation& b = violations[j];
      if (a.layer != b.layer) continue;
      if (near(a.from, b.from) || near(a.from, b.to) || near(a.to, b.from) || near(a.to, b.to))
        root[find(static_cast<int>(i))] = find(static_cast<int>(j));
    }
  }
  std::vector<double> length(violations.size(), 0.0);
  for (std::size_t i = 0; i < violations.size(); ++i) length[find(static_cast<int>(i))] += violations[i].length;
  std::vector<double> runs;
  for (std::size_t i = 0; i < violations.size(); ++i)
    if (find(static_cast<int>(i)) == static_cast<int>(i)) runs.push_back(length[i]);
  return runs;
}

PlateCheck check_plate(const Toolpath& toolpath, double theta_crit_deg, const core::ProgressCallback& progress) {
  const OverhangReport report = analyse_overhangs(toolpath, {theta_crit_deg, 0.0, -1.0}, progress);
  PlateCheck check;
  check.theta_crit_deg = report.theta_crit_deg;
  check.tolerance_mm = report.tolerance;
  check.bridge_mm = bridgeable_run_widths * report.extrusion_width;
  check.checked_mm = report.extruded_length;
  check.unsupported_mm = report.unsupported_length;
  check.violations = static_cast<int>(report.violations.size());
  check.worst_angle_deg = report.worst_angle_deg;
  for (const double run : joined_run_lengths(report.violations, report.extrusion_width)) {
    check.longest_run_mm = std::max(check.longest_run_mm, run);
    if (run > check.bridge_mm) ++check.runs_beyond_bridge;
  }
  return check;
}

// Slices the meshes (already in bed coordinates) into folder/gcode_name; the STL files go to
// `scratch` and are removed afterwards.
Result<SliceResult> slice_meshes(const std::vector<core::Mesh>& meshes, const PrinterProfile& profile,
                                 const PrepareOptions& options, const fs::path& scratch, const fs::path& gcode,
                                 bool supports) {
  SliceRequest request;
  request.output = gcode;
  request.supports = supports;
  request.timeout = options.slice_timeout;
  request.executable = options.slicer_executable;
  const std::string stem = gcode.stem().string();
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    request.models.push_back(scratch / (stem + numbered("-%03zu.stl", i)));
    core::write_stl_binary(request.models.back(), meshes[i]);
  }
  Result<SliceResult> result = slice(profile, request);
  std::error_code ignored;
  for (const auto& model : request.models) fs::remove(model, ignored);
  return result;
}

core::PartitionResult partition(const core::Mesh& mesh, const PrinterProfile& profile, const PrepareOptions& options,
                                std::uint64_t seed, double theta_crit_deg, const JobProgress& progress) {
  core::PartitionOptions partition_options;
  partition_options.theta_crit_deg = theta_crit_deg;
  partition_options.cut_budget = options.cut_budget;
  partition_options.seed = seed;
  partition_options.threads = options.threads;
  // Parts must fit inside the bed's margins, where the layout may put them.
  partition_options.bed = {profile.bed_x - 2.0 * options.edge_margin, profile.bed_y - 2.0 * options.edge_margin,
                           profile.build_height};
  partition_options.first_layer = first_layer_rule(profile);
  // With the union, octopus at 80 mm (150°) left a 1.5 mm³ part too small for a first layer on
  // each of seeds 1-3 (session 8); the single planes give none.
  partition_options.unite_sub_parts = false;
  partition_options.progress = progress.span(0.0, attempt_partition_share);
  core::PartitionResult result = core::partition_mesh(mesh, partition_options);
  if (!result.found()) {
    throw JobFailed{prepare_error(PrepareErrc::no_partition,
                                  core::no_partition_message(options.source, theta_crit_deg, result) +
                                      " (try a larger cut budget or another seed)")};
  }
  return result;
}

// The surface support holds up: the faces beyond θcrit, and the faces around unsupported local
// minima (a support tower props those up too), each counted once.
double support_contact_area(const core::Mesh& mesh, const core::PrintabilityReport& report) {
  std::vector<char> touched(mesh.n_faces(), 0);
  for (const auto f : report.overhang_faces) touched[static_cast<std::size_t>(f.idx())] = 1;
  for (const auto v : report.unsupported_vertices) {
    for (const auto f : mesh.vf_range(v)) touched[static_cast<std::size_t>(f.idx())] = 1;
  }
  for (const auto e : report.unsupported_edges) {
    for (int side = 0; side < 2; ++side) {
      const auto f = mesh.face_handle(mesh.halfedge_handle(e, side));
      if (f.is_valid()) touched[static_cast<std::size_t>(f.idx())] = 1;
    }
  }
  double area = 0.0;
  for (const auto f : mesh.faces()) {
    if (touched[static_cast<std::size_t>(f.idx())]) area += core::face_area(mesh, f);
  }
  return area;
}

SupportedBaseline slice_supported(const core::Mesh& mesh, const PrinterProfile& profile, const PrepareOptions& options,
                                  double theta_crit_deg, const fs::path& folder, const fs::path& scratch) {
  SupportedBaseline baseline;
  const core::OrientationResult best = core::find_build_direction(mesh, theta_crit_deg);
  baseline.build_direction = best.build_direction;
  baseline.printable_without_support = best.printable;
  baseline.support_contact_area_mm2 = support_contact_area(mesh, best.report);
  baseline.surface_area_mm2 = core::surface_area(mesh);

  core::Mesh posed = mesh;
  const Eigen::Matrix4d pose =
      core::print_pose(mesh, best.build_direction, {profile.bed_x, profile.bed_y, profile.build_height});
  core::transform(posed, pose.topLeftCorner<3, 3>(), pose.topRightCorner<3, 1>());
  // Centred on the bed: support reaches beyond the model's footprint.
  const core::BoundingBox box = core::bounding_box(posed);
  if (box.extent().x() > profile.bed_x - 2.0 * options.edge_margin ||
      box.extent().y() > profile.bed_y - 2.0 * options.edge_margin || box.extent().z() > profile.build_height) {
    baseline.error = "the whole model does not fit the build volume in its best orientation";
    return baseline;
  }
  const core::Vec3 centre{profile.bed_x / 2.0, profile.bed_y / 2.0, 0.0};
  const core::Vec3 footprint_centre{(box.min.x() + box.max.x()) / 2.0, (box.min.y() + box.max.y()) / 2.0, box.min.z()};
  core::transform(posed, Eigen::Matrix3d::Identity(), centre - footprint_centre);
  const Result<SliceResult> sliced =
      slice_meshes({posed}, profile, options, scratch, folder / "supported.gcode", true);
  if (!sliced) {
    baseline.error = sliced.error().message;
    return baseline;
  }
  baseline.file = "supported.gcode";
  baseline.print_time_s = sliced->print_time_s;
  baseline.filament_mm = sliced->filament_mm;
  return baseline;
}

nlohmann::json optional_json(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

nlohmann::json vector_json(const core::Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json job_json(const PreparedJob& job, const PrinterProfile& profile, const PrepareOptions& options) {
  nlohmann::json parts = nlohmann::json::array();
  for (const PreparedPart& part : job.parts) {
    nlohmann::json to_print = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) to_print.push_back({part.to_print(r, 0), part.to_print(r, 1), part.to_print(r, 2), part.to_print(r, 3)});
    parts.push_back({{"file", part.file},
                     {"volume_mm3", part.volume_mm3},
                     {"overhang_area_mm2", part.overhang_area_mm2},
                     {"base_trim_mm", part.base_trim_mm},
                     {"skipped", part.skipped},
                     {"ridges", part.ridges},
                     {"to_print", to_print},
                     {"build_direction", vector_json(part.build_direction)},
                     {"plate", part.skipped ? nlohmann::json(nullptr) : nlohmann::json(part.placement.plate)},
                     {"rotation_deg", part.placement.rotation_deg},
                     {"translation_mm", {part.placement.dx, part.placement.dy}}});
  }
  nlohmann::json plates = nlohmann::json::array();
  for (const PreparedPlate& plate : job.plates) {
    const PlateCheck& c = plate.check;
    plates.push_back({{"file", plate.file},
                      {"parts", plate.parts},
                      {"fill_ratio", plate.fill_ratio},
                      {"print_time_s", optional_json(plate.print_time_s)},
                      {"filament_mm", plate.filament_mm},
                      {"analysis",
                       {{"theta_crit_deg", c.theta_crit_deg},
                        {"tolerance_mm", c.tolerance_mm},
                        {"bridge_mm", c.bridge_mm},
                        {"checked_mm", c.checked_mm},
                        {"unsupported_mm", c.unsupported_mm},
                        {"violations", c.violations},
                        {"longest_run_mm", c.longest_run_mm},
                        {"runs_beyond_bridge", c.runs_beyond_bridge},
                        {"worst_angle_deg", c.worst_angle_deg},
                        {"support_free", c.support_free()}}}});
  }
  nlohmann::json json = {{"input", options.source},
                         {"profile", profile.name},
                         {"slicer", to_string(profile.slicer)},
                         {"theta_crit_deg", job.theta_crit_deg},
                         {"units", "mm"},
                         {"parts", parts},
                         {"plates", plates},
                         {"total",
                          {{"plates", job.plates.size()},
                           {"print_time_s", optional_json(job.print_time_s)},
                           {"filament_mm", job.filament_mm},
                           {"filament_cm3", job.filament_cm3},
                           {"support_free", job.support_free}}},
                         {"partition",
                          {{"cuts", job.cuts}, {"seconds", job.partition_seconds}, {"seed", job.seed}}}};
  json["attempts"] = nlohmann::json::array();
  for (const PrepareAttempt& a : job.attempts) {
    json["attempts"].push_back({{"seed", a.seed},
                                {"parts", a.parts},
                                {"support_free", a.support_free},
                                {"longest_run_mm", a.longest_run_mm},
                                {"error", a.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.error)}});
  }
  if (job.supported) {
    const SupportedBaseline& s = *job.supported;
    json["supported"] = {{"build_direction", vector_json(s.build_direction)},
                         {"printable_without_support", s.printable_without_support},
                         {"support_contact_area_mm2", s.support_contact_area_mm2},
                         {"surface_area_mm2", s.surface_area_mm2},
                         {"plates", s.file.empty() ? 0 : 1},
                         {"file", s.file.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.file)},
                         {"print_time_s", optional_json(s.print_time_s)},
                         {"filament_mm", s.filament_mm},
                         {"error", s.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.error)}};
  }
  return json;
}

void write_text_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw JobFailed{prepare_error(PrepareErrc::unwritable, "cannot write " + path.string())};
}

// One attempt: partition with `seed`, lay out, slice and check the plates, writing the parts and
// plates into `folder`.
PreparedJob build_attempt(const core::Mesh& mesh, const PrinterProfile& profile, const PrepareOptions& options,
                          std::uint64_t seed, double theta_crit_deg, const fs::path& folder, const JobProgress& progress) {
  PreparedJob job;
  job.theta_crit_deg = theta_crit_deg;
  job.seed = seed;
  const core::PartitionResult partitioned = partition(mesh, profile, options, seed, theta_crit_deg, progress);
  job.cuts = partitioned.cuts;
  job.partition_seconds = partitioned.seconds;

  const core::FirstLayerRule first_layer = first_layer_rule(profile);
  std::vector<Footprint> footprints;
  std::vector<int> printed;  // part index of each footprint
  for (std::size_t i = 0; i < partitioned.parts.size(); ++i) {
    const core::PartitionPart& part = partitioned.parts[i];
    const std::string file = numbered("part-%03zu.stl", i);
    core::write_stl_binary(folder / file, part.mesh);
    const std::optional<double> trim = core::first_layer_trim(part.mesh, first_layer);
    job.parts.push_back({file, part.volume, part.overhang_area, trim.value_or(0.0), !trim, part.to_print,
                         part.build_direction, {}, ridge_count(part.mesh, theta_crit_deg)});
    if (!trim && part.volume >= max_skipped_volume_mm3) {
      throw JobFailed{prepare_error(PrepareErrc::no_first_layer,
                                    file + " (" + std::to_string(part.volume) + " mm3) rests on the bed with too small a " +
                                        "base for a first layer, even " + std::to_string(max_base_trim_layers) +
                                        " layers up")};
    }
    if (!trim) continue;
    footprints.push_back(footprint_of(part.mesh, file));
    printed.push_back(static_cast<int>(i));
  }
  const Result<BedLayout> layout = layout_parts(footprints, layout_options(profile, options));
  if (!layout) throw JobFailed{prepare_error(PrepareErrc::layout_failed, layout.error().message)};
  for (std::size_t k = 0; k < printed.size(); ++k) job.parts[printed[k]].placement = layout->placements[k];

  const fs::path scratch = folder / ".slicer-input";
  fs::create_directory(scratch);
  const double plate_share = (1.0 - attempt_partition_share) / static_cast<double>(layout->plates.size());
  job.print_time_s = 0.0;
  for (std::size_t p = 0; p < layout->plates.size(); ++p) {
    const double begin = attempt_partition_share + plate_share * static_cast<double>(p);
    progress.at(begin, "slicing plate " + std::to_string(p));
    PreparedPlate plate{numbered("plate-%zu.gcode", p), {}, layout->plates[p].fill_ratio, {}, 0.0, {}};
    for (const int k : layout->plates[p].parts) plate.parts.push_back(printed[k]);
    std::vector<core::Mesh> meshes;
    for (const int part : plate.parts) {
      for (const core::Mesh& piece : trimmed(partitioned.parts[part].mesh, job.parts[part].base_trim_mm))
        meshes.push_back(placed(piece, job.parts[part].placement));
    }
    const Result<SliceResult> sliced = slice_meshes(meshes, profile, options, scratch, folder / plate.file, false);
    if (!sliced) throw JobFailed{prepare_error(PrepareErrc::slice_failed, plate.file + ": " + sliced.error().message)};
    plate.print_time_s = sliced->print_time_s;
    plate.filament_mm = sliced->filament_mm;
    plate.check = check_plate(sliced->toolpath, theta_crit_deg, progress.span(begin + 0.7 * plate_share, begin + plate_share));
    if (job.print_time_s && plate.print_time_s)
      *job.print_time_s += *plate.print_time_s;
    else
      job.print_time_s.reset();
    job.filament_mm += plate.filament_mm;
    job.plates.push_back(std::move(plate));
  }
  const double radius = profile.filament_diameter / 2.0;
  job.filament_cm3 = job.filament_mm * std::numbers::pi * radius * radius / 1000.0;
  job.support_free = true;
  for (const PreparedPlate& plate : job.plates) job.support_free = job.support_free && plate.check.support_free();
  fs::remove_all(scratch);
  return job;
}

double longest_run(const PreparedJob& job) {
  double longest = 0.0;
  for (const PreparedPlate& plate : job.plates) longest = std::max(longest, plate.check.longest_run_mm);
  return longest;
}

// The partition is randomised and a slicer's handling of thin features is not the mesh check's, so a
// job whose plates are not support-free (or whose partition failed) is tried again with the next
// seed, up to options.attempts. The first support-free job is kept, else the one whose longest
// unsupported run is shortest. Every step writes into `folder` (the staging folder).
PreparedJob build_job(const core::Mesh& mesh, const PrinterProfile& profile, const PrepareOptions& options,
                      double theta_crit_deg, const fs::path& folder, const JobProgress& progress) {
  const double attempts_end = 1.0 - (options.compare_supported ? supported_share : 0.0);
  std::vector<PrepareAttempt> tried;
  std::optional<PreparedJob> best;
  std::optional<JobFailed> last_failure;
  for (int k = 0; k < std::max(1, options.attempts) && !(best && best->support_free); ++k) {
    const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(k);
    const fs::path attempt_folder = folder / numbered(".attempt-%zu", static_cast<std::size_t>(k));
    fs::create_directory(attempt_folder);
    // Progress runs over the first attempt; retries hold it there and name their seed.
    const std::string retry = k == 0 ? "" : "seed " + std::to_string(seed) + ": ";
    const core::ProgressCallback attempt_callback = [&](double fraction, std::string_view stage) {
      const double overall = k == 0 ? fraction * attempts_end : attempts_end;
      return !options.progress || options.progress(fraction < 0 ? -1.0 : overall, retry + std::string(stage));
    };
    const JobProgress attempt_progress(attempt_callback);
    try {
      PreparedJob job = build_attempt(mesh, profile, options, seed, theta_crit_deg, attempt_folder, attempt_progress);
      const double longest = longest_run(job);
      tried.push_back({seed, static_cast<int>(job.parts.size()), job.support_free, longest, ""});
      if (!best || job.support_free || longest < longest_run(*best)) best = std::move(job);
    } catch (const JobFailed& failed) {
      // A seed without a partition or a first layer is worth retrying; any other failure (the
      // slicer, the disk) ends the retries, keeping an earlier job if there is one.
      const PrepareErrc code = static_cast<PrepareErrc>(failed.error.code.value());
      const bool seed_failed = code == PrepareErrc::no_partition || code == PrepareErrc::no_first_layer;
      if (!seed_failed && !best) throw;
      tried.push_back({seed, 0, false, 0.0, failed.error.message});
      last_failure = failed;
      if (!seed_failed) break;
    }
  }
  if (!best) throw *last_failure;
  PreparedJob job = std::move(*best);
  job.attempts = std::move(tried);
  const fs::path chosen = folder / numbered(".attempt-%zu", static_cast<std::size_t>(job.seed - options.seed));
  for (const auto& entry : fs::directory_iterator(chosen)) fs::rename(entry.path(), folder / entry.path().filename());
  for (std::size_t k = 0; k < job.attempts.size(); ++k) fs::remove_all(folder / numbered(".attempt-%zu", k));

  if (options.compare_supported) {
    progress.at(1.0 - supported_share, "slicing the whole model with support");
    const fs::path scratch = folder / ".slicer-input";
    fs::create_directory(scratch);
    job.supported = slice_supported(mesh, profile, options, theta_crit_deg, folder, scratch);
    fs::remove_all(scratch);
  }
  write_text_file(folder / "job.json", job_json(job, profile, options).dump(1) + "\n");
  progress.at(1.0, "done");
  return job;
}

}  // namespace

const std::error_category& prepare_category() noexcept {
  static const PrepareCategory category;
  return category;
}

std::error_code make_error_code(PrepareErrc e) noexcept { return {static_cast<int>(e), prepare_category()}; }

Result<PreparedJob> prepare_job(const core::Mesh& mesh, const PrinterProfile& profile, const fs::path& out_dir,
                                const PrepareOptions& options) {
  const double theta_crit_deg = options.theta_crit_deg.value_or(profile.theta_crit_deg);
  if (!(theta_crit_deg > 90.0 && theta_crit_deg < 180.0))
    return prepare_error(PrepareErrc::bad_request, "theta_crit must be between 90 and 180 degrees (exclusive), not " +
                                                       std::to_string(theta_crit_deg));
  const fs::path target = fs::absolute(out_dir).lexically_normal();
  std::error_code ec;
  if (target.has_parent_path() && !fs::is_directory(target.parent_path(), ec))
    return prepare_error(PrepareErrc::bad_request,
                         "cannot write " + target.string() + ": " + target.parent_path().string() + " is not a folder");
  // Only an absent or empty folder, or an earlier job (it holds job.json), may be replaced.
  if (!core::replaceable_output(target, "job.json"))
    return prepare_error(PrepareErrc::unwritable,
                         target.string() + " exists and is not an empty folder or an earlier prepare output; not replacing it");

  const JobProgress progress(options.progress);
  fs::path staged;
  try {
    staged = core::make_staging_folder(target);
    PreparedJob job = build_job(mesh, profile, options, theta_crit_deg, staged, progress);
    core::move_into_place(staged, target);
    job.folder = target;
    return job;
  } catch (const JobFailed& failed) {
    fs::remove_all(staged, ec);
    return failed.error;
  } catch (const core::Cancelled&) {
    fs::remove_all(staged, ec);
    return prepare_error(PrepareErrc::cancelled, "preparing " + options.source + " was cancelled");
  } catch (const core::InvalidMesh& e) {
    fs::remove_all(staged, ec);
    return prepare_error(PrepareErrc::invalid_mesh, options.source + ": " + e.what());
  } catch (const core::IoError& e) {
    fs::remove_all(staged, ec);
    return prepare_error(PrepareErrc::unwritable, e.what());
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(staged, ec);
    return prepare_error(PrepareErrc::unwritable, e.what());
  }
}

}  // namespace splitprint::printer

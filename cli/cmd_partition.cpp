// `splitprint partition MODEL --theta DEG --out DIR ...`: support-free parts by planar cuts, written
// atomically (a temporary folder beside DIR, renamed into place when complete).

#include "commands.hpp"
#include "model_options.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/staged_folder.hpp>

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

namespace splitprint::cli {
namespace {

namespace fs = std::filesystem;

struct PartitionCommand {
  ModelOptions model;
  double theta_crit_deg = 0.0;
  std::string out;
  int cuts = 0;
  std::uint64_t seed = 1;
  std::string bed = "250,210,210";
  int threads = 0;
  std::string tolerance = "strict";
  std::string ridges = "prefer";
  std::string search_end = "backtrack";
  double first_layer = 0.0;
  bool json = false;
};

// Distinct colours for the preview: hues spread by the golden ratio.
std::array<unsigned char, 3> part_colour(int index) {
  if (index < 0) return {128, 128, 128};
  const double h = std::fmod(index * 0.618033988749895, 1.0) * 6.0;
  const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
  const double s = 0.75, v = 0.95;
  std::array<double, 3> rgb{};
  switch (static_cast<int>(h)) {
    case 0: rgb = {1, x, 0}; break;
    case 1: rgb = {x, 1, 0}; break;
    case 2: rgb = {0, 1, x}; break;
    case 3: rgb = {0, x, 1}; break;
    case 4: rgb = {x, 0, 1}; break;
    default: rgb = {1, 0, x}; break;
  }
  std::array<unsigned char, 3> out{};
  for (int k = 0; k < 3; ++k) out[k] = static_cast<unsigned char>(255.0 * v * (1.0 - s + s * rgb[k]));
  return out;
}

nlohmann::json matrix_json(const Eigen::Matrix4d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

void write_text_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw core::IoError("cannot write " + path.string());
}

void write_outputs(const fs::path& folder, const LoadedModel& loaded, const PartitionCommand& command,
                   const core::PartitionResult& result, nlohmann::json& summary) {
  nlohmann::json parts = nlohmann::json::array();
  for (std::size_t i = 0; i < result.parts.size(); ++i) {
    const core::PartitionPart& part = result.parts[i];
    char name[32];
    std::snprintf(name, sizeof name, "part-%03zu.stl", i);
    core::write_stl_binary(folder / name, part.mesh);
    parts.push_back({{"file", name},
                     {"to_print", matrix_json(part.to_print)},
                     {"volume_mm3", part.volume},
                     {"faces", part.mesh.n_faces()},
                     {"base_area_mm2", part.base_area},
                     {"first_layer", part.first_layer},
                     {"overhang_area_mm2", part.overhang_area},
                     {"weighted_violation_area_mm2", part.weighted_violation_area},
                     {"unsupported_ridges", part.unsupported_ridges},
                     {"build_direction", {part.build_direction.x(), part.build_direction.y(), part.build_direction.z()}}});
  }
  nlohmann::json stages = nlohmann::json::array();
  for (const core::SearchStage& stage : result.stages) {
    stages.push_back({{"stage", stage.name}, {"parts", stage.parts}, {"cuts", stage.cuts}, {"seconds", stage.seconds}});
  }
  summary = {{"input", loaded.path.string()},
             {"theta_crit_deg", command.theta_crit_deg},
             {"units", "mm"},
             {"scale", loaded.scale},
             {"tolerance", command.tolerance},
             {"ridges_judged", result.ridges_judged},
             {"first_layer_mm", command.first_layer},
             {"parts", parts},
             {"stats",
              {{"cuts", result.cuts},
               {"seconds", result.seconds},
               {"best_found_seconds", result.best_found_seconds},
               {"seed", command.seed},
               {"threads", result.threads},
               {"search_end", command.search_end},
               {"parts_before_post_processing", result.parts_before_post_processing},
               {"stages", stages}}}};
  write_text_file(folder / "partition.json", summary.dump(1) + "\n");

  const std::vector<int> label = core::part_of_each_face(loaded.mesh, result.parts);
  std::vector<std::array<unsigned char, 3>> colours;
  colours.reserve(label.size());
  for (int l : label) colours.push_back(part_colour(l));
  core::write_ply_face_colours(folder / "preview.ply", loaded.mesh, colours);
}

void run(const PartitionCommand& command) {
  if (!(command.theta_crit_deg > 90.0 && command.theta_crit_deg < 180.0)) {
    throw CommandFailed("--theta must be between 90 and 180 degrees (exclusive)");
  }
  if (command.tolerance != "strict" && command.tolerance != "paper") {
    throw CommandFailed("--tolerance must be strict or paper, not \"" + command.tolerance + "\"");
  }
  core::PartitionOptions options;
  if (command.ridges == "prefer") {
    options.ridges = core::RidgeRule::prefer;
  } else if (command.ridges == "require") {
    options.ridges = core::RidgeRule::require;
  } else if (command.ridges == "ignore") {
    options.ridges = core::RidgeRule::ignore;
  } else {
    throw CommandFailed("--ridges must be prefer, require or ignore, not \"" + command.ridges + "\"");
  }
  if (command.tolerance == "paper" && command.ridges != "prefer") {
    throw CommandFailed("--ridges applies to --tolerance strict only (the paper's rule never judges ridges)");
  }
  options.restart_until_budget = command.search_end == "budget";
  options.theta_crit_deg = command.theta_crit_deg;
  options.cut_budget = command.cuts;
  options.seed = command.seed;
  options.threads = command.threads;
  options.paper_tolerance = command.tolerance == "paper";
  options.bed = parse_bed(command.bed);
  options.first_layer.min_thickness = command.first_layer;
  const fs::path target = fs::absolute(command.out).lexically_normal();
  if (target.has_parent_path() && !fs::is_directory(target.parent_path())) {
    throw core::IoError("cannot write " + target.string() + ": " + target.parent_path().string() + " is not a folder");
  }
  if (!core::replaceable_output(target, "partition.json")) {
    throw core::IoError(target.string() + " exists and is not an empty folder or an earlier partition output; "
                        "not replacing it");
  }

  const LoadedModel loaded = command.model.load();
  auto last_report = std::chrono::steady_clock::now();
  options.progress = [&](double fraction, std::string_view stage) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_report >= std::chrono::seconds(1)) {
      std::cerr << "splitprint: partition: " << static_cast<int>(100.0 * fraction) << "% of the cut budget, " << stage
                << "\n";
      last_report = now;
    }
    return true;
  };
  const core::PartitionResult result = core::partition_mesh(loaded.mesh, options);
  if (!result.found()) {
    throw CommandFailed(core::no_partition_message(command.model.model, command.theta_crit_deg, result) +
                            "; nothing written (try more --cuts or another --seed)",
                        4);
  }

  const fs::path staged = core::make_staging_folder(target);
  nlohmann::json summary;
  try {
    write_outputs(staged, loaded, command, result, summary);
    core::move_into_place(staged, target);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staged, ec);
    throw;
  }
  if (!result.ridges_judged && command.tolerance == "strict" && command.ridges == "prefer") {
    std::cerr << "splitprint: partition: note: no partition free of ridges (sharp keels lying nearly flat) was "
                 "found, so the parts were judged by faces and vertices only; partition.json counts each part's "
                 "ridges, which a slicer may print as strands in the air\n";
  }
  for (std::size_t i = 0; i < result.parts.size(); ++i) {
    if (!result.parts[i].first_layer) {
      std::cerr << "splitprint: partition: note: part " << i << " (" << result.parts[i].volume
                << " mm3) is thinner than --first-layer " << command.first_layer
                << " mm whichever way it stands: a slicer may print nothing of it\n";
    }
  }
  if (command.json) {
    std::cout << summary.dump(1) << "\n";
  } else {
    std::cout << result.parts.size() << " parts (" << result.parts_before_post_processing
              << " before merging) in " << result.seconds << " s, " << result.cuts << " cuts; written to "
              << target.string() << "\n";
  }
}

}  // namespace

void add_partition_command(CLI::App& app) {
  auto command = std::make_shared<PartitionCommand>();
  CLI::App* sub = app.add_subcommand("partition", "Cut a model by planes into parts that print without support");
  command->model.add_to(*sub);
  sub->add_option("--theta", command->theta_crit_deg, "Critical protrusion angle θcrit in degrees (e.g. 150)")
      ->required()
      ->type_name("DEG");
  sub->add_option("--out", command->out, "Output folder (replaced atomically)")->required()->type_name("DIR");
  sub->add_option("--cuts", command->cuts, "Cut budget (default 3000 at θcrit ≤ 142.5°, else 1000)")
      ->check(positive_number())
      ->type_name("N");
  sub->add_option("--seed", command->seed, "Random seed (results are reproducible per seed and thread count)")
      ->type_name("S");
  sub->add_option("--bed", command->bed, "Build volume X,Y,Z in mm (default 250,210,210)")->type_name("X,Y,Z");
  sub->add_option("--threads", command->threads, "Search threads (default: every core)")
      ->check(non_negative_number())
      ->type_name("N");
  sub->add_option("--tolerance", command->tolerance,
                  "strict (default: no face beyond θcrit) or paper (the authors' implementation's rule)")
      ->type_name("strict|paper");
  sub->add_option("--ridges", command->ridges,
                  "Strict only: prefer (default: parts free of sharp keels lying nearly flat, else faces and "
                  "vertices only), require (no partition without that) or ignore (faces and vertices only)")
      ->type_name("prefer|require|ignore");
  sub->add_option("--search-end", command->search_end,
                  "backtrack (default: one search per thread, ending where it backtracks out of depth 0, as the "
                  "paper's Algorithm 3, then searches of the pieces with the cuts left) or budget (restart the "
                  "search until the cut budget is spent: slower)")
      ->check(CLI::IsMember({"budget", "backtrack"}))
      ->type_name("budget|backtrack");
  sub->add_option("--first-layer", command->first_layer,
                  "Give every part a first layer: islands at least MM thick (2 area / perimeter) 0.1 mm up "
                  "after trimming at most 2 mm of its base; parts on thinner tips are cut (default 0: off; "
                  "prepare uses 1.5 extrusion widths)")
      ->check(non_negative_number())
      ->type_name("MM");
  sub->add_flag("--json", command->json, "Print partition.json on stdout");
  sub->callback([command] { run(*command); });
}

}  // namespace splitprint::cli

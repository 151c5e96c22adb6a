// `splitprint cut MODEL --plane nx,ny,nz,d --out DIR`: cuts the model by the plane {x : n·x = d}
// and writes each connected part as DIR/above-NNN.stl and DIR/below-NNN.stl.

#include "commands.hpp"
#include "model_options.hpp"

#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <system_error>
#include <vector>

namespace splitprint::cli {
namespace {

namespace fs = std::filesystem;

struct CutOptions {
  ModelOptions model;
  std::vector<double> plane;
  std::string out;
};

core::Plane parse_plane(const std::vector<double>& values) {
  try {
    return core::Plane::from_normal_offset(core::Vec3(values[0], values[1], values[2]), values[3]);
  } catch (const std::invalid_argument&) {
    throw CommandFailed("--plane needs a finite non-zero normal nx,ny,nz and a finite offset d");
  }
}

// The output folder must not hold anything yet: the parts replace it as a whole.
void check_output_folder(const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw CommandFailed(out.string() + " exists and is not a folder");
  if (!fs::is_empty(out, ec)) throw CommandFailed(out.string() + " is not empty; give a new or empty folder");
}

std::string part_name(const char* side, std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "%s-%03zu.stl", side, index);
  return name;
}

// Writes every part into a fresh sibling folder, then renames it onto `out` (POSIX rename
// replaces an empty folder), so `out` ends up with all the parts or none of them.
void write_parts(const fs::path& out, const core::CutResult& cut) {
  const fs::path target = fs::absolute(out).lexically_normal();
  const fs::path parent = target.parent_path();
  if (!fs::is_directory(parent)) throw CommandFailed("the folder " + parent.string() + " does not exist");
  const fs::path staging =
      parent / ("." + target.filename().string() + ".partial-" + std::to_string(std::random_device{}()));
  std::error_code ec;
  if (!fs::create_directory(staging, ec)) {
    throw CommandFailed("cannot create " + staging.string() + ": " + ec.message());
  }
  try {
    for (std::size_t i = 0; i < cut.above.size(); ++i) core::write_stl_binary(staging / part_name("above", i), cut.above[i]);
    for (std::size_t i = 0; i < cut.below.size(); ++i) core::write_stl_binary(staging / part_name("below", i), cut.below[i]);
    fs::rename(staging, target);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
}

void print_summary(const CutOptions& o, const LoadedModel& model, const core::Plane& plane, const core::CutResult& cut) {
  std::printf("%s cut by %.6g x %+.6g y %+.6g z = %.6g%s\n", o.model.model.c_str(), plane.normal.x(),
              plane.normal.y(), plane.normal.z(), plane.offset,
              model.scale != 1.0 ? " (in the scaled model's coordinates)" : "");
  double above = 0.0;
  double below = 0.0;
  auto list = [&](const char* side, const std::vector<core::Mesh>& parts, double& total) {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const double volume = core::signed_volume(parts[i]);
      total += volume;
      std::printf("  %s  %zu faces, volume %.6g\n", part_name(side, i).c_str(), parts[i].n_faces(), volume);
    }
  };
  list("above", cut.above, above);
  list("below", cut.below, below);
  const double input = core::signed_volume(model.mesh);
  std::printf("%zu part(s) above, %zu below; cap area %.6g; volume above %.6g + below %.6g = %.6g (input %.6g)\n",
              cut.above.size(), cut.below.size(), cut.cap_area, above, below, above + below, input);
  std::printf("written to %s\n", o.out.c_str());
}

}  // namespace

void add_cut_command(CLI::App& app) {
  auto options = std::make_shared<CutOptions>();
  CLI::App* cmd = app.add_subcommand("cut", "Cut a model by a plane into closed, capped parts written as STL");
  options->model.add_to(*cmd);
  cmd->add_option("--plane", options->plane, "The plane n·x = d as nx,ny,nz,d (n need not be unit length)")
      ->required()
      ->delimiter(',')
      ->expected(4);
  cmd->add_option("--out", options->out, "New or empty folder for above-NNN.stl and below-NNN.stl")->required();
  cmd->callback([options] {
    const core::Plane plane = parse_plane(options->plane);
    check_output_folder(options->out);
    const LoadedModel model = options->model.load();
    const core::CutResult cut = core::plane_cut(model.mesh, plane);
    write_parts(options->out, cut);
    print_summary(*options, model, plane, cut);
  });
}

}  // namespace splitprint::cli

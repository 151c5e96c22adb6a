#include "model_options.hpp"

#include "commands.hpp"

#include <splitprint/core/errors.hpp>

#include <iostream>
#include <sstream>

namespace splitprint::cli {

void ModelOptions::add_to(CLI::App& command) {
  command.add_option("MODEL", model, "Mesh file: STL, OBJ, OFF or PLY")->required();
  command.add_flag("--repair", repair,
                   "Weld coincident vertices, drop degenerate and duplicate triangles, and orient "
                   "consistently outward (never closes holes)");
  auto* scale_option = command.add_option("--scale", scale, "Multiply coordinates by S (about the origin)")
                           ->type_name("S")
                           ->check(positive_number());
  auto* size_option = command.add_option("--size", size_mm, "Scale so the longest side is MM millimetres")
                          ->type_name("MM")
                          ->check(positive_number());
  scale_option->excludes(size_option);
  size_option->excludes(scale_option);
}

LoadedModel ModelOptions::load() const {
  LoadedModel loaded;
  loaded.path = model;
  core::LoadedMesh mesh = core::load_mesh(loaded.path, {.repair = repair});
  loaded.repairs = mesh.repairs.lines();
  for (const std::string& line : loaded.repairs) std::cerr << "splitprint: " << model << ": " << line << "\n";
  loaded.report = mesh.report;
  loaded.mesh = std::move(mesh.mesh);
  if (scale > 0.0) {
    loaded.scale = scale;
  } else if (size_mm > 0.0) {
    const double longest = core::bounding_box(loaded.mesh).longest_side();
    if (!(longest > 0.0)) throw core::InvalidMesh(model + " has no extent, so --size cannot scale it");
    loaded.scale = size_mm / longest;
  }
  if (loaded.scale != 1.0) {
    core::scale_uniform(loaded.mesh, loaded.scale);
    // The file's own size was validated; the scaled one must be workable too.
    if (const std::string problem = core::extent_problem(core::bounding_box(loaded.mesh)); !problem.empty()) {
      std::ostringstream message;
      message << model << " scaled by " << loaded.scale << ": " << problem;
      throw core::InvalidMesh(message.str());
    }
  }
  return loaded;
}

core::BuildVolume parse_bed(const std::string& text) {
  core::BuildVolume bed;
  char c1 = 0, c2 = 0;
  std::istringstream in(text);
  if (!(in >> bed.x >> c1 >> bed.y >> c2 >> bed.z) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() ||
      !(bed.x > 0 && bed.y > 0 && bed.z > 0)) {
    throw CommandFailed("--bed wants three positive sizes in mm, X,Y,Z (e.g. 250,210,210), not \"" + text + "\"");
  }
  return bed;
}

}  // namespace splitprint::cli

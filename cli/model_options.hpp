#pragma once
// The model-loading options shared by every geometry subcommand (check, cut, partition):
// MODEL, --repair, and --scale S / --size MM; and the build volume's --bed. Models arrive in
// arbitrary units; after load() the mesh is in millimetres as the user asked, so later tolerances
// stated in mm mean what they say.

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/validate.hpp>

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace splitprint::cli {

struct LoadedModel {
  std::filesystem::path path;
  core::Mesh mesh;                  // validated, repaired if asked, scaled about the origin
  double scale = 1.0;               // the factor applied: x -> scale * x
  core::ValidationReport report;    // of the file's mesh before scaling
  std::vector<std::string> repairs; // what --repair changed (empty when nothing or not asked)
};

struct ModelOptions {
  std::string model;
  bool repair = false;
  double scale = 0.0;    // 0: not given
  double size_mm = 0.0;  // 0: not given

  // Adds the positional MODEL and --repair, --scale, --size (the last two mutually exclusive).
  void add_to(CLI::App& command);

  // Loads, repairs when asked, validates and scales. Writes the repair lines to stderr.
  // Throws core::IoError for unreadable files and core::InvalidMesh for rejected meshes.
  LoadedModel load() const;
};

// --bed X,Y,Z (mm), as partition and check take it; throws CommandFailed naming the text.
core::BuildVolume parse_bed(const std::string& text);

}  // namespace splitprint::cli

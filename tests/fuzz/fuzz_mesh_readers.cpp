// libFuzzer target: load_mesh must turn any file into a closed, oriented mesh or an IoError or
// InvalidMesh naming it, with and without --repair, without crashing, hanging, allocating what a
// lying count asks for, or tripping a sanitizer. The first byte picks the extension (and repair);
// the rest is the file.

#include <splitprint/core/errors.hpp>
#include <splitprint/core/validate.hpp>

#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace core = splitprint::core;
  if (size == 0) return 0;
  static const std::array<const char*, 4> extensions{".stl", ".obj", ".off", ".ply"};
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("fuzz-mesh-" + std::to_string(getpid()) + extensions[data[0] % 4]);
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data) + 1, static_cast<std::streamsize>(size - 1));
  }
  try {
    const core::LoadedMesh loaded = core::load_mesh(file, {.repair = (data[0] / 4) % 2 == 1});
    // Accepted: what validation promised.
    if (!loaded.report.ok() || loaded.mesh.n_faces() == 0) std::abort();
    for (auto e : loaded.mesh.edges()) {
      if (loaded.mesh.is_boundary(e)) std::abort();
    }
  } catch (const core::IoError& e) {
    if (std::string(e.what()).find(file.string()) == std::string::npos) std::abort();
  } catch (const core::InvalidMesh& e) {
    if (std::string(e.what()).find(file.string()) == std::string::npos) std::abort();
  }
  std::filesystem::remove(file);
  return 0;
}

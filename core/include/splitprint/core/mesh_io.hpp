#pragma once
// Reading and writing meshes. Formats are recognised by content where the content says it
// (binary vs ASCII STL, PLY header), else by extension. Every failure is an IoError whose message
// names the file and the reason.

#include <splitprint/core/mesh.hpp>

#include <filesystem>
#include <vector>

namespace splitprint::core {

// STL (ASCII or binary), OBJ, OFF, PLY (ASCII or binary). Vertices are returned as stored
// (STL's per-triangle corners are welded only where bit-identical), so validation sees the file.
TriangleSoup read_soup(const std::filesystem::path& path);

// Writes atomically (temporary file, then rename) so no half-written file is ever left behind.
void write_stl_binary(const std::filesystem::path& path, const Mesh& mesh);
// rgb per face, in the mesh's face order.
void write_ply_face_colours(const std::filesystem::path& path, const Mesh& mesh,
                            const std::vector<std::array<unsigned char, 3>>& face_rgb);

}  // namespace splitprint::core

// The readers fill a raw triangle soup themselves instead of using OpenMesh's IO: OpenMesh's
// readers weld vertices and silently drop faces they cannot add as manifold, which would hide
// exactly what validation has to report.

#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh_io.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <stdexcept>

#include "mesh_readers.hpp"

namespace splitprint::core {
namespace {

std::string read_whole_file(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) detail::read_failure(path, "no such file");
  if (std::filesystem::is_directory(status)) detail::read_failure(path, "it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) detail::read_failure(path, "the file cannot be opened");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) detail::read_failure(path, "reading failed");
  return bytes;
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool begins_with_line(std::string_view bytes, std::string_view word) {
  return bytes.starts_with(word) && bytes.size() > word.size() &&
         (bytes[word.size()] == '\n' || bytes[word.size()] == '\r');
}

TriangleSoup read_by_format(const std::filesystem::path& path, std::string_view bytes) {
  // Content first where it is unambiguous, then the extension.
  if (begins_with_line(bytes, "ply")) return detail::read_ply(path, bytes);
  const std::string ext = lower_extension(path);
  if (ext == ".stl") return detail::read_stl(path, bytes);
  if (ext == ".obj") return detail::read_obj(path, bytes);
  if (ext == ".off") return detail::read_off(path, bytes);
  if (ext == ".ply") detail::read_failure(path, "a PLY file must begin with a 'ply' line");
  detail::read_failure(path, "unknown mesh format '" + ext + "' (expected .stl, .obj, .off or .ply)");
}

void check_indices(const std::filesystem::path& path, const TriangleSoup& soup) {
  const auto n = static_cast<long long>(soup.vertices.size());
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    for (int index : soup.triangles[t]) {
      if (index < 0 || index >= n) {
        detail::read_failure(path, "triangle " + std::to_string(t) + " refers to vertex " +
                                       std::to_string(static_cast<long long>(index) + 1) + " (counting from 1), but the file has " +
                                       std::to_string(n) + " vertices");
      }
    }
  }
}

[[noreturn]] void write_failure(const std::filesystem::path& path, const std::string& reason) {
  throw IoError("cannot write " + path.string() + ": " + reason);
}

// Temporary file beside the target, then rename: readers never see a half-written file.
void write_atomically(const std::filesystem::path& path, const std::string& bytes) {
  static std::atomic<unsigned> counter{0};
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  // Appended piecewise: g++ 12 warns falsely (-Wrestrict) on a chain of string + string.
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += '-';
  name += std::to_string(counter++);
  const auto temp = dir / name;
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) write_failure(path, "cannot create a temporary file in " + dir.string());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temp, ignored);
      write_failure(path, "writing failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    write_failure(path, ec.message());
  }
}

void put_u32(std::string& out, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xff));
}
void put_f32(std::string& out, double value) { put_u32(out, std::bit_cast<std::uint32_t>(static_cast<float>(value))); }
void put_f64(std::string& out, double value) {
  const auto bits = std::bit_cast<std::uint64_t>(value);
  put_u32(out, static_cast<std::uint32_t>(bits & 0xffffffffu));
  put_u32(out, static_cast<std::uint32_t>(bits >> 32));
}

}  // namespace

TriangleSoup read_soup(const std::filesystem::path& path) {
  const std::string file = read_whole_file(path);
  if (file.empty()) detail::read_failure(path, "the file is empty");
  std::string_view bytes = file;
  if (bytes.starts_with("\xEF\xBB\xBF")) bytes.remove_prefix(3);  // a UTF-8 mark some text exporters write
  TriangleSoup soup = read_by_format(path, bytes);
  check_indices(path, soup);
  if (soup.triangles.empty()) detail::read_failure(path, "the file contains no triangles");
  return soup;
}

void write_stl_binary(const std::filesystem::path& path, const Mesh& mesh) {
  const TriangleSoup soup = soup_from_mesh(mesh);
  if (soup.triangles.size() > UINT32_MAX) write_failure(path, "too many triangles for binary STL");
  std::string out;
  out.reserve(84 + 50 * soup.triangles.size());
  std::string header = "binary STL written by splitprint";
  header.resize(80, ' ');
  out += header;
  put_u32(out, static_cast<std::uint32_t>(soup.triangles.size()));
  for (const auto& t : soup.triangles) {
    const Vec3& a = soup.vertices[t[0]];
    const Vec3& b = soup.vertices[t[1]];
    const Vec3& c = soup.vertices[t[2]];
    const Vec3 n = (b - a).cross(c - a).normalized();
    for (int i = 0; i < 3; ++i) put_f32(out, std::isfinite(n[i]) ? n[i] : 0.0);
    for (const Vec3* p : {&a, &b, &c})
      for (int i = 0; i < 3; ++i) put_f32(out, (*p)[i]);
    out.push_back('\0');
    out.push_back('\0');
  }
  write_atomically(path, out);
}

void write_ply_face_colours(const std::filesystem::path& path, const Mesh& mesh,
                            const std::vector<std::array<unsigned char, 3>>& face_rgb) {
  if (face_rgb.size() != mesh.n_faces())
    throw std::invalid_argument("write_ply_face_colours: " + std::to_string(face_rgb.size()) +
                                " colours for " + std::to_string(mesh.n_faces()) + " faces");
  const TriangleSoup soup = soup_from_mesh(mesh);
  std::vector<std::array<unsigned char, 3>> colours;
  colours.reserve(soup.triangles.size());
  for (auto f : mesh.faces()) colours.push_back(face_rgb[f.idx()]);
  // Doubles keep the coordinates exact; every PLY reader in common use accepts them.
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by splitprint\n";
  out += "element vertex " + std::to_string(soup.vertices.size()) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  out += "element face " + std::to_string(soup.triangles.size()) + "\n";
  out += "property list uchar int vertex_indices\n";
  out += "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  for (const Vec3& p : soup.vertices)
    for (int i = 0; i < 3; ++i) put_f64(out, p[i]);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    out.push_back(3);
    for (int index : soup.triangles[t]) put_u32(out, static_cast<std::uint32_t>(index));
    for (unsigned char channel : colours[t]) out.push_back(static_cast<char>(channel));
  }
  write_atomically(path, out);
}

}  // namespace splitprint::core

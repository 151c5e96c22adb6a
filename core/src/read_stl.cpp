// STL: binary when the file size is exactly what the triangle count in the header needs (many
// binary files begin their free-form header with "solid"), else ASCII when it begins with "solid".

#include "mesh_readers.hpp"

#include <algorithm>
#include <cstdint>

namespace splitprint::core::detail {
namespace {

constexpr std::size_t kHeaderBytes = 84;
constexpr std::size_t kTriangleBytes = 50;

bool begins_with_solid(std::string_view bytes) {
  const auto start = bytes.find_first_not_of(" \t\r\n");
  return start != std::string_view::npos && bytes.substr(start, 5) == "solid";
}

// Binary headers that begin with "solid" still hold NUL bytes or other binary soon after.
bool looks_textual(std::string_view bytes) {
  const auto head = bytes.substr(0, 4096);
  return std::none_of(head.begin(), head.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u < 0x09 || (u > 0x0d && u < 0x20);
  });
}

TriangleSoup read_binary(const std::filesystem::path& file, std::string_view bytes,
                         std::uint32_t count) {
  TriangleSoup soup;
  soup.triangles.reserve(count);
  CornerWelder welder(soup);
  ByteReader in(bytes, kHeaderBytes, file);
  for (std::uint32_t t = 0; t < count; ++t) {
    in.skip(12);  // the stored normal: recomputed from the corners wherever it is needed
    std::array<int, 3> tri{};
    for (int& corner : tri) {
      Vec3 p;
      for (int i = 0; i < 3; ++i) p[i] = in.float32();
      corner = welder.vertex(p);
    }
    in.skip(2);  // attribute byte count
    soup.triangles.push_back(tri);
  }
  return soup;
}

TriangleSoup read_ascii(const std::filesystem::path& file, std::string_view text) {
  TriangleSoup soup;
  CornerWelder welder(soup);
  TokenStream in(text, file);
  in.expect("solid");
  in.skip_rest_of_line();  // the solid's name
  while (true) {
    const std::string_view token = in.next();
    if (token.empty()) in.fail("the file ends before 'endsolid' (truncated?)");
    if (token == "endsolid") {
      in.skip_rest_of_line();
      if (in.at_end()) break;
      in.expect("solid");  // several solids in one file
      in.skip_rest_of_line();
      continue;
    }
    if (token != "facet")
      in.fail("expected 'facet' or 'endsolid' but found '" + std::string(token.substr(0, 40)) + "'");
    in.expect("normal");
    for (int i = 0; i < 3; ++i) in.number("a normal coordinate");
    in.expect("outer");
    in.expect("loop");
    std::array<int, 3> tri{};
    for (int& corner : tri) {
      in.expect("vertex");
      Vec3 p;
      for (int i = 0; i < 3; ++i) p[i] = in.number("a vertex coordinate");
      corner = welder.vertex(p);
    }
    in.expect("endloop");
    in.expect("endfacet");
    soup.triangles.push_back(tri);
  }
  return soup;
}

}  // namespace

TriangleSoup read_stl(const std::filesystem::path& file, std::string_view bytes) {
  std::uint64_t needed = 0;
  std::uint32_t count = 0;
  if (bytes.size() >= kHeaderBytes) {
    ByteReader header(bytes, 80, file);
    count = static_cast<std::uint32_t>(header.unsigned_value(4));
    needed = kHeaderBytes + std::uint64_t{kTriangleBytes} * count;
    if (needed == bytes.size()) return read_binary(file, bytes, count);
  }
  if (begins_with_solid(bytes) && looks_textual(bytes)) return read_ascii(file, bytes);
  if (bytes.size() < kHeaderBytes) {
    read_failure(file, "not an ASCII STL (no 'solid' at the start) and too short for a binary STL (" +
                           std::to_string(bytes.size()) + " bytes; the binary header alone takes 84)");
  }
  if (needed > bytes.size()) {
    read_failure(file, "truncated binary STL: the header declares " + std::to_string(count) +
                           " triangles, which take " + std::to_string(needed) + " bytes, but the file has " +
                           std::to_string(bytes.size()));
  }
  read_failure(file, "not a valid binary STL: the header declares " + std::to_string(count) +
                         " triangles (" + std::to_string(needed) + " bytes) but the file has " +
                         std::to_string(bytes.size()) + " bytes, and it is not an ASCII STL either");
}

}  // namespace splitprint::core::detail

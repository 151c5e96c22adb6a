// OFF (Object File Format): "OFF", counts, vertex lines, then "n i1 ... in [colour]" face lines.
// Colour and other trailing values on a line are skipped.

#include "mesh_readers.hpp"

#include <algorithm>
#include <climits>

namespace splitprint::core::detail {
namespace {

std::size_t count(TokenStream& in, std::string_view what) {
  const long long value = in.integer(what);
  if (value < 0) in.fail(std::string(what) + " is negative");
  return static_cast<std::size_t>(value);
}

}  // namespace

TriangleSoup read_off(const std::filesystem::path& file, std::string_view bytes) {
  TokenStream in(bytes, file, '#');
  const std::string_view header = in.next();
  // Optional prefixes: ST (texture), C (colour), N (normal). 4OFF / nOFF are other dimensions.
  const bool is_off = header.size() >= 3 && header.ends_with("OFF") &&
                      header.substr(0, header.size() - 3).find_first_not_of("STCN") == std::string_view::npos;
  if (!is_off) in.fail("an OFF file must begin with 'OFF' (found '" + std::string(header.substr(0, 40)) + "')");
  const std::string_view after = in.next_on_line();
  if (after == "BINARY") in.fail("binary OFF is not supported");
  std::size_t n_vertices = 0;
  if (after.empty()) {
    n_vertices = count(in, "the vertex count");
  } else {  // "OFF nv nf ne" on one line
    const auto value = parse_integer(after);
    if (!value || *value < 0) in.fail("expected the vertex count but found '" + std::string(after.substr(0, 40)) + "'");
    n_vertices = static_cast<std::size_t>(*value);
  }
  const std::size_t n_faces = count(in, "the face count");
  in.skip_rest_of_line();  // the edge count, unused
  // "0 0 0\n" and "3 0 1 2\n" are the shortest records: a count the file cannot hold is a lie.
  const std::size_t room = in.remaining_bytes() + 1;
  if (n_vertices > room / 6 || n_faces > room / 8 || n_vertices * 6 + n_faces * 8 > room) {
    in.fail("the header declares " + std::to_string(n_vertices) + " vertices and " +
            std::to_string(n_faces) + " faces, more than the " + std::to_string(in.remaining_bytes()) +
            " remaining bytes can hold (truncated?)");
  }
  TriangleSoup soup;
  soup.vertices.reserve(n_vertices);
  soup.triangles.reserve(n_faces);
  for (std::size_t v = 0; v < n_vertices; ++v) {
    Vec3 p;
    for (int i = 0; i < 3; ++i) p[i] = in.number("a vertex coordinate");
    in.skip_rest_of_line();
    soup.vertices.push_back(p);
  }
  std::vector<int> polygon;
  for (std::size_t f = 0; f < n_faces; ++f) {
    const std::size_t corners = count(in, "a face's vertex count");
    if (corners < 3) in.fail("a face has fewer than 3 vertices");
    if (corners > in.remaining_bytes()) in.fail("a face declares more vertices than the file holds");
    polygon.clear();
    for (std::size_t k = 0; k < corners; ++k) {
      const long long index = in.integer("a face's vertex index");
      if (index < 0 || index > INT_MAX) in.fail("face vertex index " + std::to_string(index) + " is out of range");
      polygon.push_back(static_cast<int>(index));
    }
    in.skip_rest_of_line();
    add_polygon(soup, polygon);
  }
  return soup;
}

}  // namespace splitprint::core::detail

// Wavefront OBJ: only `v` and `f` lines matter for a solid; everything else (normals, texture
// coordinates, groups, materials, curves) is skipped.

#include "mesh_readers.hpp"

#include <climits>

namespace splitprint::core::detail {
namespace {

// "7", "7/2", "7//3", "7/2/3", or negative (relative to the vertices read so far).
int vertex_index(TokenStream& in, std::string_view ref, std::size_t vertices_so_far) {
  const std::string_view number = ref.substr(0, ref.find('/'));
  const auto value = parse_integer(number);
  if (!value || *value == 0)
    in.fail("bad vertex reference '" + std::string(ref.substr(0, 40)) + "' in a face");
  const long long zero_based =
      *value > 0 ? *value - 1 : static_cast<long long>(vertices_so_far) + *value;
  if (zero_based < 0)
    in.fail("face refers to vertex " + std::to_string(*value) + " before the first vertex");
  if (zero_based > INT_MAX) in.fail("face refers to vertex " + std::to_string(*value) + ", beyond any file");
  return static_cast<int>(zero_based);
}

}  // namespace

TriangleSoup read_obj(const std::filesystem::path& file, std::string_view bytes) {
  TriangleSoup soup;
  TokenStream in(bytes, file, '#');
  std::vector<int> polygon;
  while (!in.at_end()) {
    const std::string_view keyword = in.next();
    if (keyword == "v") {
      Vec3 p;
      for (int i = 0; i < 3; ++i) {
        const std::string_view token = in.next_on_line();
        if (token.empty()) in.fail("a vertex has fewer than 3 coordinates");
        const auto value = parse_double(token);
        if (!value) in.fail("expected a vertex coordinate but found '" + std::string(token.substr(0, 40)) + "'");
        p[i] = *value;
      }
      soup.vertices.push_back(p);
    } else if (keyword == "f") {
      polygon.clear();
      for (std::string_view ref = in.next_on_line(); !ref.empty(); ref = in.next_on_line())
        polygon.push_back(vertex_index(in, ref, soup.vertices.size()));
      if (polygon.size() < 3) in.fail("a face has fewer than 3 vertices");
      add_polygon(soup, polygon);
    }
    in.skip_rest_of_line();  // w, vertex colours, and every other kind of line
  }
  return soup;
}

}  // namespace splitprint::core::detail

#include "shapes.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

namespace splitprint::test {

using core::TriangleSoup;
using core::Vec3;

namespace {
// Emits the quad a,b,c,d (counter-clockwise seen from outside) as two triangles.
void add_quad(TriangleSoup& soup, int a, int b, int c, int d) {
  soup.triangles.push_back({a, b, c});
  soup.triangles.push_back({a, c, d});
}
}  // namespace

core::Mesh box(double sx, double sy, double sz) {
  TriangleSoup soup;
  for (int k = 0; k < 8; ++k) {
    soup.vertices.emplace_back((k & 1) ? sx : 0.0, (k & 2) ? sy : 0.0, (k & 4) ? sz : 0.0);
  }
  add_quad(soup, 0, 2, 3, 1);  // z = 0, facing down
  add_quad(soup, 4, 5, 7, 6);  // z = sz
  add_quad(soup, 0, 1, 5, 4);  // y = 0
  add_quad(soup, 2, 6, 7, 3);  // y = sy
  add_quad(soup, 0, 4, 6, 2);  // x = 0
  add_quad(soup, 1, 3, 7, 5);  // x = sx
  return core::mesh_from_soup(soup);
}

core::Mesh extruded_bitmap(const std::vector<std::string>& rows, double cell, double depth) {
  const int nz = static_cast<int>(rows.size());
  int nx = 0;
  for (const auto& r : rows) nx = std::max(nx, static_cast<int>(r.size()));
  auto filled = [&](int c, int k) {  // k counts rows from the bottom
    if (c < 0 || k < 0 || c >= nx || k >= nz) return false;
    const std::string& row = rows[nz - 1 - k];
    return c < static_cast<int>(row.size()) && row[c] == '#';
  };
  TriangleSoup soup;
  std::unordered_map<long, int> index;  // lattice point -> vertex
  auto v = [&](int i, int k, int j) {
    const long key = (static_cast<long>(j) * (nz + 1) + k) * (nx + 1) + i;
    auto [it, inserted] = index.try_emplace(key, static_cast<int>(soup.vertices.size()));
    if (inserted) soup.vertices.emplace_back(i * cell, j * depth, k * cell);
    return it->second;
  };
  for (int k = 0; k < nz; ++k) {
    for (int c = 0; c < nx; ++c) {
      if (!filled(c, k)) continue;
      add_quad(soup, v(c, k, 0), v(c + 1, k, 0), v(c + 1, k + 1, 0), v(c, k + 1, 0));  // y = 0
      add_quad(soup, v(c, k, 1), v(c, k + 1, 1), v(c + 1, k + 1, 1), v(c + 1, k, 1));  // y = depth
      if (!filled(c - 1, k)) add_quad(soup, v(c, k, 0), v(c, k + 1, 0), v(c, k + 1, 1), v(c, k, 1));
      if (!filled(c + 1, k))
        add_quad(soup, v(c + 1, k, 0), v(c + 1, k, 1), v(c + 1, k + 1, 1), v(c + 1, k + 1, 0));
      if (!filled(c, k - 1)) add_quad(soup, v(c, k, 0), v(c, k, 1), v(c + 1, k, 1), v(c + 1, k, 0));
      if (!filled(c, k + 1))
        add_quad(soup, v(c, k + 1, 0), v(c + 1, k + 1, 0), v(c + 1, k + 1, 1), v(c, k + 1, 1));
    }
  }
  if (soup.triangles.empty()) throw std::invalid_argument("extruded_bitmap: no filled cell");
  return core::mesh_from_soup(soup);
}

core::Mesh downward_cone(double radius, double height, int segments) {
  return bicone(radius, height, 0.0, segments);  // a bicone with no upper half
}

core::Mesh extruded_convex_profile(const std::vector<std::array<double, 2>>& xz, double depth) {
  const int n = static_cast<int>(xz.size());
  if (n < 3) throw std::invalid_argument("extruded_convex_profile: fewer than 3 corners");
  TriangleSoup soup;
  for (double y : {0.0, depth}) {
    for (const auto& [x, z] : xz) soup.vertices.emplace_back(x, y, z);
  }
  for (int i = 1; i + 1 < n; ++i) {
    soup.triangles.push_back({0, i, i + 1});          // y = 0, facing -y
    soup.triangles.push_back({n, n + i + 1, n + i});  // y = depth, facing +y
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    add_quad(soup, i, n + i, n + j, j);
  }
  return core::mesh_from_soup(soup);
}

core::Mesh bottom_heightfield_slab(const std::vector<std::vector<double>>& bottom, double cell,
                                   double top) {
  const int ny = static_cast<int>(bottom.size()) - 1;
  const int nx = ny >= 0 ? static_cast<int>(bottom[0].size()) - 1 : -1;
  if (nx < 1 || ny < 1) throw std::invalid_argument("bottom_heightfield_slab: needs a 2×2 grid");
  TriangleSoup soup;
  auto lower = [&](int i, int j) { return j * (nx + 1) + i; };
  auto upper = [&](int i, int j) { return (ny + 1) * (nx + 1) + lower(i, j); };
  for (int j = 0; j <= ny; ++j) {
    if (static_cast<int>(bottom[j].size()) != nx + 1) {
      throw std::invalid_argument("bottom_heightfield_slab: rows of different lengths");
    }
    for (int i = 0; i <= nx; ++i) {
      if (bottom[j][i] >= top) throw std::invalid_argument("bottom_heightfield_slab: bottom above top");
      soup.vertices.emplace_back(i * cell, j * cell, bottom[j][i]);
    }
  }
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) soup.vertices.emplace_back(i * cell, j * cell, top);
  }
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      add_quad(soup, lower(i, j), lower(i, j + 1), lower(i + 1, j + 1), lower(i + 1, j));  // facing -z
      add_quad(soup, upper(i, j), upper(i + 1, j), upper(i + 1, j + 1), upper(i, j + 1));  // facing +z
    }
  }
  for (int i = 0; i < nx; ++i) {
    add_quad(soup, lower(i, 0), lower(i + 1, 0), upper(i + 1, 0), upper(i, 0));      // y = 0
    add_quad(soup, lower(i, ny), upper(i, ny), upper(i + 1, ny), lower(i + 1, ny));  // y = ny·cell
  }
  for (int j = 0; j < ny; ++j) {
    add_quad(soup, lower(0, j), upper(0, j), upper(0, j + 1), lower(0, j + 1));      // x = 0
    add_quad(soup, lower(nx, j), lower(nx, j + 1), upper(nx, j + 1), upper(nx, j));  // x = nx·cell
  }
  return core::mesh_from_soup(soup);
}

core::Mesh hollow_box(double sx, double sy, double sz, double wall) {
  if (2 * wall >= std::min({sx, sy, sz})) throw std::invalid_argument("hollow_box: walls too thick");
  TriangleSoup soup = core::soup_from_mesh(box(sx, sy, sz));
  const TriangleSoup inner = core::soup_from_mesh(box(sx - 2 * wall, sy - 2 * wall, sz - 2 * wall));
  const int offset = static_cast<int>(soup.vertices.size());
  for (const Vec3& p : inner.vertices) soup.vertices.push_back(p + Vec3::Constant(wall));
  for (const auto& t : inner.triangles) {
    soup.triangles.push_back({offset + t[0], offset + t[2], offset + t[1]});  // facing into the void
  }
  return core::mesh_from_soup(soup);
}

core::Mesh upward_cone(double radius, double height, int segments) {
  return bicone(radius, 0.0, height, segments);
}

core::Mesh bicone(double radius, double lower_height, double upper_height, int segments) {
  if (segments < 3 || radius <= 0.0 || lower_height < 0.0 || upper_height < 0.0 ||
      lower_height + upper_height <= 0.0) {
    throw std::invalid_argument("bicone: needs 3 segments, a positive radius and height");
  }
  TriangleSoup soup;
  soup.vertices.emplace_back(0.0, 0.0, 0.0);                          // lower apex (or base centre)
  soup.vertices.emplace_back(0.0, 0.0, lower_height + upper_height);  // upper apex (or base centre)
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * std::numbers::pi * i / segments;
    soup.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), lower_height);
  }
  for (int i = 0; i < segments; ++i) {
    const int r0 = 2 + i;
    const int r1 = 2 + (i + 1) % segments;
    soup.triangles.push_back({0, r1, r0});
    soup.triangles.push_back({1, r0, r1});
  }
  return core::mesh_from_soup(soup);
}

core::Mesh torus(double major, double minor, int n_major, int n_minor) {
  TriangleSoup soup;
  for (int i = 0; i < n_major; ++i) {
    const double u = 2.0 * std::numbers::pi * i / n_major;
    for (int j = 0; j < n_minor; ++j) {
      const double v = 2.0 * std::numbers::pi * j / n_minor;
      const double ring = major + minor * std::cos(v);
      soup.vertices.emplace_back(ring * std::cos(u), ring * std::sin(u), minor * std::sin(v));
    }
  }
  auto id = [&](int i, int j) { return (i % n_major) * n_minor + j % n_minor; };
  for (int i = 0; i < n_major; ++i) {
    for (int j = 0; j < n_minor; ++j) add_quad(soup, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  }
  return core::mesh_from_soup(soup);
}

core::Mesh voxel_solid(const std::vector<std::array<int, 3>>& cells, double cell) {
  auto key = [](const std::array<int, 3>& c) { return std::make_tuple(c[0], c[1], c[2]); };
  std::set<std::tuple<int, int, int>> filled;
  for (const auto& c : cells) filled.insert(key(c));
  TriangleSoup soup;
  std::map<std::tuple<int, int, int>, int> index;
  auto vertex = [&](const std::array<int, 3>& p) {
    auto [it, inserted] = index.try_emplace(key(p), static_cast<int>(soup.vertices.size()));
    if (inserted) soup.vertices.emplace_back(p[0] * cell, p[1] * cell, p[2] * cell);
    return it->second;
  };
  for (const auto& c : cells) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int sign : {-1, 1}) {
        std::array<int, 3> n = c;
        n[axis] += sign;
        if (filled.count(key(n))) continue;
        const int u = (axis + 1) % 3, w = (axis + 2) % 3;  // (u, w, axis) is right-handed
        std::array<int, 3> base = c;
        if (sign > 0) base[axis] += 1;
        std::array<int, 4> q{};
        const int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
        for (int k = 0; k < 4; ++k) {
          std::array<int, 3> p = base;
          p[u] += du[k];
          p[w] += dw[k];
          q[k] = vertex(p);
        }
        // Counter-clockwise in (u, w) faces +axis; reverse for the -axis side.
        if (sign > 0) {
          add_quad(soup, q[0], q[1], q[2], q[3]);
        } else {
          add_quad(soup, q[0], q[3], q[2], q[1]);
        }
      }
    }
  }
  return core::mesh_from_soup(soup);
}

core::Mesh jack(double length) {
  std::vector<std::array<int, 3>> cells;
  for (int i = 0; i < 5; ++i) {
    cells.push_back({i, 2, 2});
    if (i != 2) {
      cells.push_back({2, i, 2});
      cells.push_back({2, 2, i});
    }
  }
  return voxel_solid(cells, length / 5.0);
}

void request_status_flags(core::Mesh& mesh) {
  mesh.request_vertex_status();
  mesh.request_edge_status();
  mesh.request_halfedge_status();
  mesh.request_face_status();
}

}  // namespace splitprint::test

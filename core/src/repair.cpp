// Safe repair of a triangle soup: only changes that cannot alter the solid the file describes.

#include <splitprint/core/validate.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <unordered_map>

#include <Eigen/Geometry>

#include "soup_topology.hpp"

namespace splitprint::core {
namespace {

using detail::EdgeUse;

struct CellHash {
  std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
    return static_cast<std::size_t>((c[0] * 73856093) ^ (c[1] * 19349663) ^ (c[2] * 83492791));
  }
};

// Merges every finite vertex into an earlier one within tolerance (looked up in a hash grid of
// tolerance-sized cells, so only the 27 cells around a point are searched).
std::size_t weld_within(TriangleSoup& soup, double tolerance) {
  if (!(tolerance > 0.0)) return 0;
  // Cells are counted from the box corner so their indices stay near diagonal / tolerance.
  Vec3 corner = Vec3::Constant(INFINITY);
  for (const Vec3& p : soup.vertices)
    if (p.allFinite()) corner = corner.cwiseMin(p);
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<int>, CellHash> grid;
  std::vector<int> map(soup.vertices.size());
  std::size_t welded = 0;
  for (std::size_t v = 0; v < soup.vertices.size(); ++v) {
    map[v] = static_cast<int>(v);
    const Vec3& p = soup.vertices[v];
    if (!p.allFinite()) continue;
    std::array<std::int64_t, 3> cell{};
    for (int i = 0; i < 3; ++i) cell[i] = static_cast<std::int64_t>(std::floor((p[i] - corner[i]) / tolerance));
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy)
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          const auto it = grid.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
          if (it == grid.end()) continue;
          for (int u : it->second)
            if ((soup.vertices[u] - p).norm() <= tolerance) {
              found = u;
              break;
            }
        }
    if (found >= 0) {
      map[v] = found;
      ++welded;
    } else {
      grid[cell].push_back(static_cast<int>(v));
    }
  }
  for (auto& t : soup.triangles)
    for (int& i : t) i = map[i];
  return welded;
}

bool indices_in_range(const TriangleSoup& soup, const std::array<int, 3>& t) {
  const int n = static_cast<int>(soup.vertices.size());
  return std::all_of(t.begin(), t.end(), [n](int i) { return i >= 0 && i < n; });
}

template <typename Drop>
std::size_t drop_triangles(TriangleSoup& soup, Drop&& drop) {
  const std::size_t before = soup.triangles.size();
  std::vector<std::array<int, 3>> kept;
  kept.reserve(before);
  for (std::size_t t = 0; t < before; ++t)
    if (!drop(t)) kept.push_back(soup.triangles[t]);
  soup.triangles = std::move(kept);
  return before - soup.triangles.size();
}

std::size_t drop_degenerate(TriangleSoup& soup) {
  const double limit = detail::degenerate_area_limit(soup);
  return drop_triangles(soup, [&](std::size_t t) {
    const auto& tri = soup.triangles[t];
    return indices_in_range(soup, tri) &&
           (detail::has_repeated_index(tri) || detail::triangle_area(soup, tri) <= limit);
  });
}

std::size_t drop_duplicates(TriangleSoup& soup) {
  std::vector<std::pair<std::array<int, 3>, int>> keys;
  keys.reserve(soup.triangles.size());
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    auto key = soup.triangles[t];
    std::sort(key.begin(), key.end());
    keys.emplace_back(key, static_cast<int>(t));
  }
  std::sort(keys.begin(), keys.end());
  std::vector<char> duplicate(soup.triangles.size(), 0);
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first) duplicate[keys[i].second] = 1;
  return drop_triangles(soup, [&](std::size_t t) { return duplicate[t] != 0; });
}

void flip(std::array<int, 3>& t) { std::swap(t[1], t[2]); }

struct Neighbour {
  int triangle;
  bool same_direction;  // both run the shared edge the same way: one of them must turn
};

struct Patch {
  std::vector<int> triangles;
  bool closed = true;  // every edge of its triangles has exactly two uses
  Eigen::AlignedBox3d box;
};

// Orients each patch (triangles joined by two-use edges) consistently by breadth-first search,
// turning whichever side of each patch is smaller. Returns the patches and counts the flips.
std::vector<Patch> orient_patches(TriangleSoup& soup, std::size_t& flipped) {
  const std::size_t n = soup.triangles.size();
  std::vector<char> in_range(n);
  for (std::size_t t = 0; t < n; ++t) in_range[t] = indices_in_range(soup, soup.triangles[t]);
  const std::vector<EdgeUse> uses = detail::sorted_edge_uses(soup, in_range);
  std::vector<std::vector<Neighbour>> neighbours(n);
  std::vector<char> touches_bad_edge(n, 0);
  detail::for_each_edge(uses, [&](std::size_t first, std::size_t last) {
    if (last - first != 2) {
      for (std::size_t i = first; i < last; ++i) touches_bad_edge[uses[i].triangle] = 1;
      return;
    }
    const EdgeUse& a = uses[first];
    const EdgeUse& b = uses[first + 1];
    const bool same = a.forward == b.forward;
    neighbours[a.triangle].push_back({b.triangle, same});
    neighbours[b.triangle].push_back({a.triangle, same});
  });

  std::vector<Patch> patches;
  std::vector<signed char> turn(n, -1);  // -1 unvisited, else whether to flip
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (turn[seed] >= 0 || !in_range[seed]) continue;
    Patch patch;
    std::queue<int> frontier;
    turn[seed] = 0;
    frontier.push(static_cast<int>(seed));
    while (!frontier.empty()) {
      const int t = frontier.front();
      frontier.pop();
      patch.triangles.push_back(t);
      for (int v : soup.triangles[t]) patch.box.extend(soup.vertices[v]);
      if (touches_bad_edge[t]) patch.closed = false;
      for (const Neighbour& nb : neighbours[t]) {
        if (turn[nb.triangle] >= 0) continue;  // a conflict here means a non-orientable patch: left for validate
        turn[nb.triangle] = static_cast<signed char>(turn[t] ^ (nb.same_direction ? 1 : 0));
        frontier.push(nb.triangle);
      }
    }
    const auto turned = static_cast<std::size_t>(
        std::count_if(patch.triangles.begin(), patch.triangles.end(), [&](int t) { return turn[t] == 1; }));
    const bool turn_the_rest = turned * 2 > patch.triangles.size();
    for (int t : patch.triangles)
      if ((turn[t] == 1) != turn_the_rest) flip(soup.triangles[t]);
    flipped += turn_the_rest ? patch.triangles.size() - turned : turned;
    patches.push_back(std::move(patch));
  }
  return patches;
}

double patch_six_volume(const TriangleSoup& soup, const Patch& patch, const Vec3& origin) {
  double six = 0.0;
  for (int t : patch.triangles) {
    const auto& tri = soup.triangles[t];
    const Vec3 a = soup.vertices[tri[0]] - origin;
    six += a.dot((soup.vertices[tri[1]] - origin).cross(soup.vertices[tri[2]] - origin));
  }
  return six;
}

// Parity of crossings of a ray from p with the patch: odd means p is inside it.
bool inside(const TriangleSoup& soup, const Patch& patch, const Vec3& p) {
  // An irrational-looking direction makes hitting an edge or vertex exactly practically impossible.
  const Vec3 dir = Vec3(0.5773502691896258, 0.5773502691896257, 0.5773502691896259).normalized() +
                   Vec3(1e-3, -2e-3, 3e-3);
  int crossings = 0;
  for (int t : patch.triangles) {
    const auto& tri = soup.triangles[t];
    const Vec3& a = soup.vertices[tri[0]];
    const Vec3 e1 = soup.vertices[tri[1]] - a;
    const Vec3 e2 = soup.vertices[tri[2]] - a;
    const Vec3 h = dir.cross(e2);
    const double det = e1.dot(h);
    if (det == 0.0) continue;
    const Vec3 s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3 q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0.0 || u + v > 1.0) continue;
    if (e2.dot(q) / det > 0.0) ++crossings;
  }
  return crossings % 2 == 1;
}

// Closed patches should enclose positive volume, except cavities (inside an odd number of other
// shells), which should enclose negative volume. Open patches have no inside and stay as they are.
std::size_t turn_outward(TriangleSoup& soup, const std::vector<Patch>& patches) {
  Vec3 origin = Vec3::Zero();
  for (const Vec3& p : soup.vertices)
    if (p.allFinite()) origin = p;  // any finite point works for closed patches; one keeps precision
  std::vector<int> closed;
  for (std::size_t i = 0; i < patches.size(); ++i)
    if (patches[i].closed) closed.push_back(static_cast<int>(i));
  std::size_t turned = 0;
  for (int i : closed) {
    const Patch& patch = patches[i];
    const Vec3 probe = soup.vertices[soup.triangles[patch.triangles.front()][0]];
    int depth = 0;
    for (int j : closed)
      if (j != i && patches[j].box.contains(probe) && inside(soup, patches[j], probe)) ++depth;
    const double six = patch_six_volume(soup, patch, origin);
    const bool want_positive = depth % 2 == 0;
    if (six != 0.0 && (six > 0.0) != want_positive) {
      for (int t : patch.triangles) flip(soup.triangles[t]);
      ++turned;
    }
  }
  return turned;
}

}  // namespace

RepairLog repair(TriangleSoup& soup) {
  RepairLog log;
  log.welded_vertices = weld_within(soup, 1e-9 * detail::finite_diagonal(soup));
  log.dropped_degenerate = drop_degenerate(soup);
  log.dropped_duplicate = drop_duplicates(soup);
  const std::vector<Patch> patches = orient_patches(soup, log.flipped_triangles);
  log.flipped_components = turn_outward(soup, patches);
  return log;
}

}  // namespace splitprint::core

#include "soup_topology.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace splitprint::core::detail {

std::vector<EdgeUse> sorted_edge_uses(const TriangleSoup& soup, const std::vector<char>& use_triangle) {
  std::vector<EdgeUse> uses;
  uses.reserve(soup.triangles.size() * 3);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    if (!use_triangle[t]) continue;
    const auto& tri = soup.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k];
      const int b = tri[(k + 1) % 3];
      uses.push_back({std::min(a, b), std::max(a, b), static_cast<int>(t), a < b});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.triangle < y.triangle;
  });
  return uses;
}

double triangle_area(const TriangleSoup& soup, const std::array<int, 3>& t) {
  const Vec3& a = soup.vertices[t[0]];
  return 0.5 * (soup.vertices[t[1]] - a).cross(soup.vertices[t[2]] - a).norm();
}

bool has_repeated_index(const std::array<int, 3>& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

double finite_diagonal(const TriangleSoup& soup) {
  Vec3 lo = Vec3::Constant(INFINITY);
  Vec3 hi = Vec3::Constant(-INFINITY);
  for (const Vec3& p : soup.vertices) {
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi.array() >= lo.array()).all() ? (hi - lo).norm() : 0.0;
}

double degenerate_area_limit(const TriangleSoup& soup) {
  const double diagonal = finite_diagonal(soup);
  return 1e-14 * diagonal * diagonal;
}

UnionFind::UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }

int UnionFind::find(int x) {
  while (parent_[x] != x) {
    parent_[x] = parent_[parent_[x]];
    x = parent_[x];
  }
  return x;
}

void UnionFind::unite(int a, int b) {
  a = find(a);
  b = find(b);
  if (a != b) parent_[std::max(a, b)] = std::min(a, b);
}

}  // namespace splitprint::core::detail

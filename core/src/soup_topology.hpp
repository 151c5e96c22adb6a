#pragma once
// Private: the edge structure of a triangle soup, shared by validation and repair.

#include <splitprint/core/mesh.hpp>

#include <cstddef>
#include <vector>

namespace splitprint::core::detail {

// One triangle's use of an undirected edge lo < hi; forward when the triangle runs lo -> hi.
struct EdgeUse {
  int lo;
  int hi;
  int triangle;
  bool forward;
};

// Every edge use of the triangles whose flag is set, sorted so the uses of one edge are adjacent.
std::vector<EdgeUse> sorted_edge_uses(const TriangleSoup& soup, const std::vector<char>& use_triangle);

// Calls f(first, last) for each run of uses of the same edge.
template <typename F>
void for_each_edge(const std::vector<EdgeUse>& uses, F&& f) {
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i + 1;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    f(i, j);
    i = j;
  }
}

double triangle_area(const TriangleSoup& soup, const std::array<int, 3>& t);
bool has_repeated_index(const std::array<int, 3>& t);
// Below this area a triangle counts as degenerate: tiny against the squared model size.
double degenerate_area_limit(const TriangleSoup& soup);
// Diagonal of the box around the finite vertices (0 when there are none).
double finite_diagonal(const TriangleSoup& soup);

class UnionFind {
 public:
  explicit UnionFind(std::size_t n);
  int find(int x);
  void unite(int a, int b);

 private:
  std::vector<int> parent_;
};

}  // namespace splitprint::core::detail

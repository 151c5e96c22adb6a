#include "section_capping.hpp"

#include <splitprint/core/errors.hpp>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace splitprint::core::detail {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
struct PointId {
  int id = -1;  // index into the caller's points; -1 until set
};
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<PointId, Kernel>;
struct FaceNesting {
  int depth = -1;  // how many loops enclose the face; -1 until visited
};
using FaceBase = CGAL::Constrained_triangulation_face_base_2<
    Kernel, CGAL::Triangulation_face_base_with_info_2<FaceNesting, Kernel>>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
// Section loops of a valid solid never cross; crossing constraints mean a self-intersecting mesh,
// reported rather than resolved with constructed points the cut surface would not share.
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds,
                                                        CGAL::No_constraint_intersection_requiring_constructions_tag>;

// Nesting depth by flood fill from the infinite face: crossing a constrained edge goes one deeper.
void mark_nesting(Cdt& cdt) {
  std::vector<Cdt::Face_handle> current{cdt.infinite_face()};
  std::vector<Cdt::Face_handle> deeper;
  for (int depth = 0; !current.empty(); ++depth) {
    while (!current.empty()) {
      const Cdt::Face_handle f = current.back();
      current.pop_back();
      if (f->info().depth >= 0) continue;
      f->info().depth = depth;
      for (int i = 0; i < 3; ++i) {
        const Cdt::Face_handle n = f->neighbor(i);
        if (n->info().depth >= 0) continue;
        (cdt.is_constrained(Cdt::Edge(f, i)) ? deeper : current).push_back(n);
      }
    }
    std::swap(current, deeper);
  }
}

double twice_area(const Kernel::Point_2& a, const Kernel::Point_2& b, const Kernel::Point_2& c) {
  return std::abs((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
}

// A constrained Delaunay triangle may be a sliver between three nearly collinear loop points when
// the constraints hide every other point from it. Where its free (longest) edge borders another
// cap triangle across a convex quad, flipping that edge gives two triangles of larger area.
void flip_slivers(Cdt& cdt) {
  constexpr double kSliver = 0.1;  // height over longest edge below which a triangle is a sliver
  for (int pass = 0; pass < 4; ++pass) {
    bool flipped = false;
    for (Cdt::Face_handle f : cdt.finite_face_handles()) {
      if (f->info().depth % 2 == 0) continue;
      const Kernel::Point_2* p[3] = {&f->vertex(0)->point(), &f->vertex(1)->point(), &f->vertex(2)->point()};
      int longest = 0;
      double longest_sq = 0.0;
      for (int i = 0; i < 3; ++i) {
        const double sq = CGAL::squared_distance(*p[(i + 1) % 3], *p[(i + 2) % 3]);
        if (sq > longest_sq) {
          longest_sq = sq;
          longest = i;
        }
      }
      const double area2 = twice_area(*p[0], *p[1], *p[2]);
      if (area2 >= kSliver * longest_sq || cdt.is_constrained(Cdt::Edge(f, longest))) continue;
      const Cdt::Face_handle n = f->neighbor(longest);
      if (cdt.is_infinite(n)) continue;
      const Kernel::Point_2& apex = *p[longest];
      const Kernel::Point_2& a = *p[(longest + 1) % 3];
      const Kernel::Point_2& b = *p[(longest + 2) % 3];
      const Kernel::Point_2& q = n->vertex(n->index(f))->point();
      // The quad apex-a-q-b is convex when apex and q lie strictly on opposite sides of a-b and a
      // and b strictly on opposite sides of apex-q.
      if (CGAL::orientation(a, b, apex) == CGAL::orientation(a, b, q) || CGAL::collinear(a, b, q) ||
          CGAL::orientation(apex, q, a) == CGAL::orientation(apex, q, b) || CGAL::collinear(apex, q, a) ||
          CGAL::collinear(apex, q, b)) {
        continue;
      }
      if (std::min(twice_area(apex, a, q), twice_area(apex, q, b)) <= area2) continue;
      Cdt::Face_handle flip_face = f;
      cdt.flip(flip_face, longest);
      flipped = true;
    }
    if (!flipped) return;
  }
}

}  // namespace

std::vector<std::vector<int>> chain_loops(const std::vector<std::array<int, 2>>& segments) {
  std::vector<int> order(segments.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return segments[a][0] < segments[b][0]; });
  std::vector<char> used(segments.size(), 0);
  // An unused segment starting at `id`, or -1.
  auto unused_from = [&](int id) {
    auto it = std::lower_bound(order.begin(), order.end(), id,
                               [&](int s, int v) { return segments[s][0] < v; });
    for (; it != order.end() && segments[*it][0] == id; ++it) {
      if (!used[*it]) return *it;
    }
    return -1;
  };
  std::vector<std::vector<int>> loops;
  for (int start : order) {
    if (used[start]) continue;
    std::vector<int>& loop = loops.emplace_back();
    int s = start;
    while (true) {
      used[s] = 1;
      loop.push_back(segments[s][0]);
      if (segments[s][1] == segments[start][0]) break;
      s = unused_from(segments[s][1]);
      if (s < 0) {
        throw InvalidMesh("the cut's section does not close up: the input mesh is not closed");
      }
    }
  }
  return loops;
}

std::vector<std::array<int, 3>> triangulate_section(const std::vector<Vec3>& points,
                                                    const std::vector<std::vector<int>>& loops,
                                                    const Plane& plane) {
  std::vector<std::array<int, 3>> triangles;
  if (loops.empty()) return triangles;
  // (u, w, normal) is right-handed, so counter-clockwise in (u, w) is counter-clockwise seen from
  // the normal's side.
  const Vec3 u = plane.normal.unitOrthogonal();
  const Vec3 w = plane.normal.cross(u);
  Cdt cdt;
  try {
    for (const auto& loop : loops) {
      Cdt::Vertex_handle first;
      Cdt::Vertex_handle previous;
      for (int id : loop) {
        const Vec3& p = points[id];
        // Consecutive loop points are neighbours: hinting with the previous one makes location cheap.
        const Cdt::Face_handle hint = previous != Cdt::Vertex_handle() ? previous->face() : Cdt::Face_handle();
        const Cdt::Vertex_handle v = cdt.insert(Kernel::Point_2(p.dot(u), p.dot(w)), hint);
        if (v->info().id < 0) {
          v->info().id = id;
        } else if (v->info().id != id) {
          throw InvalidMesh("two distinct points of the cut's section coincide: the input mesh touches "
                            "or intersects itself in the cutting plane");
        }
        if (previous == Cdt::Vertex_handle()) {
          first = v;
        } else {
          cdt.insert_constraint(previous, v);
        }
        previous = v;
      }
      cdt.insert_constraint(previous, first);
    }
  } catch (const Cdt::Intersection_of_constraints_exception&) {
    throw InvalidMesh("the cut's section loops cross each other: the input mesh intersects itself "
                      "in the cutting plane");
  }
  mark_nesting(cdt);
  flip_slivers(cdt);
  for (auto f : cdt.finite_face_handles()) {
    if (f->info().depth % 2 == 0) continue;
    triangles.push_back({f->vertex(0)->info().id, f->vertex(1)->info().id, f->vertex(2)->info().id});
  }
  return triangles;
}

}  // namespace splitprint::core::detail

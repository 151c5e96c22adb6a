#include "section_capping.hpp"

#include <splitprint/core/errors.hpp>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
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
  for (auto f : cdt.finite_face_handles()) {
    if (f->info().depth % 2 == 0) continue;
    triangles.push_back({f->vertex(0)->info().id, f->vertex(1)->info().id, f->vertex(2)->info().id});
  }
  return triangles;
}

}  // namespace splitprint::core::detail

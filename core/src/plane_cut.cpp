#include "closed_components.hpp"
#include "deferred_cut.hpp"
#include "section_capping.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <functional>
#include <span>
#include <vector>

namespace splitprint::core {

namespace {

using Triangle = std::array<int, 3>;
using Segment = std::array<int, 2>;

// Vertices closer to the plane than this fraction of the bounding-box diagonal count as lying in
// it: they are shared by both sides instead of spawning sliver triangles next to a crossing point.
// Crossing points then lie at least this far from every vertex (|d| <= edge length), which keeps
// the pieces and cap triangles next to them well clear of degenerate (area ~ tolerance²).
constexpr double kOnPlaneTolerance = 1e-6;

// The input surface split along the plane. Point ids below the mesh's vertex count are its
// vertices; the rest are edge crossings. Every input face goes whole to one side or is split
// into pieces on both; a face lying in the plane goes to the side its material is on (its outward
// normal points away from it), so the section is the same for both sides.
struct SplitSurface {
  std::vector<Vec3> points;
  std::vector<Triangle> above;
  std::vector<Triangle> below;
  // The border of the part above, as directed edges: counter-clockwise around the material seen
  // from the normal's side. The part below has the same border reversed.
  std::vector<Segment> section;
  // Per input halfedge of a face that went whole to one side, where it went: 3t + k + 1 when the
  // face is triangle t above and the halfedge runs from its corner k, -(3t + k + 1) below, 0 for
  // the halfedges of split faces. A whole face's triangle has the face's halfedges in order, from
  // its first halfedge on.
  std::vector<int> whole_slot;
  // Working arrays: signed distance and side (-1, 0, +1) per vertex, crossing point id per edge.
  std::vector<double> distance;
  std::vector<signed char> side;
  std::vector<int> crossing_of_edge;
};

// Everything a cut allocates besides its result, kept per thread between calls: repeated cuts then
// reuse warm memory instead of faulting in megabytes of fresh pages each time.
struct CutWorkspace {
  SplitSurface split;
  detail::ComponentScratch components_above, components_below;  // one each: the sides may be built side by side
  std::vector<int> known_above, known_below;  // pair_whole_faces' pairs per side
};

CutWorkspace& workspace() {
  thread_local CutWorkspace w;
  return w;
}

// tolerance < 0: kOnPlaneTolerance of the mesh's bounding-box diagonal.
void split_surface(const Mesh& mesh, const Plane& plane, double tolerance, bool keep_pieces, SplitSurface& out) {
  const std::size_t n_vertices = mesh.n_vertices();
  out.points.assign(mesh.points(), mesh.points() + n_vertices);
  out.above.clear();
  out.below.clear();
  out.section.clear();
  if (n_vertices == 0) return;

  auto& distance = out.distance;
  distance.resize(n_vertices);
  Vec3 lo = out.points[0];
  Vec3 hi = out.points[0];
  for (std::size_t v = 0; v < n_vertices; ++v) {
    const Vec3& p = out.points[v];
    distance[v] = plane.signed_distance(p);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (tolerance < 0.0) tolerance = kOnPlaneTolerance * (hi - lo).norm();
  auto& side = out.side;
  side.resize(n_vertices);
  for (std::size_t v = 0; v < n_vertices; ++v) {
    side[v] = distance[v] > tolerance ? 1 : distance[v] < -tolerance ? -1 : 0;
  }

  auto& crossing_of_edge = out.crossing_of_edge;
  crossing_of_edge.assign(mesh.n_edges(), -1);
  // The point where the halfedge's edge crosses the plane; its endpoints lie on opposite sides.
  // Computed once per edge, from its upper end, so both faces of the edge share it exactly.
  auto crossing = [&](Mesh::HalfedgeHandle h) {
    int& id = crossing_of_edge[h.idx() >> 1];
    if (id < 0) {
      int a = mesh.from_vertex_handle(h).idx();
      int b = mesh.to_vertex_handle(h).idx();
      if (side[a] < 0) std::swap(a, b);
      const double t = distance[a] / (distance[a] - distance[b]);
      id = static_cast<int>(out.points.size());
      out.points.push_back(out.points[a] + t * (out.points[b] - out.points[a]));
    }
    return id;
  };
  // Side of a face lying in the plane: that of its material, opposite to its outward normal. The
  // corners are taken from the lowest id on, so the face and its neighbours agree to the last bit.
  auto coplanar_side = [&](int a, int b, int c) {
    while (a > b || a > c) {
      std::swap(a, b);
      std::swap(b, c);
    }
    const Vec3& pa = out.points[a];
    return (out.points[b] - pa).cross(out.points[c] - pa).dot(plane.normal) > 0.0 ? -1 : 1;
  };
  // Side of the face across halfedge h, whose edge lies in the plane.
  auto side_across = [&](Mesh::HalfedgeHandle h) {
    const auto o = mesh.opposite_halfedge_handle(h);
    const int a = mesh.from_vertex_handle(o).idx();
    const int b = mesh.to_vertex_handle(o).idx();
    const int c = mesh.to_vertex_handle(mesh.next_halfedge_handle(o)).idx();
    return side[c] != 0 ? side[c] : coplanar_side(a, b, c);
  };
  auto emit = [&](int to_side, const Triangle& t) {
    if (keep_pieces) (to_side > 0 ? out.above : out.below).push_back(t);
  };
  if (keep_pieces) out.whole_slot.assign(mesh.n_halfedges(), 0);

  for (auto f : mesh.faces()) {
    const auto h0 = mesh.halfedge_handle(f);
    const auto h1 = mesh.next_halfedge_handle(h0);
    const auto h2 = mesh.next_halfedge_handle(h1);
    const std::array<Mesh::HalfedgeHandle, 3> he{h0, h1, h2};  // he[k] runs from v[k] to v[k+1]
    const Triangle v{mesh.from_vertex_handle(h0).idx(), mesh.to_vertex_handle(h0).idx(),
                     mesh.to_vertex_handle(h1).idx()};
    const std::array<int, 3> s{side[v[0]], side[v[1]], side[v[2]]};
    const bool has_above = s[0] > 0 || s[1] > 0 || s[2] > 0;
    const bool has_below = s[0] < 0 || s[1] < 0 || s[2] < 0;

    if (!has_above || !has_below) {
      const int face_side = has_above ? 1 : has_below ? -1 : coplanar_side(v[0], v[1], v[2]);
      if (keep_pieces) {
        const int t = static_cast<int>((face_side > 0 ? out.above : out.below).size());
        for (int k = 0; k < 3; ++k) out.whole_slot[static_cast<std::size_t>(he[k].idx())] = face_side * (3 * t + k + 1);
      }
      emit(face_side, v);
      // Edges in the plane between a face above and one below border the section.
      if (face_side > 0) {
        for (int k = 0; k < 3; ++k) {
          if (s[k] == 0 && s[(k + 1) % 3] == 0 && side_across(he[k]) < 0) {
            out.section.push_back({v[k], v[(k + 1) % 3]});
          }
        }
      }
      continue;
    }

    const int zero = s[0] == 0 ? 0 : s[1] == 0 ? 1 : s[2] == 0 ? 2 : -1;
    if (zero >= 0) {
      // One vertex z in the plane, the opposite edge x-y crossing it at p: two triangles.
      const int z = v[zero];
      const int x = v[(zero + 1) % 3];
      const int y = v[(zero + 2) % 3];
      const int p = crossing(he[(zero + 1) % 3]);
      const int x_side = s[(zero + 1) % 3];
      emit(x_side, {z, x, p});
      emit(-x_side, {z, p, y});
      out.section.push_back(x_side > 0 ? Segment{p, z} : Segment{z, p});
      continue;
    }

    // Vertex a alone on its side: a triangle a-p-q there, a quad p-b-c-q on the other side.
    const int lone = s[0] != s[1] && s[0] != s[2] ? 0 : s[1] != s[0] ? 1 : 2;
    const int a = v[lone];
    const int b = v[(lone + 1) % 3];
    const int c = v[(lone + 2) % 3];
    const int p = crossing(he[lone]);
    const int q = crossing(he[(lone + 2) % 3]);
    const int a_side = s[lone];
    emit(a_side, {a, p, q});
    // The shorter diagonal keeps the quad's triangles well shaped.
    if ((out.points[p] - out.points[c]).squaredNorm() <= (out.points[b] - out.points[q]).squaredNorm()) {
      emit(-a_side, {p, b, c});
      emit(-a_side, {p, c, q});
    } else {
      emit(-a_side, {p, b, q});
      emit(-a_side, {b, c, q});
    }
    out.section.push_back(a_side > 0 ? Segment{p, q} : Segment{q, p});
  }
}

// The opposite of every halfedge of each side's triangles that the mesh pairs already: a whole
// face's halfedge whose opposite's face went whole to the same side (-1 for the rest, which
// closed_components pairs by search: the split faces' pieces, the cap, the whole faces beside them).
// The cap's triangles, added to the sides after these, have none. OpenMesh stores a halfedge and its
// opposite side by side, so this is one pass over the slots.
void pair_whole_faces(const SplitSurface& split, std::vector<int>& above, std::vector<int>& below) {
  above.assign(3 * split.above.size(), -1);
  below.assign(3 * split.below.size(), -1);
  const std::vector<int>& slot = split.whole_slot;
  for (std::size_t h = 0; h + 1 < slot.size(); h += 2) {
    const int a = slot[h];
    const int b = slot[h + 1];
    if (a > 0 && b > 0) {
      above[static_cast<std::size_t>(a - 1)] = b - 1;
      above[static_cast<std::size_t>(b - 1)] = a - 1;
    } else if (a < 0 && b < 0) {
      below[static_cast<std::size_t>(-a - 1)] = -b - 1;
      below[static_cast<std::size_t>(-b - 1)] = -a - 1;
    }
  }
}

// Area of the triangles projected onto the plane.
double area_in_plane(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, const Plane& plane) {
  double area = 0.0;
  for (const auto& t : triangles) {
    area += 0.5 * std::abs((points[t[1]] - points[t[0]]).cross(points[t[2]] - points[t[0]]).dot(plane.normal));
  }
  return area;
}

}  // namespace

CutResult plane_cut(const Mesh& mesh, const Plane& plane) { return plane_cut(mesh, plane, -1.0); }

CutResult plane_cut(const Mesh& mesh, const Plane& plane, double on_plane_tolerance) {
  return plane_cut(mesh, plane, on_plane_tolerance, [](std::size_t n, const std::function<void(std::size_t)>& body) {
    for (std::size_t i = 0; i < n; ++i) body(i);
  });
}

namespace {

// parallel(2, …) over two steps, rethrowing the first step's exception before the second's, as
// running them in order would.
void both(const ParallelFor& parallel, const std::function<void()>& first, const std::function<void()>& second) {
  std::exception_ptr failed[2];
  parallel(2, [&](std::size_t i) {
    try {
      (i == 0 ? first : second)();
    } catch (...) {
      failed[i] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : failed) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace

namespace {

// The surface split, the section capped and the whole faces' pairs known: all either side's meshes
// are built from, in the workspace. Returns the cap's area.
double split_and_cap(const Mesh& mesh, const Plane& plane, double on_plane_tolerance, const ParallelFor& parallel,
                     CutWorkspace& work) {
  SplitSurface& split = work.split;
  split_surface(mesh, plane, on_plane_tolerance, /*keep_pieces=*/true, split);
  std::vector<Triangle> cap;
  // The mesh's own connectivity pairs most halfedges; only those near the section are searched.
  both(
      parallel, [&] { cap = detail::triangulate_section(split.points, detail::chain_loops(split.section), plane); },
      [&] { pair_whole_faces(split, work.known_above, work.known_below); });
  // The cap faces down (outward) for the part above, up for the part below.
  for (const Triangle& t : cap) {
    split.above.push_back({t[0], t[2], t[1]});
    split.below.push_back(t);
  }
  work.known_above.resize(3 * split.above.size(), -1);
  work.known_below.resize(3 * split.below.size(), -1);
  return area_in_plane(split.points, cap, plane);
}

// One side's meshes (+1 above, -1 below) from the workspace.
std::vector<Mesh> build_side(CutWorkspace& work, int side) {
  SplitSurface& split = work.split;
  // A vertex off the plane keeps its whole fan on its side: only points in the plane can pinch.
  const std::span<const signed char> one_fan(split.side);
  return side > 0 ? detail::closed_components(split.points, split.above, work.components_above, work.known_above, one_fan)
                  : detail::closed_components(split.points, split.below, work.components_below, work.known_below, one_fan);
}

}  // namespace

CutResult plane_cut(const Mesh& mesh, const Plane& plane, double on_plane_tolerance, const ParallelFor& parallel) {
  CutWorkspace& work = workspace();
  CutResult result;
  result.cap_area = split_and_cap(mesh, plane, on_plane_tolerance, parallel, work);
  both(
      parallel, [&] { result.above = build_side(work, +1); }, [&] { result.below = build_side(work, -1); });
  return result;
}

namespace detail {

CutResult plane_cut_building_one_side(const Mesh& mesh, const Plane& plane, double on_plane_tolerance,
                                      const ParallelFor& parallel, int built_side, UnbuiltSide& unbuilt) {
  CutWorkspace& work = workspace();
  CutResult result;
  result.cap_area = split_and_cap(mesh, plane, on_plane_tolerance, parallel, work);
  (built_side > 0 ? result.above : result.below) = build_side(work, built_side);
  // The other side's makings are moved out (the workspace regrows them for the next cut), not copied.
  SplitSurface& split = work.split;
  unbuilt.points_ = std::move(split.points);
  unbuilt.triangles_ = std::move(built_side > 0 ? split.below : split.above);
  unbuilt.known_opposite_ = std::move(built_side > 0 ? work.known_below : work.known_above);
  unbuilt.one_fan_ = std::move(split.side);
  return result;
}

std::vector<Mesh> UnbuiltSide::build() const {
  thread_local ComponentScratch scratch;
  return closed_components(points_, triangles_, scratch, known_opposite_, one_fan_);
}

}  // namespace detail

std::vector<std::vector<Vec3>> section_loops(const Mesh& mesh, const Plane& plane) {
  SplitSurface& split = workspace().split;
  split_surface(mesh, plane, -1.0, /*keep_pieces=*/false, split);
  std::vector<std::vector<Vec3>> loops;
  for (const auto& ids : detail::chain_loops(split.section)) {
    auto& loop = loops.emplace_back();
    loop.reserve(ids.size());
    for (int id : ids) loop.push_back(split.points[id]);
  }
  return loops;
}

}  // namespace splitprint::core

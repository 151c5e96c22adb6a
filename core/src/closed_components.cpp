#include "closed_components.hpp"

#include <splitprint/core/errors.hpp>

#include <numeric>

namespace splitprint::core::detail {

namespace {

using Triangles = std::vector<std::array<int, 3>>;

// Halfedge h = 3*t + k runs from corner k to corner k+1 of triangle t. (One remainder each: the
// walks around a vertex chain prev_halfedge through loads, and a second division lengthened it.)
int prev_halfedge(int h) { return h % 3 == 0 ? h + 2 : h - 1; }
int next_halfedge(int h) { return h % 3 == 2 ? h - 2 : h + 1; }

// scratch.opposite[h] for every halfedge: `known`'s where it has one (if given), the others found
// through a per-vertex list of the outgoing halfedges still unpaired. A plane cut leaves few of those,
// so they are listed first and only the list is walked.
void pair_halfedges(std::size_t n_points, const Triangles& tris, const std::vector<int>* known,
                    ComponentScratch& scratch) {
  auto& opposite = scratch.opposite;
  if (known != nullptr) {
    opposite.assign(known->begin(), known->end());
  } else {
    opposite.assign(tris.size() * 3, -1);
  }
  auto& unpaired = scratch.unpaired;
  unpaired.clear();
  for (std::size_t h = 0; h < opposite.size(); ++h) {
    if (opposite[h] < 0) unpaired.push_back(static_cast<int>(h));
  }
  auto from = [&](int h) { return tris[static_cast<std::size_t>(h / 3)][static_cast<std::size_t>(h % 3)]; };
  auto to = [&](int h) { return tris[static_cast<std::size_t>(h / 3)][static_cast<std::size_t>((h + 1) % 3)]; };
  auto& first_out = scratch.first_out;
  first_out.assign(n_points + 1, 0);
  for (int h : unpaired) ++first_out[from(h) + 1];
  std::partial_sum(first_out.begin(), first_out.end(), first_out.begin());
  auto& outgoing = scratch.outgoing;
  outgoing.resize(unpaired.size());
  // first_out[v] serves as v's fill cursor and ends up at v's end...
  for (int h : unpaired) outgoing[first_out[from(h)]++] = {to(h), h};
  // ...so shifting it back one vertex restores the starts.
  for (std::size_t v = n_points; v > 0; --v) first_out[v] = first_out[v - 1];
  first_out[0] = 0;

  for (int h : unpaired) {
    if (opposite[h] >= 0) continue;
    const int a = from(h);
    const int b = to(h);
    int found = -1;
    for (int i = first_out[b]; i < first_out[b + 1]; ++i) {
      if (outgoing[i].to != a) continue;
      if (found >= 0 || opposite[outgoing[i].halfedge] >= 0) {
        throw InvalidMesh("the cut produced an edge shared by more than two faces or traversed twice "
                          "the same way: the input mesh is not an oriented 2-manifold");
      }
      found = outgoing[i].halfedge;
    }
    if (found < 0) {
      throw InvalidMesh("the cut produced an open edge: the input mesh is not closed and "
                        "consistently oriented");
    }
    opposite[h] = found;
    opposite[found] = h;
  }
}

// scratch.component per triangle (flood fill across paired edges); returns the component count.
int label_components(std::size_t n_tris, ComponentScratch& scratch) {
  auto& component = scratch.component;
  auto& stack = scratch.stack;
  component.assign(n_tris, -1);
  int count = 0;
  for (std::size_t seed = 0; seed < n_tris; ++seed) {
    if (component[seed] >= 0) continue;
    component[seed] = count;
    stack.push_back(static_cast<int>(seed));
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int n = scratch.opposite[3 * t + k] / 3;
        if (component[n] < 0) {
          component[n] = count;
          stack.push_back(n);
        }
      }
    }
    ++count;
  }
  return count;
}

// Fills the empty `mesh` with component triangles by_component[t_begin, t_end). (In place: OpenMesh's
// meshes have no move constructor, so returning one into a vector would copy it.)
void build_component(const std::vector<Vec3>& points, const Triangles& triangles, int t_begin, int t_end,
                     std::span<const signed char> one_fan, ComponentScratch& scratch, Mesh& mesh) {
  const auto& opposite = scratch.opposite;
  const auto& by_component = scratch.by_component;
  auto& local_vertex = scratch.local_vertex;
  auto& om_halfedge = scratch.om_halfedge;
  auto& source_point = scratch.source_point;
  auto& fan_start = scratch.fan_start;
  auto& point_vertex = scratch.point_vertex;
  // One output vertex per fan of triangles around a point, numbered in the order the halfedges
  // first reach it. A point known to have one fan takes its vertex from point_vertex; the others
  // are walked around, which marks the fan's halfedges (the walk chases a load per halfedge).
  source_point.clear();
  fan_start.clear();
  for (int i = t_begin; i < t_end; ++i) {
    const int t = by_component[i];
    for (int k = 0; k < 3; ++k) {
      const int h = 3 * t + k;
      if (local_vertex[h] >= 0) continue;
      const int p = triangles[t][k];
      if (static_cast<std::size_t>(p) < one_fan.size() && one_fan[p] != 0) {
        int& vertex = point_vertex[p];
        if (vertex < 0) {
          vertex = static_cast<int>(source_point.size());
          source_point.push_back(p);
          fan_start.push_back(h);
        }
        local_vertex[h] = vertex;
        continue;
      }
      const int id = static_cast<int>(source_point.size());
      source_point.push_back(p);
      fan_start.push_back(h);
      int g = h;
      do {
        local_vertex[g] = id;
        g = opposite[prev_halfedge(g)];
      } while (g != h);
    }
  }
  // point_vertex is all -1 again for the next component.
  for (int p : source_point) {
    if (static_cast<std::size_t>(p) < one_fan.size()) point_vertex[p] = -1;
  }

  // Closed: every edge has two halfedges, so a component of n triangles has 3n/2 edges. Sizing the
  // arrays once and filling the connectivity in place avoids add_face's fan searches.
  const int n_tris = t_end - t_begin;
  mesh.resize(source_point.size(), static_cast<std::size_t>(n_tris) * 3 / 2, n_tris);
  for (std::size_t v = 0; v < source_point.size(); ++v) {
    mesh.set_point(Mesh::VertexHandle(static_cast<int>(v)), points[source_point[v]]);
  }
  int n_edges = 0;
  for (int i = t_begin; i < t_end; ++i) {
    for (int k = 0; k < 3; ++k) {
      const int h = 3 * by_component[i] + k;
      const int o = opposite[h];
      if (h > o) continue;
      const int e = n_edges++;
      om_halfedge[h] = 2 * e;
      om_halfedge[o] = 2 * e + 1;
      mesh.set_vertex_handle(Mesh::HalfedgeHandle(2 * e), Mesh::VertexHandle(local_vertex[o]));
      mesh.set_vertex_handle(Mesh::HalfedgeHandle(2 * e + 1), Mesh::VertexHandle(local_vertex[h]));
    }
  }
  for (int i = t_begin; i < t_end; ++i) {
    const int t = by_component[i];
    const Mesh::FaceHandle fh(i - t_begin);
    mesh.set_halfedge_handle(fh, Mesh::HalfedgeHandle(om_halfedge[3 * t]));
    for (int k = 0; k < 3; ++k) {
      const Mesh::HalfedgeHandle heh(om_halfedge[3 * t + k]);
      mesh.set_face_handle(heh, fh);
      mesh.set_next_halfedge_handle(heh, Mesh::HalfedgeHandle(om_halfedge[next_halfedge(3 * t + k)]));
    }
  }
  for (std::size_t v = 0; v < fan_start.size(); ++v) {
    mesh.set_halfedge_handle(Mesh::VertexHandle(static_cast<int>(v)),
                             Mesh::HalfedgeHandle(om_halfedge[fan_start[v]]));
  }
}

std::vector<Mesh> components_of(const std::vector<Vec3>& points, const Triangles& triangles,
                                const std::vector<int>* known_opposite, std::span<const signed char> one_fan,
                                ComponentScratch& scratch) {
  std::vector<Mesh> parts;
  if (triangles.empty()) return parts;
  pair_halfedges(points.size(), triangles, known_opposite, scratch);
  const int n_components = label_components(triangles.size(), scratch);

  // Triangles grouped by component, in input order within each.
  auto& first_tri = scratch.first_tri;
  first_tri.assign(n_components + 1, 0);
  for (int c : scratch.component) ++first_tri[c + 1];
  std::partial_sum(first_tri.begin(), first_tri.end(), first_tri.begin());
  auto& by_component = scratch.by_component;
  by_component.resize(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    by_component[first_tri[scratch.component[t]]++] = static_cast<int>(t);
  }
  for (int c = n_components; c > 0; --c) first_tri[c] = first_tri[c - 1];
  first_tri[0] = 0;

  scratch.local_vertex.assign(triangles.size() * 3, -1);
  scratch.point_vertex.assign(one_fan.size(), -1);
  scratch.om_halfedge.resize(triangles.size() * 3);
  parts.resize(static_cast<std::size_t>(n_components));
  for (int c = 0; c < n_components; ++c) {
    build_component(points, triangles, first_tri[c], first_tri[c + 1], one_fan, scratch,
                    parts[static_cast<std::size_t>(c)]);
  }
  return parts;
}

}  // namespace

std::vector<Mesh> closed_components(const std::vector<Vec3>& points, const Triangles& triangles,
                                    ComponentScratch& scratch) {
  return components_of(points, triangles, nullptr, {}, scratch);
}

std::vector<Mesh> closed_components(const std::vector<Vec3>& points, const Triangles& triangles,
                                    ComponentScratch& scratch, const std::vector<int>& known_opposite,
                                    std::span<const signed char> one_fan) {
  return components_of(points, triangles, &known_opposite, one_fan, scratch);
}

}  // namespace splitprint::core::detail

#include "closed_components.hpp"

#include <splitprint/core/errors.hpp>

#include <numeric>
#include <string>

namespace splitprint::core::detail {

namespace {

// Halfedge h = 3*t + k runs from corner k to corner k+1 of triangle t.
int from_vertex(const std::vector<std::array<int, 3>>& tris, int h) { return tris[h / 3][h % 3]; }
int to_vertex(const std::vector<std::array<int, 3>>& tris, int h) { return tris[h / 3][(h % 3 + 1) % 3]; }
int prev_halfedge(int h) { return h - h % 3 + (h % 3 + 2) % 3; }
int next_halfedge(int h) { return h - h % 3 + (h % 3 + 1) % 3; }

// opposite[h] for every halfedge, found through a per-vertex list of outgoing halfedges.
std::vector<int> pair_halfedges(std::size_t n_points, const std::vector<std::array<int, 3>>& tris) {
  const int n_half = static_cast<int>(tris.size() * 3);
  std::vector<int> first_out(n_points + 1, 0);
  for (int h = 0; h < n_half; ++h) ++first_out[from_vertex(tris, h) + 1];
  std::partial_sum(first_out.begin(), first_out.end(), first_out.begin());
  std::vector<int> outgoing(n_half);
  {
    std::vector<int> fill(first_out.begin(), first_out.end() - 1);
    for (int h = 0; h < n_half; ++h) outgoing[fill[from_vertex(tris, h)]++] = h;
  }
  std::vector<int> opposite(n_half, -1);
  for (int h = 0; h < n_half; ++h) {
    if (opposite[h] >= 0) continue;
    const int a = from_vertex(tris, h);
    const int b = to_vertex(tris, h);
    int found = -1;
    for (int i = first_out[b]; i < first_out[b + 1]; ++i) {
      const int g = outgoing[i];
      if (to_vertex(tris, g) != a) continue;
      if (found >= 0 || opposite[g] >= 0) {
        throw InvalidMesh("the cut produced an edge shared by more than two faces or traversed twice "
                          "the same way: the input mesh is not an oriented 2-manifold");
      }
      found = g;
    }
    if (found < 0) {
      throw InvalidMesh("the cut produced an open edge: the input mesh is not closed and "
                        "consistently oriented");
    }
    opposite[h] = found;
    opposite[found] = h;
  }
  return opposite;
}

// Component index per triangle (flood fill across paired edges); returns the component count.
int label_components(const std::vector<int>& opposite, std::vector<int>& component) {
  const int n_tris = static_cast<int>(component.size());
  int count = 0;
  std::vector<int> stack;
  for (int seed = 0; seed < n_tris; ++seed) {
    if (component[seed] >= 0) continue;
    component[seed] = count;
    stack.push_back(seed);
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int n = opposite[3 * t + k] / 3;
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

}  // namespace

std::vector<Mesh> closed_components(const std::vector<Vec3>& points,
                                    const std::vector<std::array<int, 3>>& triangles) {
  std::vector<Mesh> parts;
  if (triangles.empty()) return parts;
  const std::vector<int> opposite = pair_halfedges(points.size(), triangles);
  std::vector<int> component(triangles.size(), -1);
  const int n_components = label_components(opposite, component);

  // Triangles grouped by component, in input order within each.
  std::vector<int> first_tri(n_components + 1, 0);
  for (int c : component) ++first_tri[c + 1];
  std::partial_sum(first_tri.begin(), first_tri.end(), first_tri.begin());
  std::vector<int> by_component(triangles.size());
  {
    std::vector<int> fill(first_tri.begin(), first_tri.end() - 1);
    for (std::size_t t = 0; t < triangles.size(); ++t) by_component[fill[component[t]]++] = static_cast<int>(t);
  }

  const int n_half = static_cast<int>(triangles.size() * 3);
  std::vector<int> local_vertex(n_half, -1);   // the output vertex each halfedge starts from
  std::vector<int> om_halfedge(n_half, -1);    // the output halfedge index of each halfedge
  std::vector<int> source_point;               // per output vertex of the current component
  parts.reserve(n_components);
  for (int c = 0; c < n_components; ++c) {
    const int t_begin = first_tri[c];
    const int t_end = first_tri[c + 1];
    // One output vertex per fan of triangles around a point.
    source_point.clear();
    std::vector<int> fan_start;
    for (int i = t_begin; i < t_end; ++i) {
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * by_component[i] + k;
        if (local_vertex[h] >= 0) continue;
        const int id = static_cast<int>(source_point.size());
        source_point.push_back(from_vertex(triangles, h));
        fan_start.push_back(h);
        int g = h;
        do {
          local_vertex[g] = id;
          g = opposite[prev_halfedge(g)];
        } while (g != h);
      }
    }

    Mesh& mesh = parts.emplace_back();
    const int n_tris = t_end - t_begin;
    mesh.reserve(source_point.size(), static_cast<std::size_t>(n_tris) * 3 / 2, n_tris);
    for (int p : source_point) mesh.add_vertex(points[p]);
    for (int i = t_begin; i < t_end; ++i) {
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * by_component[i] + k;
        const int o = opposite[h];
        if (h > o) continue;
        const auto heh = mesh.new_edge(Mesh::VertexHandle(local_vertex[h]), Mesh::VertexHandle(local_vertex[o]));
        om_halfedge[h] = heh.idx();
        om_halfedge[o] = heh.idx() ^ 1;
      }
    }
    for (int i = t_begin; i < t_end; ++i) {
      const int t = by_component[i];
      const auto fh = mesh.new_face();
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
    mesh.update_face_normals();
  }
  return parts;
}

}  // namespace splitprint::core::detail

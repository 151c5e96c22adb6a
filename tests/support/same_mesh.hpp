#pragma once
// The same mesh to the last bit: for tests of work done side by side, or taken from a cache,
// against the same work done afresh on one thread.

#include <splitprint/core/mesh.hpp>

#include <gtest/gtest.h>

#include <vector>

namespace splitprint::test {

// Every point, and each halfedge's vertex, next halfedge and face, the same.
inline void expect_same_mesh(const core::Mesh& a, const core::Mesh& b) {
  ASSERT_EQ(a.n_vertices(), b.n_vertices());
  ASSERT_EQ(a.n_halfedges(), b.n_halfedges());
  ASSERT_EQ(a.n_faces(), b.n_faces());
  for (auto v : a.vertices()) ASSERT_EQ(a.point(v), b.point(v));
  for (auto h : a.halfedges()) {
    ASSERT_EQ(a.to_vertex_handle(h), b.to_vertex_handle(h));
    ASSERT_EQ(a.next_halfedge_handle(h), b.next_halfedge_handle(h));
    ASSERT_EQ(a.face_handle(h), b.face_handle(h));
  }
}

inline void expect_same_meshes(const std::vector<core::Mesh>& a, const std::vector<core::Mesh>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) expect_same_mesh(a[i], b[i]);
}

}  // namespace splitprint::test

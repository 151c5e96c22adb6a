#pragma once
// The core's mesh type: an OpenMesh triangle mesh with Eigen double-precision points, plus the
// few whole-mesh measures every module needs.

// Order matters: EigenVectorT.hh specialises OpenMesh's vector_traits, declared by the mesh headers.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
// clang-format off
#include <OpenMesh/Core/Geometry/EigenVectorT.hh>
// clang-format on

#include <Eigen/Core>

#include <array>
#include <vector>

namespace splitprint::core {

using Vec3 = Eigen::Vector3d;

struct MeshTraits : OpenMesh::DefaultTraits {
  using Point = Vec3;
  using Normal = Vec3;
  // No stored attributes beyond the connectivity: no face normals (every reader computes them from
  // the points, face_unit_normal), no status flags (nothing here deletes elements), no previous
  // halfedges (a triangle's is its next's next). Each would cost memory, and its filling, in every
  // mesh built or copied, and the partition search builds and copies thousands.
  VertexAttributes(OpenMesh::Attributes::None);
  FaceAttributes(OpenMesh::Attributes::None);
  EdgeAttributes(OpenMesh::Attributes::None);
  HalfedgeAttributes(OpenMesh::Attributes::None);
};

using Mesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

// An indexed triangle list as read from a file, before any topology is imposed on it.
struct TriangleSoup {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

struct BoundingBox {
  Vec3 min;
  Vec3 max;
  Vec3 extent() const { return max - min; }
  double longest_side() const { return extent().maxCoeff(); }
  double diagonal() const { return extent().norm(); }
};

// Builds a mesh from a soup. Throws InvalidMesh when a triangle cannot be added as a 2-manifold
// (complex edge or vertex): call validate() on the soup first to learn why.
Mesh mesh_from_soup(const TriangleSoup& soup);
TriangleSoup soup_from_mesh(const Mesh& mesh);

BoundingBox bounding_box(const Mesh& mesh);
// Sum of signed tetrahedron volumes against the origin: positive for a closed outward mesh.
double signed_volume(const Mesh& mesh);
double surface_area(const Mesh& mesh);
double face_area(const Mesh& mesh, Mesh::FaceHandle f);
// Unit normal from the vertex positions (meshes store none).
Vec3 face_unit_normal(const Mesh& mesh, Mesh::FaceHandle f);
// Twice the face's area times its unit normal: the cross product of its edges from its first
// corner, which face_area and face_unit_normal are made of (one product where both are needed).
Vec3 doubled_face_normal(const Mesh& mesh, Mesh::FaceHandle f);

// Applies x -> R x + t to every vertex.
void transform(Mesh& mesh, const Eigen::Matrix3d& rotation, const Vec3& translation);
void scale_uniform(Mesh& mesh, double factor);

}  // namespace splitprint::core

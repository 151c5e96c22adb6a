#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh.hpp>

#include <string>

namespace splitprint::core {

Mesh mesh_from_soup(const TriangleSoup& soup) {
  Mesh mesh;
  mesh.reserve(soup.vertices.size(), soup.triangles.size() * 3 / 2, soup.triangles.size());
  std::vector<Mesh::VertexHandle> handles;
  handles.reserve(soup.vertices.size());
  for (const Vec3& p : soup.vertices) handles.push_back(mesh.add_vertex(p));
  const int n = static_cast<int>(handles.size());
  for (std::size_t i = 0; i < soup.triangles.size(); ++i) {
    const auto& t = soup.triangles[i];
    for (int k : t) {
      if (k < 0 || k >= n) {
        throw InvalidMesh("triangle " + std::to_string(i) + " refers to vertex " + std::to_string(k) +
                          " of " + std::to_string(n));
      }
    }
    if (!mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]).is_valid()) {
      throw InvalidMesh("triangle " + std::to_string(i) +
                        " makes the mesh non-manifold (complex edge or vertex) or repeats a triangle");
    }
  }
  return mesh;
}

TriangleSoup soup_from_mesh(const Mesh& mesh) {
  TriangleSoup soup;
  soup.vertices.reserve(mesh.n_vertices());
  std::vector<int> index(mesh.n_vertices(), -1);
  for (auto v : mesh.vertices()) {
    index[v.idx()] = static_cast<int>(soup.vertices.size());
    soup.vertices.push_back(mesh.point(v));
  }
  soup.triangles.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    std::array<int, 3> t{};
    int k = 0;
    for (auto v : mesh.fv_range(f)) t[k++] = index[v.idx()];
    soup.triangles.push_back(t);
  }
  return soup;
}

BoundingBox bounding_box(const Mesh& mesh) {
  BoundingBox box{Vec3::Constant(0.0), Vec3::Constant(0.0)};
  bool first = true;
  for (auto v : mesh.vertices()) {
    const Vec3& p = mesh.point(v);
    if (first) {
      box.min = box.max = p;
      first = false;
    } else {
      box.min = box.min.cwiseMin(p);
      box.max = box.max.cwiseMax(p);
    }
  }
  return box;
}

namespace {
std::array<Vec3, 3> corners(const Mesh& mesh, Mesh::FaceHandle f) {
  auto h = mesh.halfedge_handle(f);
  const Vec3& a = mesh.point(mesh.from_vertex_handle(h));
  const Vec3& b = mesh.point(mesh.to_vertex_handle(h));
  const Vec3& c = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h)));
  return {a, b, c};
}
}  // namespace

double signed_volume(const Mesh& mesh) {
  double six_v = 0.0;
  for (auto f : mesh.faces()) {
    const auto [a, b, c] = corners(mesh, f);
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

Vec3 doubled_face_normal(const Mesh& mesh, Mesh::FaceHandle f) {
  const auto [a, b, c] = corners(mesh, f);
  return (b - a).cross(c - a);
}

double face_area(const Mesh& mesh, Mesh::FaceHandle f) { return 0.5 * doubled_face_normal(mesh, f).norm(); }

double surface_area(const Mesh& mesh) {
  double area = 0.0;
  for (auto f : mesh.faces()) area += face_area(mesh, f);
  return area;
}

Vec3 face_unit_normal(const Mesh& mesh, Mesh::FaceHandle f) {
  const Vec3 n = doubled_face_normal(mesh, f);
  const double len = n.norm();
  return len > 0.0 ? Vec3(n / len) : Vec3::Zero();
}

void transform(Mesh& mesh, const Eigen::Matrix3d& rotation, const Vec3& translation) {
  for (auto v : mesh.vertices()) mesh.set_point(v, rotation * mesh.point(v) + translation);
}

void scale_uniform(Mesh& mesh, double factor) {
  transform(mesh, Eigen::Matrix3d::Identity() * factor, Vec3::Zero());
}

}  // namespace splitprint::core

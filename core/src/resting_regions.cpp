#include "resting_regions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace splitprint::core {

namespace {

// CAD tessellations are coplanar up to rounding, curved surfaces are not.
const double kCoplanarCosine = std::cos(0.01 * std::numbers::pi / 180.0);

// Each face's unit normal and area from one product of its edges (the bits face_unit_normal and
// face_area give), and the areas summed in face order (surface_area's bits).
struct FaceMeasures {
  std::vector<Vec3> normal;
  std::vector<double> area;
  double total_area = 0.0;
};

FaceMeasures measure_faces(const Mesh& mesh) {
  FaceMeasures faces{std::vector<Vec3>(mesh.n_faces(), Vec3::Zero()), std::vector<double>(mesh.n_faces(), 0.0), 0.0};
  for (auto f : mesh.faces()) {
    const Vec3 n = doubled_face_normal(mesh, f);
    const double len = n.norm();
    if (len > 0.0) faces.normal[f.idx()] = n / len;
    faces.area[f.idx()] = 0.5 * len;
    faces.total_area += faces.area[f.idx()];
  }
  return faces;
}

std::vector<RestingCandidate> planar_regions(const Mesh& mesh, const FaceMeasures& faces, double min_area) {
  const std::vector<Vec3>& normal = faces.normal;
  const std::vector<double>& area = faces.area;
  std::vector<char> visited(mesh.n_faces(), 0);
  std::vector<Mesh::FaceHandle> queue;
  std::vector<RestingCandidate> candidates;
  for (auto seed : mesh.faces()) {
    if (visited[seed.idx()]) continue;
    const Vec3 seed_normal = normal[seed.idx()];
    Vec3 normal_sum = Vec3::Zero();  // Σ area × unit normal
    double region_area = 0.0;
    queue.assign(1, seed);
    visited[seed.idx()] = 1;
    for (std::size_t next = 0; next < queue.size(); ++next) {
      const auto f = queue[next];
      normal_sum += area[f.idx()] * normal[f.idx()];
      region_area += area[f.idx()];
      for (auto g : mesh.ff_range(f)) {
        if (visited[g.idx()] || normal[g.idx()].dot(seed_normal) < kCoplanarCosine) continue;
        visited[g.idx()] = 1;
        queue.push_back(g);
      }
    }
    const double length = normal_sum.norm();
    if (region_area >= min_area && length > 0.0) candidates.push_back({-normal_sum / length, region_area});
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const RestingCandidate& a, const RestingCandidate& b) { return a.area > b.area; });
  return candidates;
}

}  // namespace

std::vector<RestingCandidate> resting_candidates(const Mesh& mesh, double min_area) {
  return planar_regions(mesh, measure_faces(mesh), min_area);
}

std::vector<RestingCandidate> resting_candidates_by_share(const Mesh& mesh, double min_area_share) {
  const FaceMeasures faces = measure_faces(mesh);
  return planar_regions(mesh, faces, min_area_share * faces.total_area);
}

double resting_area(const Mesh& mesh, const Vec3& direction) { return RestingAreaProbe(mesh)(direction); }

RestingAreaProbe::RestingAreaProbe(const Mesh& mesh)
    : mesh_(mesh), bed_margin_(1e-6 * std::max(bounding_box(mesh).diagonal(), 1e-9)), height_(mesh.n_vertices()) {}

double RestingAreaProbe::operator()(const Vec3& direction) {
  const Vec3 d = direction.normalized();
  double lowest = std::numeric_limits<double>::infinity();
  for (auto v : mesh_.vertices()) {
    const double h = d.dot(mesh_.point(v));
    height_[static_cast<std::size_t>(v.idx())] = h;
    lowest = std::min(lowest, h);
  }
  const double bed = lowest + bed_margin_;
  // A face on the bed has every corner that low, so only the faces around the points that low are
  // looked at (a part stands on a few of its thousands of faces); summed in face order.
  std::vector<int> on_bed;
  for (auto v : mesh_.vertices()) {
    if (height_[static_cast<std::size_t>(v.idx())] > bed) continue;
    for (auto f : mesh_.vf_range(v)) {
      bool low = true;
      for (auto w : mesh_.fv_range(f)) low = low && height_[static_cast<std::size_t>(w.idx())] <= bed;
      if (low) on_bed.push_back(f.idx());
    }
  }
  std::sort(on_bed.begin(), on_bed.end());
  on_bed.erase(std::unique(on_bed.begin(), on_bed.end()), on_bed.end());
  double total = 0.0;
  for (int f : on_bed) total += face_area(mesh_, Mesh::FaceHandle(f));
  return total;
}

}  // namespace splitprint::core

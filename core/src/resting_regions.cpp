#include "resting_regions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace splitprint::core {

namespace {

// CAD tessellations are coplanar up to rounding, curved surfaces are not.
const double kCoplanarCosine = std::cos(0.01 * std::numbers::pi / 180.0);

}  // namespace

std::vector<RestingCandidate> resting_candidates(const Mesh& mesh, double min_area) {
  std::vector<Vec3> normal(mesh.n_faces(), Vec3::Zero());
  std::vector<double> area(mesh.n_faces(), 0.0);
  for (auto f : mesh.faces()) {
    normal[f.idx()] = face_unit_normal(mesh, f);
    area[f.idx()] = face_area(mesh, f);
  }
  std::vector<bool> visited(mesh.n_faces(), false);
  std::vector<Mesh::FaceHandle> queue;
  std::vector<RestingCandidate> candidates;
  for (auto seed : mesh.faces()) {
    if (visited[seed.idx()] || mesh.status(seed).deleted()) continue;
    const Vec3 seed_normal = normal[seed.idx()];
    Vec3 normal_sum = Vec3::Zero();  // Σ area × unit normal
    double region_area = 0.0;
    queue.assign(1, seed);
    visited[seed.idx()] = true;
    for (std::size_t next = 0; next < queue.size(); ++next) {
      const auto f = queue[next];
      normal_sum += area[f.idx()] * normal[f.idx()];
      region_area += area[f.idx()];
      for (auto g : mesh.ff_range(f)) {
        if (visited[g.idx()] || normal[g.idx()].dot(seed_normal) < kCoplanarCosine) continue;
        visited[g.idx()] = true;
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

double resting_area(const Mesh& mesh, const Vec3& direction) { return RestingAreas(mesh)(direction); }

RestingAreas::RestingAreas(const Mesh& mesh)
    : mesh_(mesh), points_(mesh.points(), mesh.points() + mesh.n_vertices()), first_face_(mesh.n_vertices() + 1, 0),
      eps_(1e-6 * std::max(bounding_box(mesh).diagonal(), 1e-9)) {
  for (auto f : mesh.faces()) {
    for (auto v : mesh.fv_range(f)) ++first_face_[static_cast<std::size_t>(v.idx()) + 1];
  }
  for (std::size_t v = 0; v + 1 < first_face_.size(); ++v) first_face_[v + 1] += first_face_[v];
  faces_.resize(static_cast<std::size_t>(first_face_.back()));
  std::vector<int> fill(first_face_.begin(), first_face_.end() - 1);
  for (auto f : mesh.faces()) {
    for (auto v : mesh.fv_range(f)) faces_[static_cast<std::size_t>(fill[static_cast<std::size_t>(v.idx())]++)] = f.idx();
  }
}

double RestingAreas::operator()(const Vec3& direction) const {
  const Vec3 d = direction.normalized();
  double lowest = std::numeric_limits<double>::infinity();
  for (const Vec3& p : points_) lowest = std::min(lowest, d.dot(p));
  const double bed = lowest + eps_;
  // A face on the bed has every corner that low; summed in face order, as a pass over all would.
  std::vector<int> on_bed;
  for (std::size_t v = 0; v < points_.size(); ++v) {
    if (d.dot(points_[v]) > bed) continue;
    for (int i = first_face_[v]; i < first_face_[v + 1]; ++i) {
      const Mesh::FaceHandle f(faces_[static_cast<std::size_t>(i)]);
      bool low = true;
      for (auto w : mesh_.fv_range(f)) low = low && d.dot(points_[static_cast<std::size_t>(w.idx())]) <= bed;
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

#pragma once
// Private to core: the flat faces a mesh can stand on, for the direction search and for choosing a
// part's print pose.

#include <splitprint/core/mesh.hpp>

#include <vector>

namespace splitprint::core {

struct RestingCandidate {
  Vec3 direction;  // build direction with the region on the bed: its inward normal
  double area = 0.0;
};

// Inward normals of the planar regions (edge-connected faces whose normals agree to 0.01°) of at
// least `min_area`, largest first. A region need not be the lowest part along its direction.
std::vector<RestingCandidate> resting_candidates(const Mesh& mesh, double min_area);
// The same with min_area = min_area_share × the mesh's surface_area, both from one pass over the
// faces (the direction search asks this of every piece the partition search cuts).
std::vector<RestingCandidate> resting_candidates_by_share(const Mesh& mesh, double min_area_share);

// Area of the faces lying at the lowest height along `direction` (within 1e-6 of the bounding box
// diagonal): what the part rests on when built that way; 0 on a point or an edge.
double resting_area(const Mesh& mesh, const Vec3& direction);

// resting_area of one mesh along many directions (a part choosing what to stand on tries each of its
// flat regions): the mesh's scale is measured once, and each direction's heights once.
class RestingAreaProbe {
 public:
  explicit RestingAreaProbe(const Mesh& mesh);
  double operator()(const Vec3& direction);

 private:
  const Mesh& mesh_;
  double bed_margin_;
  std::vector<double> height_;  // per vertex, along the direction asked last
};

}  // namespace splitprint::core

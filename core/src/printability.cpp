#include <splitprint/core/errors.hpp>
#include <splitprint/core/printability.hpp>

#include "printability_tolerances.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace splitprint::core {

namespace {

using printability::kCosineSlack;
using printability::kDegenerateArea2;


// The loops below run over element indices, which, unlike the mesh's element ranges, do not skip
// elements that a caller keeping status flags deleted without collecting the garbage.
bool is_deleted(const Mesh& mesh, Mesh::VertexHandle v) { return mesh.has_vertex_status() && mesh.status(v).deleted(); }
bool is_deleted(const Mesh& mesh, Mesh::FaceHandle f) { return mesh.has_face_status() && mesh.status(f).deleted(); }

constexpr double kSupportedScore = 0.0;
constexpr double kOverhangScore = 1.0;
constexpr double kUnsupportedScore = 100.0;

struct FaceScratch {
  int corner[3] = {0, 0, 0};
  bool exempt = true;     // deleted, on the bed or inside the exempt band: not judged
  bool overhang = false;  // beyond θcrit
  double down = 0.0;      // doubled-area normal · d
  double area2 = 0.0;     // doubled area
  std::uint8_t flat_sides = 0;  // bit k: side k (corner k to k + 1) lies flat enough for a ridge
};

// One byte per vertex, so that the passes' random reads of it stay in cache. Heights are
// recomputed from the points rather than stored, for the same reason.
enum VertexMark : std::uint8_t {
  kHasLowerNeighbour = 1,
  kMayHang = 2,      // off the bed with no lower neighbour: a local minimum, perhaps unsupported
  kUnsupported = 4,  // an SF violation
  kReported = 8,     // unsupported and touched by a judged face
};

// Per-thread working memory, reused between calls: the search calls this thousands of times, and
// fresh megabyte-sized buffers would cost more in page faults than the check itself. It holds no
// results from one call to the next; every entry used is rewritten first.
struct Scratch {
  std::vector<FaceScratch> face;
  std::vector<std::uint8_t> mark;
};

// The faces around a vertex (or edge) hold material above it: PrintabilityTolerance::down_slack.
bool holds_material_above(double down, double around, double down_slack) {
  return around > 0.0 && down < -down_slack * around;
}

}  // namespace

PrintabilityReport check_printable(const Mesh& mesh, const Plane& bed, double theta_crit_deg,
                                   const PrintabilityTolerance& tolerance) {
  if (!std::isfinite(theta_crit_deg) || theta_crit_deg <= 0.0 || theta_crit_deg > 180.0) {
    throw std::invalid_argument("theta_crit must be an angle in (0, 180] degrees");
  }
  const Vec3& d = bed.normal;
  const auto nv = mesh.n_vertices();
  const auto nf = mesh.n_faces();
  const Vec3* const points = mesh.points();
  auto height = [&](int v) { return d.dot(points[v]) - bed.offset; };
  PrintabilityReport report;
  thread_local Scratch scratch;
  scratch.face.resize(nf);
  scratch.mark.assign(nv, 0);
  FaceScratch* const face = scratch.face.data();
  std::uint8_t* const mark = scratch.mark.data();

  // The model size the tolerances are relative to.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < nv; ++i) {
    if (is_deleted(mesh, Mesh::VertexHandle(static_cast<int>(i)))) continue;
    lo = lo.cwiseMin(points[i]);
    hi = hi.cwiseMax(points[i]);
  }
  const double diagonal =
      tolerance.length_scale > 0.0 ? tolerance.length_scale : lo.x() <= hi.x() ? (hi - lo).norm() : 0.0;
  const double tol = printability::height_tolerance(diagonal);
  const double lower_by = tol + tolerance.support_margin;  // what makes a neighbour lower (SF)
  const double degenerate_area2 = kDegenerateArea2 * diagonal * diagonal;
  const double exempt_height = std::max(tol, tolerance.bed_exempt_height);
  const double cos_limit = std::cos(theta_crit_deg * std::numbers::pi / 180.0) - kCosineSlack;
  auto in_exempt_band = [&](double h) { return h >= -tol && h <= exempt_height; };

  // A ridge leans λ with tan λ > tan_limit; for a side rising `rise` over `length`, that is
  // rise² · (1 + tan_limit²) < length².
  const double tan_limit = std::tan(std::max(0.0, theta_crit_deg - 90.0) * std::numbers::pi / 180.0) +
                           tolerance.ridge_slack + kCosineSlack;
  const double ridge_flatness = 1.0 + tan_limit * tan_limit;

  // Faces: CPA, and which vertices have a lower neighbour (every edge is a side of some face).
  double min_cosine = 1.0;
  bool any_checked = false;
  for (std::size_t i = 0; i < nf; ++i) {
    FaceScratch& fs = face[i];
    fs = FaceScratch{};
    const Mesh::FaceHandle f(static_cast<int>(i));
    if (is_deleted(mesh, f)) continue;
    // h0's start is its opposite's end, stored beside it: with its next, two dependent loads (the
    // mesh keeps no previous halfedges, and walking to one would take three).
    const auto h0 = mesh.halfedge_handle(f);
    fs.corner[0] = mesh.from_vertex_handle(h0).idx();
    fs.corner[1] = mesh.to_vertex_handle(h0).idx();
    fs.corner[2] = mesh.to_vertex_handle(mesh.next_halfedge_handle(h0)).idx();
    const Vec3& p0 = points[fs.corner[0]];
    const Vec3 n = (points[fs.corner[1]] - p0).cross(points[fs.corner[2]] - p0);
    fs.area2 = n.norm();
    fs.down = n.dot(d);
    const double h[3] = {height(fs.corner[0]), height(fs.corner[1]), height(fs.corner[2])};
    bool all_exempt = true;  // every face lying on the bed is also in the band
    for (int k = 0; k < 3; ++k) {
      const int next = (k + 1) % 3;
      if (h[next] < h[k] - lower_by) mark[fs.corner[k]] |= kHasLowerNeighbour;
      if (h[k] < h[next] - lower_by) mark[fs.corner[next]] |= kHasLowerNeighbour;
      all_exempt = all_exempt && in_exempt_band(h[k]);
    }
    fs.exempt = all_exempt;
    if (fs.exempt || fs.area2 <= degenerate_area2) continue;
    if (tolerance.check_ridges && fs.down < 0.0) {
      // Only a side lying flatter than the ridge limit (tan λ > tan_limit) can be a ridge; it is
      // noted here, while the corners are at hand.
      for (int k = 0; k < 3; ++k) {
        const int next = (k + 1) % 3;
        const double rise = h[next] - h[k];
        const double length2 = (points[fs.corner[next]] - points[fs.corner[k]]).squaredNorm();
        if (rise * rise * ridge_flatness < length2) fs.flat_sides |= static_cast<std::uint8_t>(1u << k);
      }
    }
    const double cosine = fs.down / fs.area2;
    any_checked = true;
    min_cosine = std::min(min_cosine, cosine);
    if (cosine < cos_limit) {
      fs.overhang = true;
      report.overhang_faces.push_back(f);
      report.overhang_area += 0.5 * fs.area2;
    }
  }
  if (any_checked) {
    report.worst_angle_deg = std::acos(std::clamp(min_cosine, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  }

  // SF for vertices: below the bed, or off it with no lower neighbour and material above (the
  // area-weighted normal of its faces points down). Local minima are few, so their faces are
  // gathered only for them.
  for (std::size_t i = 0; i < nv; ++i) {
    const Mesh::VertexHandle v(static_cast<int>(i));
    if (is_deleted(mesh, v) || mesh.is_isolated(v)) continue;
    const double h = height(v.idx());
    if (h < -tol) {
      mark[i] |= kUnsupported;
    } else if (h > tol && !(mark[i] & kHasLowerNeighbour)) {
      mark[i] |= kMayHang;
      double down = 0.0;
      double around = 0.0;
      for (auto out : mesh.voh_range(v)) {
        const auto f = mesh.face_handle(out);
        if (!f.is_valid()) continue;
        down += face[f.idx()].down;
        around += face[f.idx()].area2;
      }
      if (holds_material_above(down, around, tolerance.down_slack)) mark[i] |= kUnsupported;
    }
  }

  // Ridges along the sides of judged downward face i, each edge judged from its lower-numbered face.
  const double cos_dihedral = std::cos(kRidgeDihedralDeg * std::numbers::pi / 180.0);
  auto unit_normal = [&](const FaceScratch& fs) {
    const Vec3& p0 = points[fs.corner[0]];
    return Vec3((points[fs.corner[1]] - p0).cross(points[fs.corner[2]] - p0) / fs.area2);
  };
  auto find_ridges = [&](int i) {
    const FaceScratch& fs = face[i];
    for (int k = 0; k < 3; ++k) {
      if (!(fs.flat_sides & (1u << k))) continue;
      const int a = fs.corner[k];
      const int b = fs.corner[(k + 1) % 3];
      if (in_exempt_band(height(a)) && in_exempt_band(height(b))) continue;  // lies on the bed
      const Vec3& pa = points[a];
      auto h = mesh.halfedge_handle(Mesh::FaceHandle(i));  // from corner 0 to corner 1
      for (int step = 0; step < k; ++step) h = mesh.next_halfedge_handle(h);
      const auto twin = mesh.opposite_face_handle(h);
      if (!twin.is_valid() || twin.idx() < i) continue;
      const FaceScratch& other = face[twin.idx()];
      if (other.exempt || other.down >= 0.0 || other.area2 <= degenerate_area2) continue;
      const Vec3 n_f = unit_normal(fs);
      const Vec3 n_g = unit_normal(other);
      if (n_f.dot(n_g) > cos_dihedral) continue;
      int c = other.corner[0];
      for (int m : other.corner) {
        if (m != a && m != b) c = m;
      }
      if (n_f.dot(points[c] - pa) >= 0.0) continue;  // concave: the faces hold each other up
      const Vec3 t = (points[b] - pa).normalized();
      // The most downward normal a tangent plane at the edge can have is -d less its component
      // along the edge, when that lies between the two faces' normals; its angle from d is 90° plus
      // the edge's lean from vertical.
      const Vec3 down = -d + d.dot(t) * t;
      const double sine = down.norm();  // of the edge's lean from vertical
      if (sine <= tan_limit * std::abs(d.dot(t))) continue;
      const Vec3 axis = n_f.cross(n_g);
      if (n_f.cross(down).dot(axis) < 0.0 || down.cross(n_g).dot(axis) < 0.0) continue;
      report.unsupported_ridges.push_back(mesh.edge_handle(h));
    }
  };

  // Per judged face: the unsupported edges among its sides (each reported by one of its two faces),
  // and its score as the authors weigh it, the worse of 1 (beyond θcrit) and 100 (at an unsupported
  // minimum). A vertex is reported when a judged face touches it.
  for (std::size_t i = 0; i < nf; ++i) {
    const FaceScratch& fs = face[i];
    if (fs.exempt) continue;
    bool at_minimum = false;
    for (int k = 0; k < 3; ++k) {
      const int a = fs.corner[k];
      const int b = fs.corner[(k + 1) % 3];
      if (mark[a] & kUnsupported) {
        mark[a] |= kReported;
        at_minimum = true;
      }
      // SF for edges: horizontal, off the bed, no lower neighbour at either end, material above.
      if (!(mark[a] & mark[b] & kMayHang) || std::abs(height(a) - height(b)) > lower_by) continue;
      // The face's halfedge runs from corner 0 to corner 1; corner k's side is k steps on.
      auto h = mesh.halfedge_handle(Mesh::FaceHandle(static_cast<int>(i)));
      for (int step = 0; step < k; ++step) h = mesh.next_halfedge_handle(h);
      const auto twin = mesh.opposite_face_handle(h);
      const FaceScratch* other = twin.is_valid() ? &face[twin.idx()] : nullptr;
      const double down = fs.down + (other ? other->down : 0.0);
      const double around = fs.area2 + (other ? other->area2 : 0.0);
      if (!holds_material_above(down, around, tolerance.down_slack)) continue;
      at_minimum = true;
      if (other == nullptr || other->exempt || static_cast<int>(i) < twin.idx()) {
        report.unsupported_edges.push_back(mesh.edge_handle(h));
      }
    }
    if (tolerance.check_ridges && fs.down < 0.0) find_ridges(static_cast<int>(i));
    const double score = at_minimum ? kUnsupportedScore : fs.overhang ? kOverhangScore : kSupportedScore;
    report.weighted_violation_area += score * 0.5 * fs.area2;
  }
  for (std::size_t i = 0; i < nv; ++i) {
    if (mark[i] & kReported) report.unsupported_vertices.emplace_back(static_cast<int>(i));
  }

  if (tolerance.allowed_weighted_area > 0.0) {
    report.printable = report.weighted_violation_area < tolerance.allowed_weighted_area;
  } else {
    report.printable = report.overhang_faces.empty() && report.unsupported_vertices.empty() &&
                       report.unsupported_edges.empty() && report.unsupported_ridges.empty();
  }
  return report;
}

Plane bed_plane(const Mesh& mesh, const Vec3& build_direction) {
  const Plane direction = Plane::from_normal_offset(build_direction, 0.0);
  double lowest = std::numeric_limits<double>::infinity();
  for (auto v : mesh.vertices()) lowest = std::min(lowest, direction.normal.dot(mesh.point(v)));
  if (!std::isfinite(lowest)) throw InvalidMesh("an empty mesh has no bed plane");
  return Plane{direction.normal, lowest};
}

}  // namespace splitprint::core

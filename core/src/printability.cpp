#include <splitprint/core/errors.hpp>
#include <splitprint/core/printability.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace splitprint::core {

namespace {

// Numerical tolerances, explicit and small. Heights closer than this fraction of the bounding-box
// diagonal count as equal (the independent checker uses the same 1e-5).
constexpr double kHeightTolerance = 1e-5;
// A face whose doubled area is below this fraction of the squared diagonal is degenerate: its
// normal means nothing, so it is not judged by the CPA condition.
constexpr double kDegenerateArea2 = 1e-12;
// A face exactly at θcrit passes despite rounding in its normal.
constexpr double kCosineSlack = 1e-9;
// The faces around a vertex (or edge) hold material above it when their area-weighted normal points
// down by more than rounding: Σ n·d < -kDownSlack · Σ |n|.
constexpr double kDownSlack = 1e-12;

constexpr double kSupportedScore = 0.0;
constexpr double kOverhangScore = 1.0;
constexpr double kUnsupportedScore = 100.0;

struct FaceScratch {
  double down = 0.0;        // doubled-area normal · d
  double area2 = 0.0;       // doubled area
  bool exempt = true;       // on the bed or inside the exempt band: not judged
  bool overhang = false;    // beyond θcrit
  bool at_minimum = false;  // beside an unsupported edge
};

struct VertexScratch {
  double height = 0.0;
  double down = 0.0;    // Σ doubled-area normal · d over the incident faces
  double around = 0.0;  // Σ doubled area over the incident faces
  bool has_lower_neighbour = false;
  bool unsupported = false;
  bool reported = false;  // unsupported and touched by a judged face
};

struct Corners {
  int v[3];
};

Corners face_corners(const Mesh& mesh, Mesh::FaceHandle f) {
  const auto h = mesh.halfedge_handle(f);
  const auto h1 = mesh.next_halfedge_handle(h);
  return {{mesh.from_vertex_handle(h).idx(), mesh.to_vertex_handle(h).idx(),
           mesh.to_vertex_handle(h1).idx()}};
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
  PrintabilityReport report;

  // Heights above the bed and the model size the tolerances are relative to.
  std::vector<VertexScratch> vertex(nv);
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < nv; ++i) {
    const Mesh::VertexHandle v(static_cast<int>(i));
    if (mesh.status(v).deleted()) continue;
    const Vec3& p = mesh.point(v);
    vertex[i].height = d.dot(p) - bed.offset;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double diagonal = nv > 0 && lo.x() <= hi.x() ? (hi - lo).norm() : 0.0;
  const double tol = kHeightTolerance * diagonal;
  const double degenerate_area2 = kDegenerateArea2 * diagonal * diagonal;
  const double exempt_height = std::max(tol, tolerance.bed_exempt_height);
  const double cos_limit = std::cos(theta_crit_deg * std::numbers::pi / 180.0) - kCosineSlack;
  auto in_exempt_band = [&](double h) { return h >= -tol && h <= exempt_height; };

  // Faces: CPA, and the area-weighted normals around each vertex.
  std::vector<FaceScratch> face(nf);
  double min_cosine = 1.0;
  bool any_checked = false;
  for (std::size_t i = 0; i < nf; ++i) {
    const Mesh::FaceHandle f(static_cast<int>(i));
    if (mesh.status(f).deleted()) continue;
    const Corners c = face_corners(mesh, f);
    const Vec3& p0 = mesh.point(Mesh::VertexHandle(c.v[0]));
    const Vec3 n = (mesh.point(Mesh::VertexHandle(c.v[1])) - p0)
                       .cross(mesh.point(Mesh::VertexHandle(c.v[2])) - p0);
    FaceScratch& fs = face[i];
    fs.area2 = n.norm();
    fs.down = n.dot(d);
    bool all_exempt = true;  // every face lying on the bed is also in the band
    for (int k : c.v) {
      VertexScratch& vs = vertex[k];
      vs.down += fs.down;
      vs.around += fs.area2;
      all_exempt = all_exempt && in_exempt_band(vs.height);
    }
    fs.exempt = all_exempt;
    if (fs.exempt || fs.area2 <= degenerate_area2) continue;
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

  // SF: which vertices have a neighbour lower than themselves.
  const auto ne = mesh.n_edges();
  for (std::size_t i = 0; i < ne; ++i) {
    const Mesh::EdgeHandle e(static_cast<int>(i));
    if (mesh.status(e).deleted()) continue;
    const auto h = mesh.halfedge_handle(e, 0);
    VertexScratch& a = vertex[mesh.from_vertex_handle(h).idx()];
    VertexScratch& b = vertex[mesh.to_vertex_handle(h).idx()];
    if (b.height < a.height - tol) a.has_lower_neighbour = true;
    if (a.height < b.height - tol) b.has_lower_neighbour = true;
  }
  auto holds_material_above = [](double down, double around) {
    return around > 0.0 && down < -kDownSlack * around;
  };
  // Unsupported: below the bed, or off it with no lower neighbour and material above.
  for (auto& vs : vertex) {
    vs.unsupported = vs.around > 0.0 &&
                     (vs.height < -tol || (vs.height > tol && !vs.has_lower_neighbour &&
                                           holds_material_above(vs.down, vs.around)));
  }

  // SF for edges: horizontal, off the bed, no lower neighbour at either end, material above.
  for (std::size_t i = 0; i < ne; ++i) {
    const Mesh::EdgeHandle e(static_cast<int>(i));
    if (mesh.status(e).deleted()) continue;
    const auto h = mesh.halfedge_handle(e, 0);
    const VertexScratch& a = vertex[mesh.from_vertex_handle(h).idx()];
    const VertexScratch& b = vertex[mesh.to_vertex_handle(h).idx()];
    if (std::abs(a.height - b.height) > tol || a.height <= tol || b.height <= tol ||
        a.has_lower_neighbour || b.has_lower_neighbour) {
      continue;
    }
    double down = 0.0;
    double around = 0.0;
    bool judged = false;
    FaceScratch* sides[2] = {nullptr, nullptr};
    for (int s = 0; s < 2; ++s) {
      const auto f = mesh.face_handle(mesh.halfedge_handle(e, s));
      if (!f.is_valid()) continue;
      sides[s] = &face[f.idx()];
      down += sides[s]->down;
      around += sides[s]->area2;
      judged = judged || !sides[s]->exempt;
    }
    if (!judged || !holds_material_above(down, around)) continue;
    report.unsupported_edges.push_back(e);
    for (FaceScratch* fs : sides) {
      if (fs != nullptr) fs->at_minimum = true;
    }
  }

  // Weighted violation area, as the authors score it: per judged face the worse of 1 (beyond θcrit)
  // and 100 (at an unsupported minimum). A vertex is reported when a judged face touches it.
  for (std::size_t i = 0; i < nf; ++i) {
    const Mesh::FaceHandle f(static_cast<int>(i));
    const FaceScratch& fs = face[i];
    if (fs.exempt || mesh.status(f).deleted()) continue;
    const Corners c = face_corners(mesh, f);
    bool at_unsupported_vertex = false;
    for (int k : c.v) {
      if (vertex[k].unsupported) at_unsupported_vertex = vertex[k].reported = true;
    }
    double score = fs.overhang ? kOverhangScore : kSupportedScore;
    if (at_unsupported_vertex || fs.at_minimum) score = kUnsupportedScore;
    report.weighted_violation_area += score * 0.5 * fs.area2;
  }
  for (std::size_t i = 0; i < nv; ++i) {
    if (vertex[i].reported) report.unsupported_vertices.emplace_back(static_cast<int>(i));
  }

  if (tolerance.allowed_weighted_area > 0.0) {
    report.printable = report.weighted_violation_area < tolerance.allowed_weighted_area;
  } else {
    report.printable = report.overhang_faces.empty() && report.unsupported_vertices.empty() &&
                       report.unsupported_edges.empty();
  }
  return report;
}

Plane bed_plane(const Mesh& mesh, const Vec3& build_direction) {
  const Plane direction = Plane::from_normal_offset(build_direction, 0.0);
  double lowest = std::numeric_limits<double>::infinity();
  for (auto v : mesh.vertices()) {
    if (!mesh.status(v).deleted()) lowest = std::min(lowest, direction.normal.dot(mesh.point(v)));
  }
  if (!std::isfinite(lowest)) throw InvalidMesh("an empty mesh has no bed plane");
  return Plane{direction.normal, lowest};
}

}  // namespace splitprint::core

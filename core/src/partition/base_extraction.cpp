// §4.1 Algorithm 1: from a planar base, the largest printable sub-part a planar cut can isolate, by
// growing the printable region and rotating the cut plane towards the limiting vertex.

#include "procedures.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace splitprint::core::partition {

namespace {

constexpr double kInitialRotationDeg = 15.0;
constexpr double kFinalRotationDeg = 0.1;

double radians(double deg) { return deg * std::numbers::pi / 180.0; }

// Centre of the section loop through `start` (a face touching the plane): the mean of the points where
// edges of the band of faces crossing the plane {normal·x = offset} meet it.
Vec3 section_centre(const Mesh& part, Mesh::FaceHandle start, const Vec3& normal, double offset) {
  auto side = [&](Mesh::VertexHandle v) { return normal.dot(part.point(v)) - offset; };
  auto crosses = [&](Mesh::FaceHandle f) {
    double lo = 1e300, hi = -1e300;
    for (auto v : part.fv_range(f)) {
      lo = std::min(lo, side(v));
      hi = std::max(hi, side(v));
    }
    return lo <= 0.0 && hi >= 0.0;
  };
  std::vector<char> face_seen(part.n_faces(), 0);
  std::vector<char> edge_seen(part.n_edges(), 0);
  std::vector<Mesh::FaceHandle> stack{start};
  face_seen[start.idx()] = 1;
  Vec3 sum = Vec3::Zero();
  int count = 0;
  while (!stack.empty()) {
    const auto f = stack.back();
    stack.pop_back();
    for (auto h : part.fh_range(f)) {
      const auto e = part.edge_handle(h);
      if (!edge_seen[e.idx()]) {
        edge_seen[e.idx()] = 1;
        const auto a = part.from_vertex_handle(h);
        const auto b = part.to_vertex_handle(h);
        const double sa = side(a), sb = side(b);
        if ((sa <= 0.0 && sb > 0.0) || (sa > 0.0 && sb <= 0.0)) {
          const double t = sa / (sa - sb);
          sum += part.point(a) + t * (part.point(b) - part.point(a));
          ++count;
        }
      }
      const auto g = part.opposite_face_handle(h);
      if (g.is_valid() && !face_seen[g.idx()] && crosses(g)) {
        face_seen[g.idx()] = 1;
        stack.push_back(g);
      }
    }
  }
  return count > 0 ? Vec3(sum / count) : Vec3::Constant(std::nan(""));
}

Vec3 base_centroid(const Mesh& part, const PlanarRegion& base) {
  Vec3 sum = Vec3::Zero();
  double area = 0.0;
  for (auto f : base.faces) {
    Vec3 c = Vec3::Zero();
    for (auto v : part.fv_range(f)) c += part.point(v);
    const double a = face_area(part, f);
    sum += a * c / 3.0;
    area += a;
  }
  return area > 0.0 ? Vec3(sum / area) : Vec3(part.point(*part.cfv_iter(base.faces.front())));
}

}  // namespace

std::optional<CutProposal> extract_base(const Mesh& part, const PlanarRegion& base, const ProcedureContext& ctx) {
  if (base.faces.empty()) return std::nullopt;
  const Vec3 d = -base.normal;
  const double bed = -base.offset;
  const double cos_limit = std::cos(radians(ctx.theta_crit_deg));
  // The cut sits this far below the limiting vertex, so the limiting face stays out of the part and
  // the cut does not pass through a vertex.
  const double clearance = 1e-4 * ctx.model_size;
  const Vec3 anchor = base_centroid(part, base);

  std::optional<CutProposal> best;
  const FaceGraph graph(part);
  Vec3 sweep = d;
  for (double gamma = kInitialRotationDeg; gamma >= kFinalRotationDeg && sweep.dot(d) >= cos_limit;
       gamma /= 2.0) {
    const Growth growth = grow_printable_region(graph, base.faces, d, bed, sweep, ctx);
    if (growth.exhausted) {
      // Everything connected to the base prints from it: a plane above the part keeps it whole.
      CutProposal whole{Plane::from_normal_offset(sweep, growth.stop_height + clearance), -1, anchor, d,
                        growth.volume};
      return whole;
    }
    if (growth.volume > 0.0 && (!best || growth.volume > best->extracted_volume)) {
      best = CutProposal{Plane::from_normal_offset(sweep, growth.stop_height - clearance), -1, anchor, d,
                         growth.volume};
    }
    const Vec3 v = part.point(*growth.limiting_vertex);
    const Vec3 c = section_centre(part, *growth.limiting_face, sweep, sweep.dot(v));
    if (!c.allFinite()) break;
    Vec3 towards = v - c;
    towards -= towards.dot(sweep) * sweep;
    if (towards.norm() <= 1e-9 * ctx.model_size) break;
    towards.normalize();
    // Tilting the sweep towards v lowers the plane over v and raises it on the far side of c.
    const double g = radians(gamma);
    sweep = (std::cos(g) * sweep + std::sin(g) * towards).normalized();
  }
  return best;
}

}  // namespace splitprint::core::partition

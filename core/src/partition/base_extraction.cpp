// §4.1 Algorithm 1: from a planar base, the largest printable sub-part planar cuts can isolate, by
// growing the printable region and rotating the cut plane towards the limiting vertex; the result is
// the union of the sub-parts of every rotation.

#include "procedures.hpp"
#include "union_cut.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace splitprint::core::partition {

namespace {

constexpr double kInitialRotationDeg = 15.0;
constexpr double kFinalRotationDeg = 0.1;
constexpr double kUnionMinAngleDeg = 1.0;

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

// Whether the sub-part below `plane` may reach beyond the union below `taken`: some edge of the
// surface passes below it and above all of them (connectivity aside; the cut decides). Vertices
// alone would miss a wedge between two planes that holds none.
bool may_add(const Mesh& part, const Plane& plane, std::span<const Plane> taken, double margin) {
  for (auto e : part.edges()) {
    const Vec3& a = part.point(part.from_vertex_handle(part.halfedge_handle(e, 0)));
    const Vec3& b = part.point(part.to_vertex_handle(part.halfedge_handle(e, 0)));
    // The interval of t in [0, 1] where a + t·(b − a) is at least `margin` on the wanted side of
    // each plane (side -1 for `plane`, +1 for the taken ones).
    double t0 = 0.0, t1 = 1.0;
    auto clip = [&](const Plane& p, double side) {
      const double da = side * p.signed_distance(a) - margin;
      const double db = side * p.signed_distance(b) - margin;
      if (da < 0.0 && db < 0.0) {
        t1 = -1.0;
      } else if (da < 0.0) {
        t0 = std::max(t0, da / (da - db));
      } else if (db < 0.0) {
        t1 = std::min(t1, da / (da - db));
      }
    };
    clip(plane, -1.0);
    for (const Plane& t : taken) clip(t, 1.0);
    if (t1 > t0) return true;
  }
  return false;
}

// The union of the rotations' sub-parts (§4.1), built plane by plane from the largest one's: a
// plane joins when its sub-part reaches beyond the union so far, it differs from the planes taken
// by kUnionMinAngleDeg (the last rotations move the plane by fractions of a degree, adding slivers),
// the cut with it works out (planes crossing the surface close together can leave needles) and the
// union still prints from the base (each sub-part is judged by the growth, which counts the faces
// it crosses whole). Sets the proposal's union_with and, when there is one, its pieces.
void unite_sub_parts(const Mesh& part, CutProposal& largest, const std::vector<Plane>& planes,
                     const ProcedureContext& ctx) {
  const double cos_min = std::cos(radians(kUnionMinAngleDeg));
  const double margin = 1e-6 * ctx.model_size;
  const double length_scale = needle_length_scale(ctx);
  std::vector<Plane> taken{largest.plane};
  std::optional<CellComplex> complex;
  for (const Plane& plane : planes) {
    const bool apart = std::all_of(taken.begin(), taken.end(),
                                   [&](const Plane& t) { return plane.normal.dot(t.normal) < cos_min; });
    if (!apart || !may_add(part, plane, taken, margin)) continue;
    if (!complex) complex = CellComplex::borrowing(part).cut(largest.plane, ctx.pool);
    if (!complex) return;
    // The trial reads only the cells on the sub-parts' side; the rest's far side is built when the
    // plane joins (most trials end before).
    std::optional<CellComplex> next = complex->cut(plane, ctx.pool, largest.extracted_side);
    if (!next) continue;
    const auto united = next->unite(largest.extracted_side, largest.anchor, length_scale, /*with_rest=*/false);
    if (!united || !prints_from(united->extracted, *largest.build_direction, ctx) || !next->build_cells()) continue;
    complex = std::move(next);
    taken.push_back(plane);
  }
  if (taken.size() == 1) return;
  auto united = complex->unite(largest.extracted_side, largest.anchor, length_scale, /*with_rest=*/true);
  if (!united || united->rest.empty()) return;
  largest.union_with.assign(taken.begin() + 1, taken.end());
  largest.united = std::make_shared<const UnionCut>(std::move(*united));
}

}  // namespace

bool prints_from(const Mesh& mesh, const Vec3& direction, const ProcedureContext& ctx) {
  return check_printable(mesh, bed_plane(mesh, direction), ctx.theta_crit_deg, ctx.tolerance).printable;
}

std::optional<CutProposal> extract_base(const Mesh& part, const PlanarRegion& base, const ProcedureContext& ctx) {
  return extract_base(part, FaceGraph(part), base, ctx);
}

std::optional<CutProposal> extract_base(const Mesh& part, const FaceGraph& graph, const PlanarRegion& base,
                                        const ProcedureContext& ctx) {
  if (base.faces.empty()) return std::nullopt;
  const Vec3 d = -base.normal;
  const double bed = -base.offset;
  const double cos_limit = std::cos(radians(ctx.theta_crit_deg));
  // The cut sits this far below the limiting vertex, so the limiting face stays out of the part and
  // the cut does not pass through a vertex.
  const double clearance = 1e-4 * ctx.model_size;
  const Vec3 anchor = base_centroid(part, base);

  // Every rotation's sub-part prints from the base; the largest one's plane leads the union.
  std::optional<CutProposal> best;
  std::vector<Plane> planes;
  Vec3 sweep = d;
  for (double gamma = kInitialRotationDeg; gamma >= kFinalRotationDeg && sweep.dot(d) >= cos_limit;
       gamma /= 2.0) {
    const Growth growth = grow_printable_region(graph, base.faces, d, bed, sweep, ctx);
    if (growth.exhausted) {
      // Everything connected to the base prints from it: a plane above the part keeps it whole.
      CutProposal whole{Plane::from_normal_offset(sweep, growth.stop_height + clearance), {}, {}, -1, anchor, d,
                        growth.volume};
      return whole;
    }
    if (growth.volume > 0.0) {
      planes.push_back(Plane::from_normal_offset(sweep, growth.stop_height - clearance));
      if (!best || growth.volume > best->extracted_volume) best = CutProposal{planes.back(), {}, {}, -1, anchor, d, growth.volume};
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
  if (best && ctx.unite_sub_parts) unite_sub_parts(part, *best, planes, ctx);
  return best;
}

}  // namespace splitprint::core::partition

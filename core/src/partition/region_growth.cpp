// §4.1: candidate bases (planar regions) and the priority-queue growth of the region printable from a
// base. Both run thousands of times per search, so they work on face indices and flat arrays.

#include "face_queue.hpp"
#include "procedures.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace splitprint::core::partition {

namespace {

// Normals closer than this are "equal" (planar regions from cuts are coplanar up to rounding).
constexpr double kEqualNormalDot = 1.0 - 1e-8;

double degrees_to_radians(double deg) { return deg * std::numbers::pi / 180.0; }

// Heights within this distance count as equal (rounding of cut vertices), relative to model size.
double height_epsilon(const ProcedureContext& ctx) { return 1e-7 * std::max(ctx.model_size, 1e-9); }

// Faces entirely at most this high above the bed rest on it (or are exempt under the paper's rule).
double bed_band(const ProcedureContext& ctx) {
  return std::max(ctx.tolerance.bed_exempt_height, 1e-6 * std::max(ctx.model_size, 1e-9));
}

// Face normal test of the CPA condition: printable when n·d ≥ cos θcrit (a little slack, far below
// the checker's 0.05°).
double cpa_min_dot(const ProcedureContext& ctx) {
  return std::cos(degrees_to_radians(ctx.theta_crit_deg)) - 1e-9;
}

// Six times the signed volume between the part of triangle abc with sweep·x ≤ stop and a point on the
// plane {sweep·x = stop} (the cap there adds nothing, being coplanar with that point).
double clipped_six_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& sweep, double stop) {
  const Vec3 origin = sweep * stop;
  const std::array<Vec3, 3> corner{a - origin, b - origin, c - origin};
  std::array<Vec3, 4> kept{};
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3& p = corner[i];
    const Vec3& q = corner[(i + 1) % 3];
    const double sp = sweep.dot(p), sq = sweep.dot(q);
    if (sp <= 0.0) kept[n++] = p;
    if ((sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0)) kept[n++] = p + (sp / (sp - sq)) * (q - p);
  }
  double six = 0.0;
  for (int i = 1; i + 1 < n; ++i) six += kept[0].dot(kept[i].cross(kept[i + 1]));
  return six;
}

}  // namespace

std::vector<PlanarRegion> usable_bases(const Mesh& part, const ProcedureContext& ctx) {
  return usable_bases(part, FaceGraph(part), ctx);
}

std::vector<PlanarRegion> usable_bases(const Mesh& part, const FaceGraph& graph, const ProcedureContext& ctx) {
  // Flat arrays, not OpenMesh's circulators: the search asks this of every piece it cuts.
  const std::size_t nf = graph.corners.size();
  auto point = [&](int v) -> const Vec3& { return graph.points[static_cast<std::size_t>(v)]; };
  std::vector<Vec3> normal(nf, Vec3::Zero());
  std::vector<double> area(nf, 0.0);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& c = graph.corners[f];
    if (c[0] < 0) continue;
    // From the corners in the order face_unit_normal and face_area take them (the halfedge's from
    // vertex first), so that every bit agrees with them.
    const Vec3 n = (point(c[0]) - point(c[2])).cross(point(c[1]) - point(c[2]));
    const double len = n.norm();
    if (len > 0.0) normal[f] = n / len;
    area[f] = 0.5 * len;
  }
  // Every face is in one region, most of them in a region of their own: the regions are kept flat
  // (faces in region order, one span each) and become PlanarRegions only when usable.
  struct Region {
    std::size_t first_face, end_face;
    Vec3 normal;
    double offset, area;
  };
  std::vector<int> region_of(nf, -1);
  std::vector<Region> regions;
  std::vector<Mesh::FaceHandle> region_faces;
  region_faces.reserve(nf);
  std::vector<int> stack;
  for (std::size_t f0 = 0; f0 < nf; ++f0) {
    if (region_of[f0] >= 0 || normal[f0].isZero()) continue;
    const int id = static_cast<int>(regions.size());
    Region region{region_faces.size(), 0, Vec3::Zero(), 0.0, 0.0};
    const Vec3 n0 = normal[f0];
    Vec3 weighted = Vec3::Zero();
    Vec3 centroid_sum = Vec3::Zero();
    region_of[f0] = id;
    stack.assign(1, static_cast<int>(f0));
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      region_faces.emplace_back(f);
      const auto fi = static_cast<std::size_t>(f);
      const double a = area[fi];
      region.area += a;
      weighted += a * normal[fi];
      const auto& c = graph.corners[fi];
      centroid_sum += a * (point(c[0]) + point(c[1]) + point(c[2])) / 3.0;
      for (auto g : part.ff_range(Mesh::FaceHandle(f))) {
        const auto gi = static_cast<std::size_t>(g.idx());
        if (region_of[gi] < 0 && normal[gi].dot(n0) > kEqualNormalDot) {
          region_of[gi] = id;
          stack.push_back(g.idx());
        }
      }
    }
    region.end_face = region_faces.size();
    region.normal = weighted.normalized();
    region.offset = region.normal.dot(centroid_sum / region.area);
    regions.push_back(region);
  }

  // Keep regions that can be a bed: no face around them below the plane, none beyond θcrit from
  // the build direction -normal (unless within the bed band, which the paper's rule exempts).
  const double min_dot = cpa_min_dot(ctx);
  const double eps = height_epsilon(ctx);
  const double band = bed_band(ctx);
  std::vector<PlanarRegion> bases;
  std::vector<int> seen(nf, -1);
  for (std::size_t id = 0; id < regions.size(); ++id) {
    const Region& region = regions[id];
    const std::span<const Mesh::FaceHandle> faces(region_faces.data() + region.first_face,
                                                  region.end_face - region.first_face);
    const Vec3 d = -region.normal;
    const double bed = -region.offset;
    const int own = static_cast<int>(id);
    auto usable = [&] {
      for (auto f : faces) {
        for (int v : graph.corners[static_cast<std::size_t>(f.idx())]) {
          for (int g : graph.faces_around(v)) {
            const auto gi = static_cast<std::size_t>(g);
            if (region_of[gi] == own || seen[gi] == own) continue;
            seen[gi] = own;
            double top = -1e300;
            for (int w : graph.corners[gi]) {
              const double h = d.dot(point(w)) - bed;
              if (h < -eps) return false;
              top = std::max(top, h);
            }
            if (top > band && normal[gi].dot(d) < min_dot) return false;
          }
        }
      }
      return true;
    };
    if (usable()) bases.push_back({{faces.begin(), faces.end()}, region.normal, region.offset, region.area});
  }
  return bases;
}

std::vector<std::size_t> randomised_area_order(const std::vector<PlanarRegion>& bases, Rng& rng) {
  // Sort by u^(a_max/a), compared through its logarithm.
  double a_max = 0.0;
  for (const auto& b : bases) a_max = std::max(a_max, b.area);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<std::pair<double, std::size_t>> keys;
  keys.reserve(bases.size());
  for (std::size_t i = 0; i < bases.size(); ++i) {
    const double u = std::max(uniform(rng), 1e-300);
    keys.emplace_back((a_max / std::max(bases[i].area, 1e-300)) * std::log(u), i);
  }
  std::sort(keys.begin(), keys.end(), [](const auto& x, const auto& y) {
    return x.first != y.first ? x.first > y.first : x.second < y.second;
  });
  std::vector<std::size_t> order;
  order.reserve(keys.size());
  for (const auto& key : keys) order.push_back(key.second);
  return order;
}

std::vector<PlanarRegion> candidate_bases(const Mesh& part, const ProcedureContext& ctx, Rng& rng) {
  std::vector<PlanarRegion> bases = usable_bases(part, ctx);
  std::vector<PlanarRegion> ordered;
  ordered.reserve(bases.size());
  for (std::size_t i : randomised_area_order(bases, rng)) ordered.push_back(std::move(bases[i]));
  return ordered;
}

Growth grow_printable_region(const Mesh& part, std::span<const Mesh::FaceHandle> seeds,
                             const Vec3& direction, double reference_height, const ProcedureContext& ctx) {
  return grow_printable_region(part, seeds, direction, reference_height, direction, ctx);
}

FaceGraph::FaceGraph(const Mesh& part)
    : points(part.points(), part.points() + part.n_vertices()),
      corners(part.n_faces(), {-1, -1, -1}),
      doubled_normal(part.n_faces(), Vec3::Zero()),
      first_face_of_vertex(part.n_vertices() + 1, 0) {
  for (auto f : part.faces()) {
    auto& c = corners[static_cast<std::size_t>(f.idx())];
    int k = 0;
    for (auto v : part.fv_range(f)) c[static_cast<std::size_t>(k++)] = v.idx();
    doubled_normal[static_cast<std::size_t>(f.idx())] =
        (points[static_cast<std::size_t>(c[1])] - points[static_cast<std::size_t>(c[0])])
            .cross(points[static_cast<std::size_t>(c[2])] - points[static_cast<std::size_t>(c[0])]);
    for (int v : c) ++first_face_of_vertex[static_cast<std::size_t>(v) + 1];
  }
  for (std::size_t v = 0; v + 1 < first_face_of_vertex.size(); ++v) first_face_of_vertex[v + 1] += first_face_of_vertex[v];
  faces_of_vertex.resize(static_cast<std::size_t>(first_face_of_vertex.back()));
  std::vector<int> fill(first_face_of_vertex.begin(), first_face_of_vertex.end() - 1);
  for (std::size_t f = 0; f < corners.size(); ++f) {
    if (corners[f][0] < 0) continue;
    for (int v : corners[f]) faces_of_vertex[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int>(f);
  }
}

Growth grow_printable_region(const Mesh& part, std::span<const Mesh::FaceHandle> seeds,
                             const Vec3& build_direction, double bed_height, const Vec3& sweep,
                             const ProcedureContext& ctx) {
  return grow_printable_region(FaceGraph(part), seeds, build_direction, bed_height, sweep, ctx);
}

Growth grow_printable_region(const FaceGraph& part, std::span<const Mesh::FaceHandle> seeds,
                             const Vec3& build_direction, double bed_height, const Vec3& sweep,
                             const ProcedureContext& ctx, GrowthVolume volume) {
  const bool measure = volume == GrowthVolume::measured;
  const Vec3& d = build_direction;
  const double min_dot = cpa_min_dot(ctx);
  const double eps = height_epsilon(ctx);
  const double band = bed_band(ctx);
  const double allowed = ctx.tolerance.allowed_weighted_area;
  const std::vector<Vec3>& points = part.points;
  auto point = [&](int v) -> const Vec3& { return points[static_cast<std::size_t>(v)]; };
  auto height = [&](int v) { return d.dot(point(v)) - bed_height; };

  // Per vertex: kExpanded once the faces around it are queued (a later face with this corner finds
  // them all seen), kJudged once `unsupported` has judged it, kUnsupported its verdict. A vertex is
  // the lowest corner of several faces, and its faces are around all of theirs.
  enum : unsigned char { kExpanded = 1, kJudged = 2, kUnsupported = 4 };
  std::vector<unsigned char> vertex_state(points.size(), 0);

  // Unsupported local minimum (SF): off the bed, no neighbour lower, and the surface there faces down.
  auto judge_unsupported = [&](int v) {
    const double h = height(v);
    if (h <= band) return false;
    Vec3 n = Vec3::Zero();
    for (int f : part.faces_around(v)) {
      for (int w : part.corners[static_cast<std::size_t>(f)]) {
        if (height(w) < h - eps) return false;
      }
      n += part.doubled_normal[static_cast<std::size_t>(f)];
    }
    return n.dot(d) < 0.0;
  };
  auto unsupported = [&](int v) {
    unsigned char& known = vertex_state[static_cast<std::size_t>(v)];
    if (!(known & kJudged)) known |= judge_unsupported(v) ? kJudged | kUnsupported : kJudged;
    return (known & kUnsupported) != 0;
  };

  const std::size_t nf = part.corners.size();
  // 0: not seen, 1: queued, 2: a seed (queued and never judged).
  std::vector<char> state(nf, 0);
  FaceQueue queue;
  auto sweep_key = [&](int f) {
    const auto& c = part.corners[static_cast<std::size_t>(f)];
    return std::min({sweep.dot(point(c[0])), sweep.dot(point(c[1])), sweep.dot(point(c[2]))});
  };
  for (auto f : seeds) {
    if (state[static_cast<std::size_t>(f.idx())] == 0) queue.push({sweep_key(f.idx()), f.idx()});
    state[static_cast<std::size_t>(f.idx())] = 2;
  }

  Growth growth;
  std::vector<int> visited;
  auto enclosed_volume = [&](double stop) {
    double six = 0.0;
    for (int g : visited) {
      const auto& c = part.corners[static_cast<std::size_t>(g)];
      six += clipped_six_volume(point(c[0]), point(c[1]), point(c[2]), sweep, stop);
    }
    return six / 6.0;
  };
  double violation = 0.0;  // weighted violation area so far (the paper's tolerance)
  while (!queue.empty()) {
    const FaceQueue::Entry top = queue.top();
    const auto& c = part.corners[static_cast<std::size_t>(top.face)];
    if (state[static_cast<std::size_t>(top.face)] != 2) {
      const double h[3] = {height(c[0]), height(c[1]), height(c[2])};
      double penalty = 0.0;
      if (std::max({h[0], h[1], h[2]}) > band) {
        const Vec3& cross = part.doubled_normal[static_cast<std::size_t>(top.face)];
        const double len = cross.norm();
        const double area = 0.5 * len;
        if (len > 0.0 && cross.dot(d) < min_dot * len) penalty = area;
        const int lowest = h[1] < h[0] ? (h[2] < h[1] ? c[2] : c[1]) : (h[2] < h[0] ? c[2] : c[0]);
        if (unsupported(lowest)) penalty = 100.0 * area;
      }
      if (penalty > 0.0) {
        violation += penalty;
        if (violation >= allowed) {
          growth.stop_height = top.key;
          growth.limiting_face = Mesh::FaceHandle(top.face);
          int lowest = c[0];
          if (sweep.dot(point(c[1])) < sweep.dot(point(lowest))) lowest = c[1];
          if (sweep.dot(point(c[2])) < sweep.dot(point(lowest))) lowest = c[2];
          growth.limiting_vertex = Mesh::VertexHandle(lowest);
          if (measure) growth.volume = enclosed_volume(growth.stop_height);
          return growth;
        }
      }
    }
    queue.pop();
    if (measure) visited.push_back(top.face);
    for (int v : c) {
      unsigned char& known = vertex_state[static_cast<std::size_t>(v)];
      if (known & kExpanded) continue;
      known |= kExpanded;
      for (int g : part.faces_around(v)) {
        if (state[static_cast<std::size_t>(g)] == 0) {
          state[static_cast<std::size_t>(g)] = 1;
          queue.push({sweep_key(g), g});
        }
      }
    }
  }
  growth.exhausted = true;
  double top_height = -1e300;
  for (const auto& c : part.corners) {
    if (c[0] >= 0) top_height = std::max({top_height, sweep.dot(point(c[0])), sweep.dot(point(c[1])), sweep.dot(point(c[2]))});
  }
  growth.stop_height = top_height;
  if (measure) growth.volume = enclosed_volume(growth.stop_height);
  return growth;
}

}  // namespace splitprint::core::partition

#include "overhang_screen.hpp"

#include "printability_tolerances.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>

namespace splitprint::core {

namespace {
// Extra margins that keep the screen from judging a face the full check would pass on rounding.
constexpr double kScreenCosineMargin = 1e-9;
constexpr double kScreenHeightMargins = 2.0;  // in units of the check's height tolerance
}  // namespace

OverhangScreen::OverhangScreen(const Mesh& mesh, double theta_crit_deg, const PrintabilityTolerance& tolerance) {
  std::vector<int> compact(mesh.n_vertices(), -1);
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (auto v : mesh.vertices()) {
    compact[v.idx()] = static_cast<int>(points_.size());
    points_.push_back(mesh.point(v));
    lo = lo.cwiseMin(mesh.point(v));
    hi = hi.cwiseMax(mesh.point(v));
  }
  sort_points_spatially(compact, lo, hi);
  const double diagonal = tolerance.length_scale > 0.0 ? tolerance.length_scale : points_.empty() ? 0.0 : (hi - lo).norm();
  const double height_tolerance = printability::height_tolerance(diagonal);
  const double degenerate_area2 = printability::kDegenerateArea2 * diagonal * diagonal;
  faces_.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    Face face;
    int k = 0;
    for (auto v : mesh.fv_range(f)) {
      if (k < 3) face.corner[static_cast<std::size_t>(k)] = compact[v.idx()];
      ++k;
    }
    if (k != 3) continue;
    const Vec3& p0 = points_[static_cast<std::size_t>(face.corner[0])];
    const Vec3 n = (points_[static_cast<std::size_t>(face.corner[1])] - p0)
                       .cross(points_[static_cast<std::size_t>(face.corner[2])] - p0);
    const double area2 = n.norm();
    // The check does not judge degenerate faces; the screen skips anything near that size too.
    if (area2 <= 2.0 * degenerate_area2) continue;
    face.unit_normal = n / area2;
    face.area = 0.5 * area2;
    faces_.push_back(face);
  }
  // Chunks of consecutive vertices in that order, and groups of consecutive chunks, each with its box.
  auto box_of = [&](std::size_t first, std::size_t last) {
    Vec3 box_lo = points_[first], box_hi = points_[first];
    for (std::size_t i = first; i < last; ++i) {
      box_lo = box_lo.cwiseMin(points_[i]);
      box_hi = box_hi.cwiseMax(points_[i]);
    }
    return Chunk{0.5 * (box_lo + box_hi), 0.5 * (box_hi - box_lo)};
  };
  for (std::size_t first = 0; first < points_.size(); first += kChunkPoints) {
    chunks_.push_back(box_of(first, std::min(first + kChunkPoints, points_.size())));
  }
  for (std::size_t first = 0; first < points_.size(); first += kChunkPoints * kGroupChunks) {
    groups_.push_back(box_of(first, std::min(first + kChunkPoints * kGroupChunks, points_.size())));
  }
  // Rounding in a height grows with the coordinates' size, not the model's.
  const double magnitude = points_.empty() ? 0.0 : std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  chunk_margin_ = 1e-9 * std::max({diagonal, magnitude, 1e-300});
  cos_limit_ = std::cos(theta_crit_deg * std::numbers::pi / 180.0) - printability::kCosineSlack - kScreenCosineMargin;
  judged_above_ = std::max(height_tolerance, tolerance.bed_exempt_height) + kScreenHeightMargins * height_tolerance;
  allowed_ = tolerance.allowed_weighted_area;
}

void OverhangScreen::sort_points_spatially(std::vector<int>& compact, const Vec3& lo, const Vec3& hi) {
  // Z-order of a 1024³ lattice over the box: nearby vertices get nearby places.
  auto spread_bits = [](std::uint64_t x) {
    x &= 0x3ff;
    x = (x | x << 16) & 0x030000ff;
    x = (x | x << 8) & 0x0300f00f;
    x = (x | x << 4) & 0x030c30c3;
    x = (x | x << 2) & 0x09249249;
    return x;
  };
  const Vec3 extent = (hi - lo).cwiseMax(Vec3::Constant(1e-300));
  const std::size_t n = points_.size();
  std::vector<std::uint32_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 t = ((points_[i] - lo).cwiseQuotient(extent) * 1023.0).cwiseMax(0.0).cwiseMin(1023.0);
    key[i] = static_cast<std::uint32_t>(spread_bits(static_cast<std::uint64_t>(t.x())) |
                                        spread_bits(static_cast<std::uint64_t>(t.y())) << 1 |
                                        spread_bits(static_cast<std::uint64_t>(t.z())) << 2);
  }
  // The 30-bit keys in order, ties by index: three stable counting sorts of ten bits each, lowest
  // first (a comparison sort of the pairs was a third of the screen's construction).
  constexpr int kDigitBits = 10;
  constexpr std::uint32_t kDigitMask = (1u << kDigitBits) - 1;
  std::vector<int> order(n), next(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<int>(i);
  std::vector<int> start(std::size_t{kDigitMask} + 2);
  for (int shift = 0; shift < 3 * kDigitBits; shift += kDigitBits) {
    std::fill(start.begin(), start.end(), 0);
    for (int i : order) ++start[(key[static_cast<std::size_t>(i)] >> shift & kDigitMask) + 1];
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    for (int i : order) {
      next[static_cast<std::size_t>(start[key[static_cast<std::size_t>(i)] >> shift & kDigitMask]++)] = i;
    }
    order.swap(next);
  }
  std::vector<int> place(n);
  std::vector<Vec3> sorted(n);
  for (std::size_t k = 0; k < n; ++k) {
    place[static_cast<std::size_t>(order[k])] = static_cast<int>(k);
    sorted[k] = points_[static_cast<std::size_t>(order[k])];
  }
  points_ = std::move(sorted);
  for (int& c : compact) c = c < 0 ? c : place[static_cast<std::size_t>(c)];
}

double OverhangScreen::lowest_height(const Vec3& d) {
  if (points_.empty()) return std::numeric_limits<double>::infinity();
  // Each box bounds its vertices from below; the lowest bound's group and chunk hold a vertex near
  // the lowest, and every group or chunk whose bound lies above that vertex can hold none lower. The
  // margin covers rounding in the bounds, so the minimum is the one a pass over every vertex finds.
  // Groups of chunks spare most chunks' bounds: few groups reach down to the lowest vertex.
  const Vec3 spread = d.cwiseAbs();
  auto floor_of = [&](const Chunk& box) { return d.dot(box.centre) - spread.dot(box.half_extent) - chunk_margin_; };
  auto scan = [&](std::size_t c, double lowest) {
    const std::size_t last = std::min((c + 1) * kChunkPoints, points_.size());
    for (std::size_t i = c * kChunkPoints; i < last; ++i) lowest = std::min(lowest, d.dot(points_[i]));
    return lowest;
  };
  group_floors_.resize(groups_.size());
  std::size_t lowest_group = 0;
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    group_floors_[g] = floor_of(groups_[g]);
    if (group_floors_[g] < group_floors_[lowest_group]) lowest_group = g;
  }
  auto chunks_end = [&](std::size_t g) { return std::min((g + 1) * kGroupChunks, chunks_.size()); };
  std::size_t lowest_chunk = lowest_group * kGroupChunks;
  double lowest_floor = floor_of(chunks_[lowest_chunk]);
  for (std::size_t c = lowest_chunk + 1; c < chunks_end(lowest_group); ++c) {
    const double f = floor_of(chunks_[c]);
    if (f < lowest_floor) {
      lowest_floor = f;
      lowest_chunk = c;
    }
  }
  double lowest = scan(lowest_chunk, std::numeric_limits<double>::infinity());
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    if (group_floors_[g] > lowest) continue;
    for (std::size_t c = g * kGroupChunks; c < chunks_end(g); ++c) {
      if (c != lowest_chunk && floor_of(chunks_[c]) <= lowest) lowest = scan(c, lowest);
    }
  }
  return lowest;
}

bool OverhangScreen::rules_out(double bound) const { return allowed_ > 0.0 ? bound >= allowed_ : bound > 0.0; }

double OverhangScreen::violation_lower_bound(const Vec3& d) { return lower_bound(d, true); }

double OverhangScreen::full_violation_lower_bound(const Vec3& d) { return lower_bound(d, false); }

void OverhangScreen::remember_witness(const Vec3& d) {
  if (witnesses_.size() < kWitnesses) {
    witnesses_.push_back({d, counted_});
  } else {
    Witness& oldest = witnesses_[next_witness_];
    oldest.direction = d;
    oldest.faces.swap(counted_);
    next_witness_ = (next_witness_ + 1) % kWitnesses;
  }
}

double OverhangScreen::lower_bound(const Vec3& d, bool stop_early) {
  // First the faces that ruled out the nearest direction ruled out lately (neighbouring directions
  // usually share them), judged against their own lowest corner instead of the mesh's: the bed is no
  // higher, so this counts no face the full count would not, and it needs no pass over the vertices.
  if (stop_early && !witnesses_.empty()) {
    std::size_t nearest = 0;
    double nearest_dot = -std::numeric_limits<double>::infinity();
    for (std::size_t w = 0; w < witnesses_.size(); ++w) {
      const double dot = witnesses_[w].direction.dot(d);
      if (dot > nearest_dot) {
        nearest = w;
        nearest_dot = dot;
      }
    }
    // One pass for each face's highest corner and the lowest of all corners; then the count.
    const std::vector<std::size_t>& faces = witnesses_[nearest].faces;
    double lowest_corner = std::numeric_limits<double>::infinity();
    highest_corners_.clear();
    for (std::size_t i : faces) {
      const Face& face = faces_[i];
      const double h0 = d.dot(points_[static_cast<std::size_t>(face.corner[0])]);
      const double h1 = d.dot(points_[static_cast<std::size_t>(face.corner[1])]);
      const double h2 = d.dot(points_[static_cast<std::size_t>(face.corner[2])]);
      lowest_corner = std::min({lowest_corner, h0, h1, h2});
      highest_corners_.push_back(face.unit_normal.dot(d) < cos_limit_ ? std::max({h0, h1, h2})
                                                                       : -std::numeric_limits<double>::infinity());
    }
    double bound = 0.0;
    for (std::size_t k = 0; k < faces.size(); ++k) {
      if (highest_corners_[k] > lowest_corner + judged_above_) bound += faces_[faces[k]].area;
    }
    if (rules_out(bound)) return bound;
  }
  const double lowest = lowest_height(d);
  const double judged_from = lowest + judged_above_;
  double bound = 0.0;
  counted_.clear();
  bool ruled_out = false;
  for (std::size_t i = 0; i < faces_.size(); ++i) {
    const Face& face = faces_[i];
    if (face.unit_normal.dot(d) >= cos_limit_) continue;
    // Judged unless every corner lies in the bed's exempt band.
    bool judged = false;
    for (int c : face.corner) judged = judged || d.dot(points_[static_cast<std::size_t>(c)]) > judged_from;
    if (!judged) continue;
    bound += face.area;
    if (!stop_early) continue;
    counted_.push_back(i);
    ruled_out = ruled_out || rules_out(bound);
    // Counting on past the point of ruling d out gives the witness a margin for its neighbours.
    if (ruled_out && counted_.size() >= kWitnessFaces && bound >= kWitnessMargin * allowed_) break;
  }
  if (ruled_out) remember_witness(d);
  return bound;
}

}  // namespace splitprint::core

// §4.2: tips by multi-scale template matching on a ±1 voxelisation, and Algorithm 2's search for the
// farthest base plane below a tip from which it prints.

#include "partition/procedures.hpp"
#include "partition/task_pool.hpp"
#include "partition/voxel_grid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>

namespace splitprint::core::partition {

namespace {

// À trous levels: level l samples the 3×3×3 template at a step of 2^l voxels (2^l - 1 zeros inserted
// between its taps), so tips up to about 2^(levels) voxels across respond.
constexpr int kLevels = 4;
constexpr double kThreshold = 1.6;

constexpr int kCapSamples = 30;
constexpr double kCapHalfAngleDeg = 60.0;
constexpr int kRefinedCandidates = 5;
constexpr int kRefinementSteps = 5;
constexpr double kMaxRotationDeg = 15.0;

double radians(double deg) { return deg * std::numbers::pi / 180.0; }
double degrees(double rad) { return rad * 180.0 / std::numbers::pi; }

// Makes `buffer` hold at least n values. The detector's buffers are written before they are read,
// so they only ever grow: resizing them to each grid's size zero-filled megabytes whenever a larger
// piece followed a smaller one.
void grow_to(std::vector<std::int8_t>& buffer, std::size_t n) {
  if (buffer.size() < n) buffer.resize(n);
}

// Σ of the 27 samples {c + step·(a,b,c) : a,b,c ∈ {-1,0,1}}, samples beyond the grid reading -1;
// computed separably, one axis at a time. The sums lie in [-27, 27], so bytes hold them: the passes
// run over a quarter of the memory ints would take. The sums go to `sums`, `work` holds the middle
// pass; the levels reuse both.
void dilated_box_sum(const VoxelGrid& grid, int step, std::vector<std::int8_t>& sums, std::vector<std::int8_t>& work) {
  const VoxelCoord& n = grid.dims();
  grow_to(sums, grid.size());
  grow_to(work, grid.size());
  const std::array<const std::int8_t*, 3> source{grid.values().data(), sums.data(), work.data()};
  const std::array<std::int8_t*, 3> target{sums.data(), work.data(), sums.data()};
  int outside = -1;  // the value of one out-of-grid sample after the axes summed so far
  std::size_t stride = 1;
  for (int axis = 0; axis < 3; ++axis) {
    // Along this axis the grid is a run of contiguous blocks of len·stride bytes; within a block the
    // samples `back` apart are the neighbours at ±step, and only the block's ends lack one of them.
    const std::size_t block = stride * static_cast<std::size_t>(n[axis]);
    const std::size_t back = stride * static_cast<std::size_t>(step);
    const std::size_t head = std::min(back, block);
    const std::size_t tail = std::max(head, block - head);
    for (std::size_t start = 0; start < grid.size(); start += block) {
      const std::int8_t* in = source[static_cast<std::size_t>(axis)] + start;
      std::int8_t* out = target[static_cast<std::size_t>(axis)] + start;
      for (std::size_t p = 0; p < head; ++p) {
        out[p] = static_cast<std::int8_t>(in[p] + outside + (p + back < block ? in[p + back] : outside));
      }
      for (std::size_t p = head; p < tail; ++p) out[p] = static_cast<std::int8_t>(in[p] + in[p - back] + in[p + back]);
      for (std::size_t p = tail; p < block; ++p) {
        out[p] = static_cast<std::int8_t>(in[p] + (p >= back ? in[p - back] : outside) + outside);
      }
    }
    outside *= 3;
    stride = block;
  }
}

// The best of the 26 templates at a voxel whose centre is inside, from the box sum S of its samples:
// centre and one inside neighbour at 1 and the other 25 at -2/25 give (27/25)·2 - (2/25)·S. Without
// any inside neighbour at this step no template has a defined orientation, so the level is skipped.
double best_template_response(int box_sum) {
  if (box_sum <= -25) return -std::numeric_limits<double>::infinity();
  return 2.0 * 27.0 / 25.0 - 2.0 / 25.0 * box_sum;
}

// All templates tied at the best response (each inside neighbour's) point into the material; the
// tip points the opposite way. Falls back to finer steps where the coarse one sees no material.
Vec3 tip_direction(const VoxelGrid& grid, const VoxelCoord& c, int level) {
  for (int l = level; l >= 0; --l) {
    const int step = 1 << l;
    Vec3 into = Vec3::Zero();
    for (const VoxelCoord& d : neighbour_offsets26()) {
      if (grid.inside(VoxelCoord{c[0] + step * d[0], c[1] + step * d[1], c[2] + step * d[2]})) {
        into += Vec3(d[0], d[1], d[2]).normalized();
      }
    }
    if (into.norm() > 1e-9) return -into.normalized();
  }
  return Vec3::Zero();
}

struct Detection {
  std::size_t voxel;
  double response;
  int level;
};

// Chunks of the inside voxels the per-voxel passes are split into.
constexpr std::size_t kInsideChunks = 8;

std::vector<Tip> tips_in_grid(const VoxelGrid& grid, TaskPool* pool) {
  const std::size_t size = grid.size();
  // The response falls as the box sum grows, so each voxel keeps its smallest sum (the first level
  // reaching it); the response is computed from that for the voxels that may be tips.
  constexpr std::int8_t kNoResponse = std::numeric_limits<std::int8_t>::max();
  // A megabyte or so each, kept per thread between calls: fresh pages for them took more time
  // (page faults and the kernel's zeroing) than the box sums. The levels' sums are independent of
  // each other, so each level has its own and they are summed side by side. (The names are bound
  // here: inside a helper's call, a thread_local's name would be the helper's own.)
  thread_local std::vector<std::int8_t> best_sum_store, best_level_store;
  thread_local std::array<std::vector<std::int8_t>, kLevels> sums_store, work_store;
  thread_local std::vector<std::uint32_t> inside_store;
  auto& best_sum = best_sum_store;
  auto& best_level = best_level_store;
  auto& sums = sums_store;
  auto& work = work_store;
  auto& inside = inside_store;
  grow_to(best_sum, size);
  grow_to(best_level, size);
  // Only inside voxels respond, and they are a fraction of the grid: the passes after the box sums
  // visit them alone, in index order.
  inside.clear();
  for (std::size_t i = 0; i < size; ++i) {
    if (grid.inside(i)) inside.push_back(static_cast<std::uint32_t>(i));
  }
  for_each_index(pool, kLevels, [&](std::size_t l) { dilated_box_sum(grid, 1 << l, sums[l], work[l]); });
  const std::size_t chunks = std::min(kInsideChunks, std::max<std::size_t>(1, inside.size()));
  auto chunk_of = [&](std::size_t chunk) {
    return std::span<const std::uint32_t>(inside.data() + chunk * inside.size() / chunks,
                                          inside.data() + (chunk + 1) * inside.size() / chunks);
  };
  for_each_index(pool, chunks, [&](std::size_t chunk) {
    for (const std::uint32_t i : chunk_of(chunk)) {
      std::int8_t best = kNoResponse, level = 0;
      for (int l = 0; l < kLevels; ++l) {
        const std::int8_t sum = sums[static_cast<std::size_t>(l)][i];
        if (sum > -25 && sum < best) {
          best = sum;
          level = static_cast<std::int8_t>(l);
        }
      }
      best_sum[i] = best;
      best_level[i] = level;
    }
  });

  // 3×3×3 non-maximum suppression over the thresholded responses. Of equal neighbours the one that
  // responds at the finer scale wins (it is closer to the tip: coarse templates answer on a plateau
  // up to a step away), then the lower index, so a plateau yields one detection. A smaller sum is a
  // stronger response (kNoResponse, the largest, the weakest). Outside voxels never respond.
  auto sum_at = [&](std::size_t j) { return grid.inside(j) ? best_sum[j] : kNoResponse; };
  auto level_at = [&](std::size_t j) { return grid.inside(j) ? best_level[j] : std::int8_t{0}; };
  auto beats = [&](std::size_t j, std::size_t i) {
    if (sum_at(j) != best_sum[i]) return sum_at(j) < best_sum[i];
    if (level_at(j) != best_level[i]) return level_at(j) < best_level[i];
    return j < i;
  };
  std::vector<std::vector<Detection>> found(chunks);
  for_each_index(pool, chunks, [&](std::size_t chunk) {
    for (const std::size_t i : chunk_of(chunk)) {
      if (best_sum[i] == kNoResponse) continue;
      const double response = best_template_response(best_sum[i]);
      if (!(response >= kThreshold)) continue;
      const VoxelCoord c = grid.coord(i);
      bool maximum = true;
      for (const VoxelCoord& d : neighbour_offsets26()) {
        const VoxelCoord nb{c[0] + d[0], c[1] + d[1], c[2] + d[2]};
        if (grid.in_bounds(nb) && beats(grid.index(nb), i)) {
          maximum = false;
          break;
        }
      }
      if (maximum) found[chunk].push_back({i, response, best_level[i]});
    }
  });
  std::vector<Detection> detections;
  for (const auto& chunk : found) detections.insert(detections.end(), chunk.begin(), chunk.end());

  // The same tip answers at several scales a few voxels apart: keep the strongest of those within
  // twice the coarser of their template steps.
  std::stable_sort(detections.begin(), detections.end(), [](const Detection& a, const Detection& b) {
    return a.response != b.response ? a.response > b.response : a.level < b.level;
  });
  std::vector<Detection> kept;
  for (const Detection& d : detections) {
    const VoxelCoord c = grid.coord(d.voxel);
    const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const Detection& k) {
      const VoxelCoord o = grid.coord(k.voxel);
      const double reach = 2.0 * (1 << std::max(d.level, k.level));
      const Vec3 offset(c[0] - o[0], c[1] - o[1], c[2] - o[2]);
      return offset.norm() <= reach;
    });
    if (!duplicate) kept.push_back(d);
  }

  std::vector<Tip> tips;
  for (const Detection& d : kept) {
    const VoxelCoord c = grid.coord(d.voxel);
    const Vec3 direction = tip_direction(grid, c, d.level);
    if (direction.isZero()) continue;  // an isolated voxel: no orientation, no tip
    tips.push_back({grid.centre(c), direction});
  }
  return tips;
}

Mesh::FaceHandle closest_face(const Mesh& part, const Vec3& p) {
  Mesh::FaceHandle best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (auto f : part.faces()) {
    const auto [a, b, c] = triangle_corners(part, f);
    if (triangle_box_distance_squared(p, a, b, c) > kNearerMargin * best_d2) continue;  // cannot be nearer
    const double d2 = point_triangle_distance_squared(p, a, b, c);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = f;
    }
  }
  return best;
}

Vec3 any_perpendicular(const Vec3& v) {
  const Vec3 helper = std::abs(v.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return v.cross(helper).normalized();
}

// Rotates unit vector v by `angle_deg` in the plane of v and `towards`.
Vec3 rotate_towards(const Vec3& v, const Vec3& towards, double angle_deg) {
  Vec3 axis = v.cross(towards);
  if (axis.norm() < 1e-12) axis = any_perpendicular(v);  // parallel or opposite: any plane will do
  const Vec3 u = axis.normalized().cross(v);  // unit, orthogonal to v, on the side of `towards`
  const double a = radians(angle_deg);
  return (std::cos(a) * v + std::sin(a) * u).normalized();
}

struct TipCandidate {
  Vec3 build_direction;
  Growth growth;
  double volume = 0.0;  // of the extracted component, from the voxel grid
};

}  // namespace

// The coarse grid SideVolume floods and its inside runs along x, built once per piece: every tip of
// the piece measures its candidates on it. Only SideVolume reads it (the header names the type).
struct TipVolumeGrid {
  TipVolumeGrid(const Mesh& part, TaskPool* pool) : grid(voxelise(part, kVolumeResolution, pool)) {
    const VoxelCoord& d = grid.dims();
    row_first_run.reserve(static_cast<std::size_t>(d[1]) * d[2] + 1);
    for (int z = 0; z < d[2]; ++z) {
      for (int y = 0; y < d[1]; ++y) {
        row_first_run.push_back(static_cast<std::uint32_t>(runs.size()));
        for (int x = 0; x < d[0]; ++x) {
          if (!grid.inside(VoxelCoord{x, y, z})) continue;
          const int first = x;
          while (x + 1 < d[0] && grid.inside(VoxelCoord{x + 1, y, z})) ++x;
          runs.push_back({first, x, y, z});
        }
      }
    }
    row_first_run.push_back(static_cast<std::uint32_t>(runs.size()));
  }

  struct Run {
    int first, last, y, z;  // inside voxels x = first..last of row (y, z)
  };
  static constexpr int kVolumeResolution = 64;
  VoxelGrid grid;
  std::vector<Run> runs;                     // every row's inside runs, rows in index order
  std::vector<std::uint32_t> row_first_run;  // row (y, z) holds runs [row_first_run[z·ny + y], next row's)
};

namespace {

// Volume of the solid on the side {n·x > offset} of a plane, in the component holding a point:
// counted on a coarse voxel grid (6-connected), as the growth's own estimate also counts faces it
// reached across the plane in other components. Each tip asks for some fifty planes, so the flood
// fill runs over the grid's inside runs along x rather than voxel by voxel: the side a voxel lies on
// changes at most once along a run (n·centre is monotone in x), so a run's kept voxels are one
// interval, found by bisection with the same test a voxel-by-voxel fill would make.
class SideVolume {
 public:
  explicit SideVolume(const TipVolumeGrid& volumes)
      : grid_(volumes.grid), runs_(volumes.runs), row_first_run_(volumes.row_first_run),
        kept_(runs_.size()), visited_(runs_.size(), 0) {}

  double operator()(const Vec3& point, const Vec3& n, double offset) {
    ++pass_;
    auto keep = [&](const VoxelCoord& c) { return grid_.inside(c) && on_kept_side(c, n, offset); };
    // The point lies just inside the surface: start from the nearest kept voxel around it.
    const VoxelCoord p = grid_.voxel_of(point);
    std::optional<VoxelCoord> start;
    if (keep(p)) start = p;
    for (const VoxelCoord& d : neighbour_offsets26()) {
      const VoxelCoord c{p[0] + d[0], p[1] + d[1], p[2] + d[2]};
      if (!start && keep(c)) start = c;
    }
    if (!start) return 0.0;
    const std::uint32_t start_run = run_holding(*start);
    queue_.assign(1, start_run);
    visited_[start_run] = pass_;
    std::size_t count = 0;
    const VoxelCoord& d = grid_.dims();
    for (std::size_t head = 0; head < queue_.size(); ++head) {
      const Run& run = runs_[queue_[head]];
      const Interval kept = kept_interval(queue_[head], n, offset);
      count += static_cast<std::size_t>(kept.last - kept.first + 1);
      const std::array<std::array<int, 2>, 4> rows{
          {{run.y - 1, run.z}, {run.y + 1, run.z}, {run.y, run.z - 1}, {run.y, run.z + 1}}};
      for (const auto& [y, z] : rows) {
        if (y < 0 || z < 0 || y >= d[1] || z >= d[2]) continue;
        const std::size_t row = static_cast<std::size_t>(z) * d[1] + y;
        for (std::uint32_t r = row_first_run_[row]; r < row_first_run_[row + 1]; ++r) {
          if (runs_[r].first > kept.last) break;  // runs lie in x order
          if (visited_[r] == pass_ || runs_[r].last < kept.first) continue;
          const Interval other = kept_interval(r, n, offset);
          if (other.first > other.last || other.last < kept.first || other.first > kept.last) continue;
          visited_[r] = pass_;
          queue_.push_back(r);
        }
      }
    }
    return static_cast<double>(count) * grid_.voxel_volume();
  }

 private:
  using Run = TipVolumeGrid::Run;
  struct Interval {
    int first, last;  // empty when first > last
  };
  struct KeptCache {
    std::uint32_t pass = 0;
    Interval interval{};
  };

  // The one test of a voxel's side: the bisection below relies on making exactly the voxel fill's.
  bool on_kept_side(const VoxelCoord& c, const Vec3& n, double offset) const {
    return n.dot(grid_.centre(c)) > offset;
  }

  std::uint32_t run_holding(const VoxelCoord& c) const {
    const std::size_t row = static_cast<std::size_t>(c[2]) * grid_.dims()[1] + c[1];
    std::uint32_t r = row_first_run_[row];
    while (runs_[r].last < c[0]) ++r;
    return r;
  }

  // The voxels of run r on the kept side of the plane, computed once per pass.
  Interval kept_interval(std::uint32_t r, const Vec3& n, double offset) {
    KeptCache& cache = kept_[r];
    if (cache.pass == pass_) return cache.interval;
    const Run& run = runs_[r];
    auto kept = [&](int x) { return on_kept_side(VoxelCoord{x, run.y, run.z}, n, offset); };
    Interval interval{run.first, run.last};
    if (n.x() > 0.0) {  // kept from some x on
      int lo = run.first, hi = run.last + 1;
      while (lo < hi) {
        const int mid = lo + (hi - lo) / 2;
        kept(mid) ? hi = mid : lo = mid + 1;
      }
      interval.first = lo;
    } else if (n.x() < 0.0) {  // kept up to some x
      int lo = run.first - 1, hi = run.last;
      while (lo < hi) {
        const int mid = hi - (hi - lo) / 2;
        kept(mid) ? lo = mid : hi = mid - 1;
      }
      interval.last = lo;
    } else if (!kept(run.first)) {
      interval = {run.first, run.first - 1};
    }
    cache = {pass_, interval};
    return interval;
  }

  const VoxelGrid& grid_;
  const std::vector<Run>& runs_;
  const std::vector<std::uint32_t>& row_first_run_;
  std::vector<KeptCache> kept_;               // per run
  std::vector<std::uint32_t> visited_;        // == pass_: reached by this pass's fill
  std::uint32_t pass_ = 0;
  std::vector<std::uint32_t> queue_;
};

}  // namespace

std::vector<Tip> detect_tips(const VoxelGrid& detection, TaskPool* pool) { return tips_in_grid(detection, pool); }

std::vector<Tip> detect_tips(const Mesh& part, const ProcedureContext& ctx) {
  return detect_tips(detection_grid(part, ctx.pool), ctx.pool);
}

std::shared_ptr<const TipVolumeGrid> tip_volume_grid(const Mesh& part, TaskPool* pool) {
  return std::make_shared<const TipVolumeGrid>(part, pool);
}

std::optional<CutProposal> extract_tip(const Mesh& part, const Tip& tip, const ProcedureContext& ctx, Rng& rng) {
  return extract_tip(part, FaceGraph(part), tip, *tip_volume_grid(part, ctx.pool), ctx, rng);
}

std::optional<CutProposal> extract_tip(const Mesh& part, const FaceGraph& graph, const Tip& tip,
                                       const TipVolumeGrid& volumes, const ProcedureContext& ctx, Rng& rng) {
  if (part.n_faces() == 0 || tip.direction.isZero()) return std::nullopt;
  const std::array<Mesh::FaceHandle, 1> seeds{closest_face(part, tip.position)};
  const double reach = std::max(ctx.model_size, bounding_box(part).diagonal());

  // PRINTABLEPART: the tip prints at the top with build direction n; the sweep runs from it down
  // (along -n). The bed lies below the whole part, so no face counts as resting on it.
  // The growth verified the component of the extracted side {n·x > -stop_height} that holds the
  // seed face, so the anchor is a point just inside the seed face, next to its vertex farthest on
  // that side (the tip position itself can fall in another component when the plane passes near it).
  const Mesh::FaceHandle seed = seeds.front();
  const Vec3 seed_normal = face_unit_normal(part, seed);
  Vec3 seed_centroid = Vec3::Zero();
  for (auto v : part.fv_range(seed)) seed_centroid += part.point(v) / 3.0;
  const double inset = 1e-4 * reach;
  auto anchor_of = [&](const Vec3& n) {
    Vec3 top = seed_centroid;
    for (auto v : part.fv_range(seed)) {
      if (n.dot(part.point(v)) > n.dot(top)) top = part.point(v);
    }
    return Vec3(top + 0.1 * (seed_centroid - top) - inset * seed_normal);
  };
  // One bed height below the part along every unit normal (n·p ≥ −|p|), rather than a pass over the
  // points per growth: the heights only order vertices, and the bed stays out of reach.
  double farthest = 0.0;
  for (const Vec3& p : graph.points) farthest = std::max(farthest, p.norm());
  const double bed = -farthest - reach;
  SideVolume side_volume(volumes);
  // The growths are independent and take most of the time, so they run on the pool; the volumes
  // (SideVolume keeps per-pass state) follow on this thread.
  auto grow = [&](const Vec3& n) {
    return TipCandidate{n, grow_printable_region(graph, seeds, n, bed, -n, ctx, GrowthVolume::not_needed)};
  };
  auto measure = [&](TipCandidate& c) {
    c.volume = side_volume(anchor_of(c.build_direction), c.build_direction, -c.growth.stop_height);
  };
  auto usable = [&](const TipCandidate& c) {
    return c.volume > 0.0 && c.build_direction.dot(anchor_of(c.build_direction)) > -c.growth.stop_height;
  };

  const Vec3 axis = tip.direction.normalized();
  const Vec3 u = any_perpendicular(axis);
  const Vec3 w = axis.cross(u);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double cos_cap = std::cos(radians(kCapHalfAngleDeg));
  std::vector<Vec3> normals{axis};
  while (static_cast<int>(normals.size()) < kCapSamples) {
    // Uniform over the cap's area: cos(polar angle) uniform in [cos cap, 1].
    const double cos_t = 1.0 - uniform(rng) * (1.0 - cos_cap);
    const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
    const double phi = 2.0 * std::numbers::pi * uniform(rng);
    const Vec3 n = cos_t * axis + sin_t * (std::cos(phi) * u + std::sin(phi) * w);
    normals.push_back(n.normalized());
  }
  std::vector<TipCandidate> sampled(normals.size());
  for_each_index(ctx.pool, normals.size(), [&](std::size_t i) { sampled[i] = grow(normals[i]); });
  for (TipCandidate& c : sampled) measure(c);
  auto by_volume = [&](const TipCandidate& a, const TipCandidate& b) {
    return usable(a) != usable(b) ? usable(a) : a.volume > b.volume;
  };
  std::stable_sort(sampled.begin(), sampled.end(), by_volume);

  std::optional<TipCandidate> best;
  auto consider = [&](const TipCandidate& c) {
    if (usable(c) && (!best || c.volume > best->volume)) best = c;
  };
  for (const TipCandidate& c : sampled) consider(c);
  // Each refinement follows its own candidate, so the chains run side by side.
  const auto chains = static_cast<std::size_t>(std::min(kRefinedCandidates, kCapSamples));
  std::vector<std::vector<TipCandidate>> refined(chains);
  for_each_index(ctx.pool, chains, [&](std::size_t r) {
    TipCandidate current = sampled[r];
    for (int step = 0; step < kRefinementSteps && current.growth.limiting_face; ++step) {
      // Tilt the build direction towards the limiting face's normal until it is within θcrit of it.
      const Vec3 limit_normal = face_unit_normal(part, *current.growth.limiting_face);
      const double omega =
          degrees(std::acos(std::clamp(current.build_direction.dot(limit_normal), -1.0, 1.0)));
      const double rotation = std::min(omega - ctx.theta_crit_deg, kMaxRotationDeg);
      if (rotation <= 1e-6) break;  // limited by an unsupported minimum, not by its angle
      current = grow(rotate_towards(current.build_direction, limit_normal, rotation));
      refined[r].push_back(current);
    }
  });
  for (auto& chain : refined) {
    for (TipCandidate& c : chain) {
      measure(c);
      consider(c);
    }
  }
  if (!best) return std::nullopt;

  CutProposal proposal;
  proposal.plane = Plane::from_normal_offset(best->build_direction, -best->growth.stop_height);
  proposal.extracted_side = +1;
  proposal.anchor = anchor_of(best->build_direction);
  proposal.build_direction = best->build_direction;
  proposal.extracted_volume = best->volume;
  return proposal;
}

}  // namespace splitprint::core::partition

#include "partition/voxel_grid.hpp"

#include "partition/task_pool.hpp"

#include <splitprint/core/errors.hpp>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace splitprint::core::partition {

VoxelGrid::VoxelGrid(VoxelCoord dims, const Vec3& origin, double spacing)
    : dims_(dims), origin_(origin), spacing_(spacing) {
  values_.assign(static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]) *
                     static_cast<std::size_t>(dims[2]),
                 std::int8_t{-1});
}

VoxelCoord VoxelGrid::coord(std::size_t index) const {
  const auto nx = static_cast<std::size_t>(dims_[0]);
  const auto ny = static_cast<std::size_t>(dims_[1]);
  return {static_cast<int>(index % nx), static_cast<int>((index / nx) % ny), static_cast<int>(index / (nx * ny))};
}

Vec3 VoxelGrid::centre(const VoxelCoord& c) const {
  return origin_ + spacing_ * Vec3(c[0] + 0.5, c[1] + 0.5, c[2] + 0.5);
}

Vec3 VoxelGrid::centre(const Vec3& fractional) const {
  return origin_ + spacing_ * (fractional + Vec3::Constant(0.5));
}

VoxelCoord VoxelGrid::voxel_of(const Vec3& p) const {
  VoxelCoord c{};
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((p[a] - origin_[a]) / spacing_);
    c[a] = static_cast<int>(std::clamp(f, 0.0, static_cast<double>(dims_[a] - 1)));
  }
  return c;
}

std::size_t VoxelGrid::inside_count() const {
  return static_cast<std::size_t>(std::count(values_.begin(), values_.end(), std::int8_t{1}));
}

namespace {

struct Point2 {
  double x, y;
};

bool lexicographically_less(const Point2& a, const Point2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// Twice the signed area of (p, q, r), evaluated with p and q in a canonical order so that the edge
// seen from its two triangles gives exactly opposite values: a ray can then not slip between them.
double edge_function(const Point2& p, const Point2& q, const Point2& r) {
  if (lexicographically_less(q, p)) return -edge_function(q, p, r);
  return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
}

// Whether a point exactly on edge p->q of a counter-clockwise triangle belongs to it. Antisymmetric
// in p and q, so of two triangles sharing the edge exactly one owns the point.
bool owns_edge(const Point2& p, const Point2& q) { return q.y < p.y || (q.y == p.y && q.x < p.x); }

bool covers(double w, const Point2& p, const Point2& q) { return w > 0.0 || (w == 0.0 && owns_edge(p, q)); }

struct Crossing {
  std::size_t column;
  double z;
};

// Chunks of faces and of columns a voxelisation is split into, so that a helper that starts late
// still finds some left.
constexpr std::size_t kVoxeliseChunks = 8;

}  // namespace

VoxelGrid voxelise(const Mesh& mesh, int resolution, TaskPool* pool) {
  if (mesh.n_faces() == 0) throw InvalidMesh("cannot voxelise a mesh without faces");
  if (resolution < 1) throw std::invalid_argument("voxel resolution must be positive");
  const BoundingBox box = bounding_box(mesh);
  const double longest = box.longest_side();
  if (!(longest > 0.0) || !std::isfinite(longest)) throw InvalidMesh("cannot voxelise a mesh of zero or non-finite extent");
  const double h = longest / resolution;
  VoxelCoord dims{};
  Vec3 origin;
  for (int a = 0; a < 3; ++a) {
    dims[a] = std::max(1, static_cast<int>(std::ceil(box.extent()[a] / h - 1e-9)));
    // Centre the grid on the box so that the slack is split evenly on both sides.
    origin[a] = box.min[a] - 0.5 * (dims[a] * h - box.extent()[a]);
  }
  VoxelGrid grid(dims, origin, h);
  const auto nx = static_cast<std::size_t>(dims[0]);
  const auto ny = static_cast<std::size_t>(dims[1]);
  const std::size_t columns = nx * ny;

  // The crossings of each chunk of faces, in face order: chunk after chunk, they are the crossings
  // of the faces in order.
  const std::size_t n_faces = mesh.n_faces();
  const std::size_t face_chunks = std::min<std::size_t>(kVoxeliseChunks, n_faces);
  std::vector<std::vector<Crossing>> crossings(face_chunks);
  for_each_index(pool, face_chunks, [&](std::size_t chunk) {
    std::vector<Crossing>& found = crossings[chunk];
    found.reserve(2 * n_faces / face_chunks + 16);
    for (std::size_t i = chunk * n_faces / face_chunks; i < (chunk + 1) * n_faces / face_chunks; ++i) {
      const Mesh::FaceHandle f(static_cast<int>(i));
      if (mesh.has_face_status() && mesh.status(f).deleted()) continue;
      std::array<Vec3, 3> p;
      int n = 0;
      for (auto v : mesh.fv_range(f)) p[n++] = mesh.point(v);
      std::array<Point2, 3> q{Point2{p[0].x(), p[0].y()}, Point2{p[1].x(), p[1].y()}, Point2{p[2].x(), p[2].y()}};
      const double area2 = edge_function(q[0], q[1], q[2]);
      if (area2 == 0.0) continue;  // vertical in projection: its neighbours carry the crossing
      if (area2 < 0.0) {
        std::swap(q[1], q[2]);
        std::swap(p[1], p[2]);
      }
      const double xmin = std::min({q[0].x, q[1].x, q[2].x}), xmax = std::max({q[0].x, q[1].x, q[2].x});
      const double ymin = std::min({q[0].y, q[1].y, q[2].y}), ymax = std::max({q[0].y, q[1].y, q[2].y});
      // Columns whose centre (origin + (c + 0.5) h) lies within the triangle's bounds.
      const int i0 = std::max(0, static_cast<int>(std::ceil((xmin - origin.x()) / h - 0.5)));
      const int i1 = std::min(dims[0] - 1, static_cast<int>(std::floor((xmax - origin.x()) / h - 0.5)));
      const int j0 = std::max(0, static_cast<int>(std::ceil((ymin - origin.y()) / h - 0.5)));
      const int j1 = std::min(dims[1] - 1, static_cast<int>(std::floor((ymax - origin.y()) / h - 0.5)));
      for (int j = j0; j <= j1; ++j) {
        for (int c = i0; c <= i1; ++c) {
          const Point2 r{origin.x() + (c + 0.5) * h, origin.y() + (j + 0.5) * h};
          const double w0 = edge_function(q[1], q[2], r);
          const double w1 = edge_function(q[2], q[0], r);
          const double w2 = edge_function(q[0], q[1], r);
          if (!covers(w0, q[1], q[2]) || !covers(w1, q[2], q[0]) || !covers(w2, q[0], q[1])) continue;
          const double z = (w0 * p[0].z() + w1 * p[1].z() + w2 * p[2].z()) / (w0 + w1 + w2);
          found.push_back({static_cast<std::size_t>(c) + nx * static_cast<std::size_t>(j), z});
        }
      }
    }
  });

  // Bucket the crossings by column (counting sort), then fill each column by parity.
  std::vector<std::size_t> start(columns + 1, 0);
  for (const auto& found : crossings) {
    for (const Crossing& c : found) ++start[c.column + 1];
  }
  for (std::size_t c = 0; c < columns; ++c) start[c + 1] += start[c];
  std::vector<double> z_sorted(start.back());
  {
    std::vector<std::size_t> cursor(start.begin(), start.end() - 1);
    for (const auto& found : crossings) {
      for (const Crossing& c : found) z_sorted[cursor[c.column]++] = c.z;
    }
  }
  const std::size_t layer = columns;
  // A voxel is inside when an odd number of its column's crossings lie below its centre: those
  // between crossings 2j and 2j + 1. Each such run of voxels is found from its ends (the first
  // centre above a crossing, checked against the very expression a voxel-by-voxel pass compares),
  // so only the inside voxels are visited.
  auto centre_z = [&](int k) { return origin.z() + (k + 0.5) * h; };
  auto first_above = [&](double z) {
    // A guess from the spacing, clamped (NaN to 0) so that the conversion is defined, then corrected.
    int k = static_cast<int>(std::max(0.0, std::min(std::ceil((z - origin.z()) / h - 0.5), static_cast<double>(dims[2]))));
    while (k > 0 && centre_z(k - 1) > z) --k;
    while (k < dims[2] && !(centre_z(k) > z)) ++k;
    return k;
  };
  // Columns are independent: each sorts its own crossings and sets its own voxels.
  const std::size_t column_chunks = std::min<std::size_t>(kVoxeliseChunks, columns);
  for_each_index(pool, column_chunks, [&](std::size_t chunk) {
    for (std::size_t column = chunk * columns / column_chunks; column < (chunk + 1) * columns / column_chunks;
         ++column) {
      const auto first = z_sorted.begin() + static_cast<std::ptrdiff_t>(start[column]);
      const auto last = z_sorted.begin() + static_cast<std::ptrdiff_t>(start[column + 1]);
      if (first == last) continue;
      std::sort(first, last);
      const std::ptrdiff_t count = last - first;
      for (std::ptrdiff_t enter = 0; enter < count; enter += 2) {
        const int from = first_above(first[enter]);
        const int to = enter + 1 < count ? first_above(first[enter + 1]) : dims[2];
        for (int k = from; k < to; ++k) grid.set(column + layer * static_cast<std::size_t>(k), std::int8_t{1});
      }
    }
  });
  return grid;
}

VoxelGrid detection_grid(const Mesh& part, TaskPool* pool) { return voxelise(part, kDetectionResolution, pool); }

std::span<const VoxelCoord> neighbour_offsets26() {
  static const std::vector<VoxelCoord> offsets = [] {
    std::vector<VoxelCoord> all;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0 || dz != 0) all.push_back({dx, dy, dz});
    return all;
  }();
  return offsets;
}

namespace {

// The stamp arrays of walks that ended, for the next walks: every T-junction detection walks a new
// grid, and a fresh array of a few megabytes cost page faults and the kernel's zeroing each time.
// A few are kept: one per walk that can be at work at once.
class StampArrays {
 public:
  std::vector<std::uint16_t> take() {
    const std::lock_guard lock(mutex_);
    if (free_.empty()) return {};
    std::vector<std::uint16_t> stamps = std::move(free_.back());
    free_.pop_back();
    return stamps;
  }
  void give_back(std::vector<std::uint16_t>&& stamps) {
    const std::lock_guard lock(mutex_);
    if (free_.size() < kKept) free_.push_back(std::move(stamps));
  }

 private:
  static constexpr std::size_t kKept = 4;
  std::mutex mutex_;
  std::vector<std::vector<std::uint16_t>> free_;
};

StampArrays& stamp_arrays() {
  static StampArrays arrays;
  return arrays;
}

}  // namespace

ShellWalk::ShellWalk(const VoxelGrid& grid)
    : padded_{grid.dims()[0] + 2, grid.dims()[1] + 2, grid.dims()[2] + 2}, stamp_(stamp_arrays().take()) {
  const auto px = static_cast<std::size_t>(padded_[0]);
  const auto py = static_cast<std::size_t>(padded_[1]);
  const auto pz = static_cast<std::size_t>(padded_[2]);
  const auto pxy = px * py;
  // Every stamp is written once, row by row: the padding and outside voxels kOutside, inside ones 0.
  stamp_.resize(pxy * pz);
  const std::span<const std::int8_t> values = grid.values();
  const VoxelCoord& n = grid.dims();
  for (std::size_t z = 0; z < pz; ++z) {
    for (std::size_t y = 0; y < py; ++y) {
      Stamp* const row = stamp_.data() + px * (y + py * z);
      if (z == 0 || y == 0 || z + 1 == pz || y + 1 == py) {
        std::fill(row, row + px, kOutside);
        continue;
      }
      const std::int8_t* const source = values.data() + grid.index(VoxelCoord{0, static_cast<int>(y) - 1, static_cast<int>(z) - 1});
      row[0] = kOutside;
      for (int x = 0; x < n[0]; ++x) row[x + 1] = source[x] > 0 ? Stamp{0} : kOutside;
      row[px - 1] = kOutside;
    }
  }
  const auto sx = std::ptrdiff_t{1};
  const auto sy = static_cast<std::ptrdiff_t>(px);
  const auto sz = static_cast<std::ptrdiff_t>(pxy);
  steps_ = {sx, -sx, sy, -sy, sz, -sz};
  links_ = {sx + sy, sx - sy, -sx + sy, -sx - sy, sx + sz, sx - sz,
            -sx + sz, -sx - sz, sy + sz, sy - sz, -sy + sz, -sy - sz};
}

ShellWalk::~ShellWalk() { stamp_arrays().give_back(std::move(stamp_)); }

VoxelCoord ShellWalk::unpad(std::size_t padded_index) const {
  const auto px = static_cast<std::size_t>(padded_[0]);
  const auto py = static_cast<std::size_t>(padded_[1]);
  return {static_cast<int>(padded_index % px) - 1, static_cast<int>((padded_index / px) % py) - 1,
          static_cast<int>(padded_index / (px * py)) - 1};
}

void ShellWalk::start(const VoxelCoord& voxel) {
  if (base_ >= kOutside - 2 * kStampSpan) {  // stamps used up: open every inside voxel again
    for (Stamp& s : stamp_) s = s == kOutside ? kOutside : 0;
    base_ = 0;
  }
  base_ += kStampSpan;
  probes_ = 0;
  distance_ = 0;
  labelled_distance_ = -1;
  whole_spheres_ = true;
  const auto px = static_cast<std::size_t>(padded_[0]);
  const auto pxy = px * static_cast<std::size_t>(padded_[1]);
  shell_.assign(1, static_cast<std::uint32_t>(static_cast<std::size_t>(voxel[0] + 1) +
                                              px * static_cast<std::size_t>(voxel[1] + 1) +
                                              pxy * static_cast<std::size_t>(voxel[2] + 1)));
  stamp_[shell_.front()] = base_;
}

std::size_t ShellWalk::next_shell() {
  ++distance_;
  if (distance_ > kMaxDistance) {
    shell_.clear();
    return 0;
  }
  // Local pointers and a preallocated output: the stores below could alias the vectors' members.
  next_.resize(shell_.size() * steps_.size());
  Stamp* const stamp = stamp_.data();
  std::uint32_t* out = next_.data();
  const auto reached = static_cast<Stamp>(base_ + distance_);
  for (std::uint32_t v : shell_) {
    for (std::ptrdiff_t step : steps_) {
      const auto n = static_cast<std::uint32_t>(v + step);
      if (stamp[n] >= base_) continue;
      stamp[n] = reached;
      *out++ = n;
    }
  }
  next_.resize(static_cast<std::size_t>(out - next_.data()));
  shell_.swap(next_);
  // While the ball inside the shells before is the whole ball |x| + |y| + |z| < distance, this shell
  // lies on the sphere at distance (4d² + 2 voxels), and is all of it when none of those is outside.
  const auto sphere = static_cast<std::size_t>(4 * distance_ * distance_ + 2);
  whole_spheres_ = whole_spheres_ && shell_.size() == sphere;
  return shell_.size();
}

const std::vector<std::size_t>& ShellWalk::shell_components() {
  if (labelled_distance_ == distance_) return sizes_;
  labelled_distance_ = distance_;
  if (whole_spheres_) {  // a whole sphere is linked all round: one component
    labelled_voxels_.assign(shell_.begin(), shell_.end());
    component_start_.assign({0, shell_.size()});
    order_.assign(1, 0);
    sizes_.assign(1, shell_.size());
    return sizes_;
  }
  const auto member = static_cast<Stamp>(base_ + distance_);
  const auto labelled = static_cast<Stamp>(base_ + kLabelled);
  // Every shell voxel is labelled once: the output is sized up front and filled through pointers.
  labelled_voxels_.resize(shell_.size());
  Stamp* const stamp = stamp_.data();
  std::uint32_t* const voxels = labelled_voxels_.data();
  std::size_t end = 0;
  component_start_.assign(1, 0);
  for (std::uint32_t seed : shell_) {
    if (stamp[seed] != member) continue;
    stamp[seed] = labelled;
    voxels[end++] = seed;
    for (std::size_t head = component_start_.back(); head < end; ++head) {
      const std::uint32_t v = voxels[head];
      for (std::ptrdiff_t link : links_) {
        const auto n = static_cast<std::uint32_t>(v + link);
        if (stamp[n] != member) continue;
        stamp[n] = labelled;
        voxels[end++] = n;
      }
    }
    component_start_.push_back(end);
  }
  const std::size_t components = component_start_.size() - 1;
  auto size_of = [&](std::size_t c) { return component_start_[c + 1] - component_start_[c]; };
  order_.resize(components);
  for (std::size_t i = 0; i < components; ++i) order_[i] = i;
  std::stable_sort(order_.begin(), order_.end(), [&](std::size_t a, std::size_t b) { return size_of(a) > size_of(b); });
  sizes_.clear();
  for (std::size_t c : order_) sizes_.push_back(size_of(c));
  return sizes_;
}

Vec3 ShellWalk::component_mean(std::size_t index) const {
  const std::size_t c = order_.at(index);
  Vec3 sum = Vec3::Zero();
  for (std::size_t i = component_start_[c]; i < component_start_[c + 1]; ++i) {
    const VoxelCoord v = unpad(labelled_voxels_[i]);
    sum += Vec3(v[0], v[1], v[2]);
  }
  return sum / static_cast<double>(component_start_[c + 1] - component_start_[c]);
}

int ShellWalk::reach_beyond(std::size_t index, int limit) {
  const std::size_t c = order_.at(index);
  if (probes_ == kProbes) {  // probe stamps used up: every voxel below base_ is open, so zero them
    for (Stamp& s : stamp_) s = s < base_ ? Stamp{0} : s;
    probes_ = 0;
  }
  const auto probe = static_cast<Stamp>(base_ - 1 - probes_++);
  queue_.assign(labelled_voxels_.begin() + static_cast<std::ptrdiff_t>(component_start_[c]),
                labelled_voxels_.begin() + static_cast<std::ptrdiff_t>(component_start_[c + 1]));
  int depth = 0;
  while (depth < limit) {
    next_.clear();
    for (std::uint32_t v : queue_) {
      for (std::ptrdiff_t step : steps_) {
        const auto n = static_cast<std::uint32_t>(v + step);
        // Only voxels farther than the current shell: the walk has not reached them.
        if (stamp_[n] >= base_ || stamp_[n] == probe) continue;
        stamp_[n] = probe;
        next_.push_back(n);
      }
    }
    if (next_.empty()) break;
    queue_.swap(next_);
    ++depth;
  }
  return depth;
}

}  // namespace splitprint::core::partition

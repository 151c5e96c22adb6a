#include "union_cut.hpp"

#include "closed_components.hpp"
#include "deferred_cut.hpp"
#include "procedures.hpp"
#include "task_pool.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <tuple>

namespace splitprint::core::partition {

namespace {

using Triangle = std::array<int, 3>;

// Points this many on-plane tolerances from every plane of a complex belong to one cell only.
constexpr double kSharedPointTolerances = 4.0;

// Hashing of exact coordinates and of sorted vertex triples: cells share points to the last bit.
// The last steps spread every bit of the key into the low ones, which pick the slot.
template <std::size_t N, typename T>
std::uint64_t bits_hash(const std::array<T, N>& key) {
  std::uint64_t h = 1469598103934665603ull;
  for (const T& k : key) {
    h ^= static_cast<std::uint64_t>(k);
    h *= 1099511628211ull;
    h ^= h >> 29;
  }
  h *= 0xff51afd7ed558ccdull;
  return h ^ (h >> 32);
}

// An insert-only table with open addressing in one flat array. Welding the cells looks up every
// point near a plane and every triangle of shared points; std::unordered_map allocated a node for
// each, and those allocations and the pointer chasing were most of the welding's time.
template <typename Key, typename Value>
class FlatTable {
 public:
  explicit FlatTable(std::size_t expected) {
    std::size_t capacity = 16;
    while (capacity < 2 * expected) capacity *= 2;
    slots_.resize(capacity);
  }

  // The value stored under `key`, stored as `value` if there was none; true when it was inserted.
  std::pair<Value*, bool> try_emplace(const Key& key, const Value& value) {
    if (2 * (size_ + 1) > slots_.size()) grow();
    Slot& slot = find(key);
    if (slot.used) return {&slot.value, false};
    slot = {key, value, true};
    ++size_;
    return {&slot.value, true};
  }

 private:
  struct Slot {
    Key key{};
    Value value{};
    bool used = false;
  };

  Slot& find(const Key& key) {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = bits_hash(key) & mask;; i = (i + 1) & mask) {
      if (!slots_[i].used || slots_[i].key == key) return slots_[i];
    }
  }

  void grow() {
    std::vector<Slot> old(slots_.size() * 2);
    old.swap(slots_);
    for (const Slot& slot : old) {
      if (slot.used) find(slot.key) = slot;
    }
  }

  std::vector<Slot> slots_;
  std::size_t size_ = 0;
};

}  // namespace

double surface_distance_squared(const Vec3& p, const Mesh& mesh, double limit2) {
  double d2 = std::numeric_limits<double>::infinity();
  for (auto f : mesh.faces()) {
    const auto [a, b, c] = triangle_corners(mesh, f);
    // A triangle whose box lies farther than the nearest so far (or the limit) cannot be nearer.
    if (triangle_box_distance_squared(p, a, b, c) > kNearerMargin * std::min(d2, limit2)) continue;
    d2 = std::min(d2, point_triangle_distance_squared(p, a, b, c));
  }
  return d2;
}

double distance_to_cell(const Vec3& p, const Mesh& mesh) {
  double solid_angle = 0.0;
  for (auto f : mesh.faces()) {
    const auto [a, b, c] = triangle_corners(mesh, f);
    // Van Oosterom and Strackee's formula for the triangle's solid angle seen from p.
    const Vec3 u = a - p, v = b - p, w = c - p;
    const double lu = u.norm(), lv = v.norm(), lw = w.norm();
    const double numerator = u.dot(v.cross(w));
    const double denominator = lu * lv * lw + u.dot(v) * lw + v.dot(w) * lu + w.dot(u) * lv;
    solid_angle += 2.0 * std::atan2(numerator, denominator);
  }
  return solid_angle > 2.0 * std::numbers::pi ? 0.0 : std::sqrt(surface_distance_squared(p, mesh));
}

WeldedCells::WeldedCells(const CellComplex& complex, const std::vector<char>* only) {
  const auto& cells = complex.cells();
  // Cells share only points and triangles of the caps, which lie in the planes: plane_cut puts both
  // copies of a cap's vertex in its plane or leaves the part's own vertex there within its on-plane
  // tolerance. Only points that near a plane are looked up; every other point is new (hashing every
  // vertex of every cell was most of this).
  const double near = kSharedPointTolerances * complex.on_plane_tolerance();
  auto near_a_plane = [&](const Vec3& p) {
    return std::any_of(complex.planes().begin(), complex.planes().end(),
                       [&](const Plane& plane) { return std::abs(plane.signed_distance(p)) <= near; });
  };
  std::size_t vertices = 0;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    if (only == nullptr || (*only)[c]) vertices += cells[c].mesh->n_vertices();
  }
  // Sized for a tenth of the vertices lying near a plane; the tables grow when more do.
  FlatTable<std::array<std::uint64_t, 3>, int> id_of_point(vertices / 10);
  FlatTable<std::array<int, 3>, std::pair<int, int>> first_holder(vertices / 10);
  std::vector<char> shared_point;  // per point id: it may be shared
  triangles_.resize(cells.size());
  twin_cell_.resize(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c) {
    if (only != nullptr && !(*only)[c]) continue;
    const Mesh& mesh = *cells[c].mesh;
    std::vector<int> id(mesh.n_vertices());
    for (auto v : mesh.vertices()) {
      const Vec3& p = mesh.point(v);
      if (!near_a_plane(p)) {
        id[v.idx()] = static_cast<int>(points_.size());
        points_.push_back(p);
        shared_point.push_back(0);
        continue;
      }
      const std::array<std::uint64_t, 3> key{std::bit_cast<std::uint64_t>(p.x()), std::bit_cast<std::uint64_t>(p.y()),
                                             std::bit_cast<std::uint64_t>(p.z())};
      auto [known, inserted] = id_of_point.try_emplace(key, static_cast<int>(points_.size()));
      if (inserted) {
        points_.push_back(p);
        shared_point.push_back(1);
      }
      id[v.idx()] = *known;
    }
    auto& tris = triangles_[c];
    tris.reserve(mesh.n_faces());
    twin_cell_[c].assign(mesh.n_faces(), -1);
    for (auto f : mesh.faces()) {
      auto fv = mesh.cfv_iter(f);
      Triangle t;
      for (int& corner : t) corner = id[(fv++)->idx()];
      const int index = static_cast<int>(tris.size());
      tris.push_back(t);
      // A triangle with a point of one cell's own is that cell's alone.
      if (!shared_point[static_cast<std::size_t>(t[0])] || !shared_point[static_cast<std::size_t>(t[1])] ||
          !shared_point[static_cast<std::size_t>(t[2])]) {
        continue;
      }
      Triangle key = t;
      std::sort(key.begin(), key.end());
      auto [holder, inserted] = first_holder.try_emplace(key, {static_cast<int>(c), index});
      if (!inserted && holder->first != static_cast<int>(c)) {
        twin_cell_[c][index] = holder->first;
        twin_cell_[holder->first][holder->second] = static_cast<int>(c);
      }
    }
  }
  neighbours_.resize(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c) {
    for (int twin : twin_cell_[c]) {
      if (twin >= 0 && std::find(neighbours_[c].begin(), neighbours_[c].end(), twin) == neighbours_[c].end()) {
        neighbours_[c].push_back(twin);
      }
    }
  }
}

std::vector<Triangle> WeldedCells::soup(const std::vector<char>& in_group, char group) const {
  std::vector<Triangle> soup;
  for (std::size_t c = 0; c < triangles_.size(); ++c) {
    if (in_group[c] != group) continue;
    for (std::size_t t = 0; t < triangles_[c].size(); ++t) {
      const int twin = twin_cell_[c][t];
      if (twin < 0 || in_group[static_cast<std::size_t>(twin)] != group) soup.push_back(triangles_[c][t]);
    }
  }
  return soup;
}

std::vector<Mesh> WeldedCells::glue(const std::vector<Triangle>& soup) const {
  thread_local detail::ComponentScratch scratch;
  return detail::closed_components(points_, soup, scratch);
}

namespace {

constexpr double kNeedleArea2 = 1e-10;
constexpr double kNearPlane = 1e-5;

// The needle test of one triangle, whichever corner it starts at and whichever way it runs.
class NeedleTest {
 public:
  NeedleTest(const Plane& plane, double length_scale)
      : plane_(plane), needle_(kNeedleArea2 * length_scale * length_scale), near_(kNearPlane * length_scale) {}
  bool operator()(const Vec3& a, const Vec3& b, const Vec3& c) const {
    const bool touches = std::abs(plane_.signed_distance(a)) <= near_ || std::abs(plane_.signed_distance(b)) <= near_ ||
                         std::abs(plane_.signed_distance(c)) <= near_;
    return touches && (b - a).cross(c - a).norm() <= needle_;
  }

 private:
  const Plane& plane_;
  double needle_, near_;
};

}  // namespace

bool WeldedCells::has_needle_at(const std::vector<Triangle>& soup, std::span<const Plane> planes,
                                double length_scale) const {
  return std::any_of(planes.begin(), planes.end(), [&](const Plane& plane) {
    const NeedleTest needle(plane, length_scale);
    return std::any_of(soup.begin(), soup.end(), [&](const Triangle& t) {
      return needle(points_[static_cast<std::size_t>(t[0])], points_[static_cast<std::size_t>(t[1])],
                    points_[static_cast<std::size_t>(t[2])]);
    });
  });
}

double needle_length_scale(const ProcedureContext& ctx) {
  return ctx.tolerance.length_scale > 0.0 ? ctx.tolerance.length_scale : ctx.model_size;
}

bool has_needle_at(std::span<const Mesh> pieces, const Plane& plane, double length_scale) {
  const NeedleTest needle(plane, length_scale);
  for (const Mesh& piece : pieces) {
    for (auto f : piece.faces()) {
      const auto [a, b, c] = triangle_corners(piece, f);
      if (needle(a, b, c)) return true;
    }
  }
  return false;
}

CellComplex::CellComplex(const Mesh& part)
    : on_plane_(1e-6 * bounding_box(part).diagonal()), cells_{Cell{std::make_shared<const Mesh>(part), {}, nullptr}} {}

CellComplex CellComplex::borrowing(const Mesh& part) {
  CellComplex complex;
  complex.on_plane_ = 1e-6 * bounding_box(part).diagonal();
  // An aliasing pointer that owns nothing.
  complex.cells_.push_back(Cell{std::shared_ptr<const Mesh>(std::shared_ptr<const Mesh>(), &part), {}, nullptr});
  return complex;
}

namespace {

void require_built(const std::vector<CellComplex::Cell>& cells) {
  for (const CellComplex::Cell& cell : cells) {
    if (!cell.mesh) throw std::logic_error("a cell complex with unbuilt cells was cut or united with its rest");
  }
}

// The cells a cut side makes, one per mesh; they point into the side's vector, which they keep
// alive (moving a vector moves no mesh, where moving an OpenMesh mesh copies it).
void add_cells(std::vector<Mesh>&& pieces, const std::vector<signed char>& sides, std::vector<CellComplex::Cell>& cells) {
  const auto side = std::make_shared<const std::vector<Mesh>>(std::move(pieces));
  for (const Mesh& piece : *side) cells.push_back({std::shared_ptr<const Mesh>(side, &piece), sides, nullptr});
}

}  // namespace

std::optional<CellComplex> CellComplex::cut(const Plane& plane, TaskPool* pool, int sub_parts_side) const {
  require_built(cells_);
  CellComplex next;
  next.on_plane_ = on_plane_;
  next.planes_ = planes_;
  next.planes_.push_back(plane);
  // Per cell: the side a plane clear of its box leaves it on whole (plane_cut would copy it), or 0.
  std::vector<signed char> whole_side(cells_.size(), 0);
  std::vector<std::size_t> crossed;
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    const BoundingBox box = bounding_box(*cells_[c].mesh);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p((corner & 1 ? box.max : box.min).x(), (corner & 2 ? box.max : box.min).y(),
                   (corner & 4 ? box.max : box.min).z());
      lo = std::min(lo, plane.signed_distance(p));
      hi = std::max(hi, plane.signed_distance(p));
    }
    if (lo > 0.0 || hi < 0.0) {
      whole_side[c] = lo > 0.0 ? 1 : -1;
    } else {
      crossed.push_back(c);
    }
  }
  // Per crossed cell on the sub-parts' side of no plane: its piece on the other side stays unbuilt.
  auto builds_one_side = [&](std::size_t c) {
    return sub_parts_side != 0 &&
           std::find(cells_[c].sides.begin(), cells_[c].sides.end(), sub_parts_side) == cells_[c].sides.end();
  };
  // The cells the plane crosses are cut side by side: each cut is independent of the others.
  std::vector<CutResult> results(cells_.size());  // per cell, filled for the crossed ones
  std::vector<std::shared_ptr<detail::UnbuiltSide>> unbuilt(cells_.size());
  try {
    for_each_index(pool, crossed.size(), [&](std::size_t i) {
      const std::size_t c = crossed[i];
      if (builds_one_side(c)) {
        unbuilt[c] = std::make_shared<detail::UnbuiltSide>();
        results[c] = detail::plane_cut_building_one_side(*cells_[c].mesh, plane, on_plane_, parallel_for(pool),
                                                         sub_parts_side, *unbuilt[c]);
      } else {
        results[c] = plane_cut(*cells_[c].mesh, plane, on_plane_, parallel_for(pool));
      }
    });
  } catch (const InvalidMesh&) {
    return std::nullopt;
  }
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    const Cell& cell = cells_[c];
    if (whole_side[c] != 0) {
      Cell whole = cell;
      whole.sides.push_back(whole_side[c]);
      next.cells_.push_back(std::move(whole));
      continue;
    }
    CutResult& result = results[c];
    for (auto [pieces, s] : {std::pair{&result.above, 1}, std::pair{&result.below, -1}}) {
      std::vector<signed char> sides = cell.sides;
      sides.push_back(static_cast<signed char>(s));
      if (unbuilt[c] && s != sub_parts_side) {
        next.cells_.push_back({nullptr, std::move(sides), std::move(unbuilt[c])});
      } else {
        add_cells(std::move(*pieces), sides, next.cells_);
      }
    }
  }
  return next;
}

bool CellComplex::build_cells() {
  std::vector<Cell> cells;
  cells.reserve(cells_.size());
  for (const Cell& cell : cells_) {
    if (cell.mesh) {
      cells.push_back(cell);
      continue;
    }
    try {
      add_cells(cell.unbuilt->build(), cell.sides, cells);
    } catch (const InvalidMesh&) {
      return false;
    }
  }
  cells_ = std::move(cells);
  return true;
}

std::optional<UnionCut> CellComplex::unite(int side, const Vec3& anchor, double length_scale, bool with_rest) const {
  // The anchor's cell: the one holding it, or else the nearest to it; on the sub-parts' side of the
  // most planes where cells touch it alike (an anchor on a face the cells share).
  const std::size_t n = cells_.size();
  std::vector<std::ptrdiff_t> on_side(n);  // per cell: the planes it lies on `side` of
  for (std::size_t c = 0; c < n; ++c) on_side[c] = std::count(cells_[c].sides.begin(), cells_[c].sides.end(), side);
  // The cells are measured nearest box first: once the cell holding the anchor is found, a cell
  // whose box lies farther cannot be nearer or tie (the margin covers rounding), and its distance,
  // a pass over every face, is not needed. The choice is the same in any order: least distance,
  // then most planes on the side, then the lowest index.
  std::vector<std::pair<double, std::size_t>> by_box;
  for (std::size_t c = 0; c < n; ++c) {
    if (on_side[c] > 0) by_box.emplace_back(distance_to_box(anchor, bounding_box(*cells_[c].mesh)), c);
  }
  std::sort(by_box.begin(), by_box.end());
  std::size_t anchor_cell = n;
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& [box_distance, c] : by_box) {
    if (anchor_cell != n && (1.0 - 1e-9) * box_distance > nearest) break;
    const double d = distance_to_cell(anchor, *cells_[c].mesh);
    if (anchor_cell == n ||
        std::tuple(d, -on_side[c], c) < std::tuple(nearest, -on_side[anchor_cell], anchor_cell)) {
      anchor_cell = c;
      nearest = d;
    }
  }
  if (anchor_cell == n) return std::nullopt;

  if (with_rest) require_built(cells_);
  // Without the rest, only cells on the sub-parts' side of some plane can be in the union: the
  // others (the rest above every plane, most of the part) need no welding, nor building.
  std::vector<char> candidate;
  if (!with_rest) {
    candidate.resize(n);
    for (std::size_t c = 0; c < n; ++c) candidate[c] = on_side[c] > 0;
  }
  const WeldedCells welded(*this, with_rest ? nullptr : &candidate);
  // Each sub-part: the cells on the plane's side reached from the anchor's cell through shared caps.
  std::vector<char> extracted(n, 0);
  for (std::size_t i = 0; i < planes_.size(); ++i) {
    if (cells_[anchor_cell].sides[i] != side) continue;
    std::vector<char> seen(n, 0);
    std::vector<std::size_t> stack{anchor_cell};
    seen[anchor_cell] = 1;
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      extracted[c] = 1;
      for (int m : welded.neighbours(c)) {
        if (!seen[m] && cells_[m].sides[i] == side) {
          seen[m] = 1;
          stack.push_back(static_cast<std::size_t>(m));
        }
      }
    }
  }

  // A needle refuses the union whatever the glue makes of it, so the soups are tested first: a
  // third of base extraction's trials end there, and the glue is then not needed.
  const std::vector<Triangle> union_soup = welded.soup(extracted, 1);
  const std::vector<Triangle> rest_soup = with_rest ? welded.soup(extracted, 0) : std::vector<Triangle>{};
  if (welded.has_needle_at(rest_soup, planes_, length_scale) || welded.has_needle_at(union_soup, planes_, length_scale)) {
    return std::nullopt;
  }
  try {
    std::vector<Mesh> united = welded.glue(union_soup);
    if (united.size() != 1) return std::nullopt;
    return UnionCut{std::move(united.front()), with_rest ? welded.glue(rest_soup) : std::vector<Mesh>{}};
  } catch (const InvalidMesh&) {
    return std::nullopt;
  }
}

std::optional<UnionCut> union_cut(const Mesh& part, std::span<const Plane> planes, int side, const Vec3& anchor,
                                  double length_scale, TaskPool* pool) {
  std::optional<CellComplex> complex = CellComplex::borrowing(part);
  for (const Plane& plane : planes) {
    complex = complex->cut(plane, pool);
    if (!complex) return std::nullopt;
  }
  return complex->unite(side, anchor, length_scale, /*with_rest=*/true);
}

}  // namespace splitprint::core::partition

#include <splitprint/printer/bed_layout.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>
#include <sstream>

namespace splitprint::printer {
namespace {

class LayoutCategory : public std::error_category {
 public:
  const char* name() const noexcept override { return "splitprint.layout"; }
  std::string message(int value) const override {
    switch (static_cast<LayoutErrc>(value)) {
      case LayoutErrc::part_too_large: return "a part does not fit the bed";
      case LayoutErrc::bad_footprint: return "a part's footprint is degenerate";
      case LayoutErrc::bad_bed: return "the bed is smaller than its margins";
    }
    return "unknown layout error";
  }
};

Error layout_error(LayoutErrc e, std::string message) { return Error{make_error_code(e), std::move(message)}; }

double cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

Point2 rotated(const Point2& p, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  return {c * p.x - s * p.y, s * p.x + c * p.y};
}

struct Rect {
  double x = 0, y = 0, w = 0, h = 0;
};

bool contains(const Rect& outer, const Rect& inner) {
  return inner.x >= outer.x && inner.y >= outer.y && inner.x + inner.w <= outer.x + outer.w &&
         inner.y + inner.h <= outer.y + outer.h;
}

// One plate's free space as maximal free rectangles (Jylänki's MaxRects).
class FreeSpace {
 public:
  FreeSpace(double w, double h) : free_{{0, 0, w, h}} {}

  // The bottom-left-most spot where a w × h box fits, scored by the shorter leftover side.
  std::optional<std::pair<Rect, double>> best_spot(double w, double h) const {
    std::optional<std::pair<Rect, double>> best;
    for (const Rect& f : free_) {
      if (w > f.w || h > f.h) continue;
      const double score = std::min(f.w - w, f.h - h);
      if (!best || score < best->second) best = {{f.x, f.y, w, h}, score};
    }
    return best;
  }

  void occupy(const Rect& used) {
    std::vector<Rect> next;
    for (const Rect& f : free_) {
      const bool overlaps = used.x < f.x + f.w && used.x + used.w > f.x && used.y < f.y + f.h && used.y + used.h > f.y;
      if (!overlaps) {
        next.push_back(f);
        continue;
      }
      if (used.x > f.x) next.push_back({f.x, f.y, used.x - f.x, f.h});
      if (used.x + used.w < f.x + f.w) next.push_back({used.x + used.w, f.y, f.x + f.w - used.x - used.w, f.h});
      if (used.y > f.y) next.push_back({f.x, f.y, f.w, used.y - f.y});
      if (used.y + used.h < f.y + f.h) next.push_back({f.x, used.y + used.h, f.w, f.y + f.h - used.y - used.h});
    }
    free_.clear();
    for (std::size_t i = 0; i < next.size(); ++i) {
      bool redundant = false;
      for (std::size_t j = 0; j < next.size() && !redundant; ++j)
        redundant = i != j && contains(next[j], next[i]) && (!contains(next[i], next[j]) || j < i);
      if (!redundant) free_.push_back(next[i]);
    }
  }

 private:
  std::vector<Rect> free_;
};

// A rotation of a hull and its bounding box there.
struct Pose {
  double radians = 0;
  double min_x = 0, min_y = 0, w = 0, h = 0;
};

// Rotations worth trying: 0°, 90°, and each hull edge laid along x or y (a rectangle's minimum
// bounding box has a side on a hull edge).
std::vector<Pose> candidate_poses(const std::vector<Point2>& hull) {
  std::vector<double> angles = {0.0, std::numbers::pi / 2};
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Point2& a = hull[i];
    const Point2& b = hull[(i + 1) % hull.size()];
    const double edge = -std::atan2(b.y - a.y, b.x - a.x);
    angles.push_back(edge);
    angles.push_back(edge + std::numbers::pi / 2);
  }
  std::vector<Pose> poses;
  for (double angle : angles) {
    Pose pose{angle, 1e300, 1e300, 0, 0};
    double max_x = -1e300, max_y = -1e300;
    for (const Point2& p : hull) {
      const Point2 q = rotated(p, angle);
      pose.min_x = std::min(pose.min_x, q.x);
      pose.min_y = std::min(pose.min_y, q.y);
      max_x = std::max(max_x, q.x);
      max_y = std::max(max_y, q.y);
    }
    pose.w = max_x - pose.min_x;
    pose.h = max_y - pose.min_y;
    poses.push_back(pose);
  }
  // Smallest box first: among equally good spots the tighter pose wins.
  std::sort(poses.begin(), poses.end(), [](const Pose& a, const Pose& b) { return a.w * a.h < b.w * b.h; });
  return poses;
}

std::string size_text(double w, double h) {
  std::ostringstream out;
  out.precision(1);
  out << std::fixed << w << " x " << h << " mm";
  return out.str();
}

}  // namespace

const std::error_category& layout_category() noexcept {
  static const LayoutCategory category;
  return category;
}

std::error_code make_error_code(LayoutErrc e) noexcept { return {static_cast<int>(e), layout_category()}; }

std::vector<Point2> convex_hull(std::vector<Point2> points) {
  std::sort(points.begin(), points.end(), [](const Point2& a, const Point2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  points.erase(std::unique(points.begin(), points.end(), [](const Point2& a, const Point2& b) { return a.x == b.x && a.y == b.y; }),
               points.end());
  if (points.size() < 3) return points;
  // Andrew's monotone chain.
  std::vector<Point2> hull(2 * points.size());
  std::size_t k = 0;
  for (const Point2& p : points) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

double polygon_area(const std::vector<Point2>& polygon) {
  double twice = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Point2& a = polygon[i];
    const Point2& b = polygon[(i + 1) % polygon.size()];
    twice += a.x * b.y - b.x * a.y;
  }
  return std::abs(twice) / 2.0;
}

Result<BedLayout> layout_parts(const std::vector<Footprint>& parts, const LayoutOptions& options) {
  // Boxes carry half the gap on every side, so the usable bed grows by one gap.
  const double bin_w = options.bed_x - 2 * options.edge_margin + options.gap;
  const double bin_h = options.bed_y - 2 * options.edge_margin + options.gap;
  if (!(options.bed_x > 0) || !(options.bed_y > 0) || !(options.gap >= 0) || !(options.edge_margin >= 0) ||
      bin_w <= options.gap || bin_h <= options.gap)
    return layout_error(LayoutErrc::bad_bed, "bed " + size_text(options.bed_x, options.bed_y) +
                                                 " leaves no room inside its edge margins");

  std::vector<std::vector<Point2>> hulls;
  std::vector<std::vector<Pose>> poses;
  for (const auto& part : parts) {
    for (const Point2& p : part.outline)
      if (!std::isfinite(p.x) || !std::isfinite(p.y))
        return layout_error(LayoutErrc::bad_footprint, "part \"" + part.name + "\": its footprint has a non-finite point");
    hulls.push_back(convex_hull(part.outline));
    if (hulls.back().size() < 3 || polygon_area(hulls.back()) <= 0.0)
      return layout_error(LayoutErrc::bad_footprint, "part \"" + part.name + "\": its footprint has no area");
    poses.push_back(candidate_poses(hulls.back()));
    const bool fits = std::any_of(poses.back().begin(), poses.back().end(), [&](const Pose& p) {
      return p.w + options.gap <= bin_w && p.h + options.gap <= bin_h;
    });
    if (!fits) {
      const Pose& tightest = poses.back().front();
      return layout_error(LayoutErrc::part_too_large,
                          "part \"" + part.name + "\" (" + size_text(tightest.w, tightest.h) +
                              " at best) does not fit the bed of " + size_text(options.bed_x, options.bed_y) +
                              " inside its edge margins; partition with the bed size");
    }
  }

  // First fit decreasing: the largest hulls first, each onto the first plate with room.
  std::vector<int> order(parts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return polygon_area(hulls[a]) > polygon_area(hulls[b]); });
  BedLayout layout;
  layout.placements.resize(parts.size());
  std::vector<FreeSpace> plates;
  for (int index : order) {
    std::optional<std::tuple<std::size_t, Rect, Pose>> chosen;
    for (std::size_t plate = 0; plate <= plates.size() && !chosen; ++plate) {
      if (plate == plates.size()) plates.emplace_back(bin_w, bin_h);
      // The tightest pose that fits anywhere here: a looser one would waste the plate's area.
      for (const Pose& pose : poses[index]) {
        if (const auto spot = plates[plate].best_spot(pose.w + options.gap, pose.h + options.gap)) {
          chosen = {plate, spot->first, pose};
          break;
        }
      }
    }
    const auto& [plate, rect, pose] = *chosen;
    plates[plate].occupy(rect);
    Placement& placement = layout.placements[index];
    placement.plate = static_cast<int>(plate);
    placement.rotation_deg = pose.radians * 180.0 / std::numbers::pi;
    placement.dx = rect.x + options.edge_margin - pose.min_x;
    placement.dy = rect.y + options.edge_margin - pose.min_y;
    for (const Point2& p : hulls[index]) {
      const Point2 q = rotated(p, pose.radians);
      placement.placed_hull.push_back({q.x + placement.dx, q.y + placement.dy});
    }
    if (layout.plates.size() <= plate) layout.plates.resize(plate + 1);
    layout.plates[plate].parts.push_back(index);
    layout.plates[plate].fill_ratio += polygon_area(hulls[index]) / (options.bed_x * options.bed_y);
  }
  return layout;
}

}  // namespace splitprint::printer

#include "partition/bed_fit.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <vector>

namespace splitprint::core::partition {

namespace {
using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_2;
constexpr int kSampledTurns = 360;  // over half a turn: every half degree
}  // namespace

std::optional<double> turn_to_fit(const Mesh& mesh, const Eigen::Matrix3d& up, const BuildVolume& bed) {
  std::vector<Point> footprint;
  footprint.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) {
    const Vec3 p = up * mesh.point(v);
    footprint.emplace_back(p.x(), p.y());
  }
  std::vector<Point> hull;
  CGAL::convex_hull_2(footprint.begin(), footprint.end(), std::back_inserter(hull));
  if (hull.empty()) return std::nullopt;

  // A box's sides repeat every half turn, so half a turn is enough.
  std::vector<double> turns;
  for (int i = 0; i < kSampledTurns; ++i) turns.push_back(std::numbers::pi * i / kSampledTurns);
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Point& a = hull[i];
    const Point& b = hull[(i + 1) % hull.size()];
    const double along_x = -std::atan2(b.y() - a.y(), b.x() - a.x());
    turns.push_back(along_x);
    turns.push_back(along_x + std::numbers::pi / 2);
  }
  std::optional<double> best;
  double best_room = 0.0;
  for (double turn : turns) {
    const double c = std::cos(turn), s = std::sin(turn);
    double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x, min_y = min_x, max_y = -min_x;
    for (const Point& p : hull) {
      const double x = c * p.x() - s * p.y(), y = s * p.x() + c * p.y();
      min_x = std::min(min_x, x);
      max_x = std::max(max_x, x);
      min_y = std::min(min_y, y);
      max_y = std::max(max_y, y);
    }
    const double room = std::min(bed.x - (max_x - min_x), bed.y - (max_y - min_y));
    if (room >= 0.0 && (!best || room > best_room)) {
      best = turn;
      best_room = room;
    }
  }
  return best;
}

}  // namespace splitprint::core::partition

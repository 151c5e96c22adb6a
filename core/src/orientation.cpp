#include <splitprint/core/orientation.hpp>

#include "overhang_screen.hpp"
#include "resting_regions.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace splitprint::core {

namespace {

// Two candidate directions closer than this (in cosine) are the same candidate.
constexpr double kSameDirectionCosine = 1.0 - 1e-9;

// Evenly spread unit vectors (a Fibonacci spiral from +z to -z).
std::vector<Vec3> sphere_sample(int count) {
  std::vector<Vec3> directions;
  directions.reserve(static_cast<std::size_t>(std::max(count, 0)));
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / count;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * i;
    directions.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return directions;
}

// Inward normals of the planar regions large enough to rest on, biggest first, then the sample.
std::vector<Vec3> candidate_directions(const Mesh& mesh, const OrientationOptions& options) {
  std::vector<Vec3> candidates;
  auto add = [&](const Vec3& d) {
    for (const Vec3& c : candidates) {
      if (c.dot(d) > kSameDirectionCosine) return;
    }
    candidates.push_back(d);
  };
  for (const auto& region : resting_candidates_by_share(mesh, options.min_region_area_fraction)) {
    add(region.direction);
  }
  // The sample's directions lie far apart from one another, so each is compared with the regions'
  // only (comparing all pairs was 125 thousand products per search).
  const std::size_t from_regions = candidates.size();
  for (const Vec3& d : sphere_sample(options.sphere_samples)) {
    const bool known = std::any_of(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(from_regions),
                                   [&](const Vec3& c) { return c.dot(d) > kSameDirectionCosine; });
    if (!known) candidates.push_back(d);
  }
  return candidates;
}

bool less_violating(const PrintabilityReport& a, const PrintabilityReport& b) {
  if (a.weighted_violation_area != b.weighted_violation_area) {
    return a.weighted_violation_area < b.weighted_violation_area;
  }
  return a.overhang_area < b.overhang_area;
}

// When no candidate is printable, this many of those with the least screened violation get the
// full check, to pick the least violating.
constexpr std::size_t kRankedUnprintable = 8;

}  // namespace

OrientationResult find_build_direction(const Mesh& mesh, double theta_crit_deg,
                                       const OrientationOptions& options) {
  OverhangScreen screen(mesh, theta_crit_deg, options.tolerance);
  return find_build_direction(mesh, theta_crit_deg, options, screen);
}

OrientationResult find_build_direction(const Mesh& mesh, double theta_crit_deg, const OrientationOptions& options,
                                       OverhangScreen& screen) {
  const std::vector<Vec3> candidates = candidate_directions(mesh, options);
  OrientationResult best;
  bool have_best = false;
  auto consider = [&](const Vec3& d) {
    PrintabilityReport report = check_printable(mesh, bed_plane(mesh, d), theta_crit_deg, options.tolerance);
    ++best.full_checks;
    if (report.printable && options.accept && !options.accept(d)) {
      if (!best.turned_down) best.turned_down = d;
      return;
    }
    if (report.printable || !have_best || less_violating(report, best.report)) {
      best.build_direction = d;
      best.printable = report.printable;
      best.report = std::move(report);
      have_best = true;
    }
  };
  for (const Vec3& d : candidates) {
    ++best.candidates_tried;
    if (screen.rules_out(screen.violation_lower_bound(d))) continue;
    consider(d);
    if (best.printable) return best;
  }
  if (!options.rank_unprintable || candidates.empty()) return best;
  std::vector<std::pair<double, std::size_t>> ranked;
  ranked.reserve(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    ranked.emplace_back(screen.full_violation_lower_bound(candidates[i]), i);
  }
  const std::size_t count = std::min(kRankedUnprintable, ranked.size());
  std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(count), ranked.end());
  for (std::size_t k = 0; k < count; ++k) consider(candidates[ranked[k].second]);
  return best;
}

}  // namespace splitprint::core

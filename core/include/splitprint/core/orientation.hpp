#pragma once
// Searching for a build direction that makes a whole part printable.

#include <splitprint/core/printability.hpp>

#include <functional>
#include <optional>

namespace splitprint::core {

struct OrientationOptions {
  int sphere_samples = 500;         // directions sampled evenly on the sphere, after the planar ones
  double min_region_area_fraction = 0.002;  // planar regions smaller than this × surface area are skipped
  PrintabilityTolerance tolerance{};
  // When no candidate is printable, still find the least violating one (a few extra full checks);
  // callers that only need to know whether a printable direction exists turn this off.
  bool rank_unprintable = true;
  // When set, a printable direction counts only if this accepts it (a caller that must fit the part
  // in a build volume turns down a pose that does not fit), and the search goes on past one it
  // turns down; such a direction is not ranked among the unprintable either.
  std::function<bool(const Vec3&)> accept;
};

struct OrientationResult {
  Vec3 build_direction;        // the best direction found (printable if `printable`)
  PrintabilityReport report;   // the check for that direction
  bool printable = false;
  int candidates_tried = 0;   // directions considered
  int full_checks = 0;        // of those, how many the cheap overhang screen passed to check_printable
  // The first printable direction options.accept turned down, if any.
  std::optional<Vec3> turned_down;
};

// Tries candidates from the large planar regions first (their inward normals), then a sphere sample;
// returns the first printable one that options.accept accepts, or else (with rank_unprintable) the
// least violating of the few with the smallest overhang area. A cheap overhang screen spares the
// full check on most candidates.
OrientationResult find_build_direction(const Mesh& mesh, double theta_crit_deg,
                                       const OrientationOptions& options = {});

}  // namespace splitprint::core

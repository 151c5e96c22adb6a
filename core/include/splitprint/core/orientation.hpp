#pragma once
// Searching for a build direction that makes a whole part printable.

#include <splitprint/core/printability.hpp>

#include <optional>

namespace splitprint::core {

struct OrientationOptions {
  int sphere_samples = 500;         // directions sampled evenly on the sphere, after the planar ones
  double min_region_area_fraction = 0.002;  // planar regions smaller than this × surface area are skipped
  PrintabilityTolerance tolerance{};
};

struct OrientationResult {
  Vec3 build_direction;        // the best direction found (printable if `printable`)
  PrintabilityReport report;   // the check for that direction
  bool printable = false;
  int candidates_tried = 0;
};

// Tries candidates from the large planar regions first (their inward normals), then a sphere sample;
// returns the first printable one, or the one with the least weighted violation area.
OrientationResult find_build_direction(const Mesh& mesh, double theta_crit_deg,
                                       const OrientationOptions& options = {});

}  // namespace splitprint::core

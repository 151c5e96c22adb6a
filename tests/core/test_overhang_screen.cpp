// The overhang screen must never rule out a direction the full printability check passes, and its
// bound must stay below the check's weighted violation area; over real models and random directions.

#include "../../core/src/overhang_screen.hpp"
#include "paths.hpp"
#include "shapes.hpp"

#include <splitprint/core/orientation.hpp>
#include <splitprint/core/printability.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace splitprint::core {
namespace {

constexpr int kDirectionsPerModel = 60;

// Compares screen and check along many directions; returns how many the screen ruled out.
int compare_with_check(const Mesh& mesh, double theta, const PrintabilityTolerance& tolerance, std::uint64_t seed,
                       const std::string& name) {
  OverhangScreen screen(mesh, theta, tolerance);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  int ruled_out = 0;
  for (int i = 0; i < kDirectionsPerModel; ++i) {
    const Vec3 d = Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized();
    const PrintabilityReport report = check_printable(mesh, bed_plane(mesh, d), theta, tolerance);
    const double full = screen.full_violation_lower_bound(d);
    EXPECT_LE(full, report.weighted_violation_area * (1 + 1e-9) + 1e-12) << name << " direction " << d.transpose();
    const bool out = screen.rules_out(screen.violation_lower_bound(d));
    if (report.printable) {
      EXPECT_FALSE(out) << name << " direction " << d.transpose();
    }
    ruled_out += out;
  }
  return ruled_out;
}

TEST(OverhangScreen, NeverRulesOutWhatTheCheckPassesOnRealModels) {
  for (const char* folder : {"paper", "cad", "organic"}) {
    for (const auto& path : test::shared_models(folder)) {
      const Mesh mesh = load_mesh(path).mesh;
      const double size = bounding_box(mesh).longest_side();
      for (double theta : {135.0, 150.0, 160.0}) {
        compare_with_check(mesh, theta, PrintabilityTolerance::strict(), 7, path.filename().string());
        compare_with_check(mesh, theta, PrintabilityTolerance::paper(size), 8, path.filename().string());
      }
    }
  }
}

TEST(OverhangScreen, LowestHeightIsTheLowestVertexInEveryDirection) {
  // The screen skips groups and chunks of vertices whose box lies above the lowest vertex so far:
  // the minimum must still be exact, for directions far apart (the last one's vertex no help) and
  // close together (the same vertex or a neighbour's).
  for (const char* model : {"models/paper/fertility.obj", "models/paper/octopus.obj", "models/cad/bracket.stl"}) {
    const Mesh mesh = load_mesh(test::shared_path(model)).mesh;
    OverhangScreen screen(mesh, 150, PrintabilityTolerance::strict());
    std::mt19937_64 rng(11);
    std::normal_distribution<double> gauss;
    Vec3 d = Vec3::UnitZ();
    for (int i = 0; i < 400; ++i) {
      const Vec3 step(gauss(rng), gauss(rng), gauss(rng));
      d = (i % 2 == 0 ? step : Vec3(d + 0.02 * step)).normalized();
      double lowest = std::numeric_limits<double>::infinity();
      for (auto v : mesh.vertices()) lowest = std::min(lowest, d.dot(mesh.point(v)));
      EXPECT_EQ(screen.lowest_height(d), lowest) << model << " direction " << d.transpose();
    }
  }
}

// Each direction screened in turn by one screen, and by a screen that has seen no other; returns how
// many of them the screen ruled out.
int compare_with_fresh_screens(const Mesh& mesh, double theta, const PrintabilityTolerance& tolerance,
                               const std::vector<Vec3>& directions, const std::string& name) {
  OverhangScreen screen(mesh, theta, tolerance);
  int ruled_out = 0;
  for (const Vec3& d : directions) {
    OverhangScreen fresh(mesh, theta, tolerance);
    const bool out = screen.rules_out(screen.violation_lower_bound(d));
    EXPECT_EQ(out, fresh.rules_out(fresh.violation_lower_bound(d))) << name << " direction " << d.transpose();
    ruled_out += out;
  }
  return ruled_out;
}

// Small random steps from `from`.
std::vector<Vec3> random_walk(const Vec3& from, double step, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  std::vector<Vec3> walk;
  Vec3 d = from;
  for (int i = 0; i < count; ++i) {
    d = Vec3(d + step * Vec3(gauss(rng), gauss(rng), gauss(rng))).normalized();
    walk.push_back(d);
  }
  return walk;
}

// Directions tilted from +z by tilt_deg ± swing_deg, the tilt swinging back and forth while the
// azimuth turns slowly: each direction near the last, in and out of a range of tilts.
std::vector<Vec3> swinging_tilts(double tilt_deg, double swing_deg, int count) {
  std::vector<Vec3> directions;
  for (int i = 0; i < count; ++i) {
    const double tilt = (tilt_deg + swing_deg * std::sin(0.7 * i)) * std::numbers::pi / 180.0;
    const double azimuth = 0.05 * i;
    directions.emplace_back(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  }
  return directions;
}

TEST(OverhangScreen, WitnessesOfNearbyDirectionsDecideAsAFreshScreenDoes) {
  // A screen tries first the faces that ruled out the nearest of the directions it ruled out lately.
  // Along the golden-angle spiral the direction search walks, and along random walks of small steps,
  // each direction must be ruled out exactly when a screen that has seen no other is.
  std::vector<Vec3> spiral;
  constexpr int kSpiral = 300;
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < kSpiral; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / kSpiral;
    const double r = std::sqrt(1.0 - z * z);
    spiral.emplace_back(r * std::cos(golden_angle * i), r * std::sin(golden_angle * i), z);
  }
  std::vector<Vec3> directions = spiral;
  const std::vector<Vec3> walk = random_walk(-Vec3::UnitZ(), 0.05, 100, 5);
  directions.insert(directions.end(), walk.begin(), walk.end());
  for (const char* model : {"models/paper/fertility.obj", "models/paper/octopus.obj", "models/cad/bracket.stl"}) {
    const Mesh mesh = load_mesh(test::shared_path(model)).mesh;
    const double size = bounding_box(mesh).longest_side();
    compare_with_fresh_screens(mesh, 150, PrintabilityTolerance::strict(), directions, model);
    compare_with_fresh_screens(mesh, 150, PrintabilityTolerance::paper(size), directions, model);
  }
  // A cone on its tip, its sides 30° off vertical, prints from directions up to 15° off its axis at
  // θcrit 135°, and from none further off: a witness must not count faces that no longer overhang,
  // nor faces in the bed's band (a slab on its face, a little tilted, with the paper's tolerance).
  const Mesh cone = test::downward_cone(10, 17.32, 48);
  const std::vector<Vec3> around_axis = swinging_tilts(15, 6, 400);
  const int cone_out = compare_with_fresh_screens(cone, 135, PrintabilityTolerance::strict(), around_axis, "cone");
  EXPECT_GT(cone_out, 0);
  EXPECT_LT(cone_out, static_cast<int>(around_axis.size()));
  const Mesh slab = test::box(30, 20, 2);
  const std::vector<Vec3> near_up = swinging_tilts(1, 1, 300);
  const int slab_out = compare_with_fresh_screens(slab, 135, PrintabilityTolerance::paper(30), near_up, "slab");
  EXPECT_GT(slab_out, 0);
  EXPECT_LT(slab_out, static_cast<int>(near_up.size()));
}

TEST(OverhangScreen, ADirectionSearchOnAUsedScreenFindsWhatAFreshOneFinds) {
  // The partitioner screens a piece's hints first and hands the screen to the direction search:
  // the directions screened before must not change what it finds, nor how many candidates it
  // checks in full.
  OrientationOptions options;
  options.rank_unprintable = false;
  int printable = 0, unprintable = 0;
  std::vector<std::pair<std::string, Mesh>> meshes{{"box", test::box(2, 3, 4)},
                                                   {"cone", test::downward_cone(10, 17.32, 48)}};
  for (const char* model : {"models/paper/octopus.obj", "models/paper/homer.obj", "models/cad/bracket.stl"}) {
    meshes.emplace_back(model, load_mesh(test::shared_path(model)).mesh);
  }
  for (const auto& [name, mesh] : meshes) {
    options.tolerance = PrintabilityTolerance::paper(bounding_box(mesh).longest_side());
    for (const double theta : {135.0, 160.0}) {
      SCOPED_TRACE(name + " " + std::to_string(theta));
      const OrientationResult fresh = find_build_direction(mesh, theta, options);
      OverhangScreen used(mesh, theta, options.tolerance);
      for (const Vec3& d : random_walk(Vec3::UnitX(), 0.3, 40, 11)) (void)used.violation_lower_bound(d);
      const OrientationResult after = find_build_direction(mesh, theta, options, used);
      EXPECT_EQ(after.printable, fresh.printable);
      EXPECT_EQ(after.build_direction, fresh.build_direction);
      EXPECT_EQ(after.candidates_tried, fresh.candidates_tried);
      EXPECT_EQ(after.full_checks, fresh.full_checks);
      (fresh.printable ? printable : unprintable) += 1;
    }
  }
  EXPECT_GT(printable, 0);
  EXPECT_GT(unprintable, 0);
}

TEST(OverhangScreen, RulesOutOverhangsAndPassesABoxOnAFace) {
  const Mesh b = test::box(2, 3, 4);
  OverhangScreen screen(b, 135, PrintabilityTolerance::strict());
  EXPECT_FALSE(screen.rules_out(screen.violation_lower_bound(Vec3::UnitZ())));
  // Tilted 30° about x, the lower side faces overhang 60° from vertical and are off the bed.
  const Vec3 tilted(0, std::sin(0.5236), std::cos(0.5236));
  EXPECT_TRUE(screen.rules_out(screen.violation_lower_bound(tilted)));
  EXPECT_GT(screen.full_violation_lower_bound(tilted), 0.0);
}

TEST(OverhangScreen, ScreensMostDirectionsOfAnOrganicModel) {
  const Mesh mesh = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  const int out = compare_with_check(mesh, 150, PrintabilityTolerance::strict(), 3, "octopus");
  EXPECT_GT(out, kDirectionsPerModel * 9 / 10);
}

}  // namespace
}  // namespace splitprint::core

// The overhang screen must never rule out a direction the full printability check passes, and its
// bound must stay below the check's weighted violation area; over real models and random directions.

#include "../../core/src/overhang_screen.hpp"
#include "paths.hpp"
#include "shapes.hpp"

#include <splitprint/core/printability.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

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

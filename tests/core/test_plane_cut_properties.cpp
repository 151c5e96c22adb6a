// Property sweep (SLOW): random planes through every real mesh in ../shared/models/{paper,cad,
// organic}. Every cut must give closed, oriented, non-degenerate parts of positive volume that add up
// to the input's volume, with a cap as large as the section; a cut may be refused only where the
// mesh intersects itself in the plane (some real meshes do).

#include "paths.hpp"
#include "test_plane_cut_checks.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cctype>
#include <functional>
#include <random>
#include <string>

namespace splitprint {
namespace {

using core::Plane;
using core::Vec3;

constexpr int kPlanesPerModel = 120;

std::vector<std::filesystem::path> sweep_models() {
  std::vector<std::filesystem::path> all;
  for (const char* folder : {"paper", "cad", "organic"}) {
    for (auto& p : test::shared_models(folder)) all.push_back(p);
  }
  return all;
}

// Whether two segments of the section polylines properly cross, by brute force in the plane.
bool section_crosses_itself(const core::Mesh& mesh, const Plane& plane) {
  const Vec3 u = plane.normal.unitOrthogonal();
  const Vec3 w = plane.normal.cross(u);
  std::vector<std::array<Eigen::Vector2d, 2>> segments;
  for (const auto& loop : core::section_loops(mesh, plane)) {
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const Vec3& a = loop[i];
      const Vec3& b = loop[(i + 1) % loop.size()];
      segments.push_back({Eigen::Vector2d(a.dot(u), a.dot(w)), Eigen::Vector2d(b.dot(u), b.dot(w))});
    }
  }
  auto side = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    const double v = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    return (v > 0) - (v < 0);
  };
  for (std::size_t i = 0; i < segments.size(); ++i) {
    for (std::size_t j = i + 1; j < segments.size(); ++j) {
      const auto& [a, b] = segments[i];
      const auto& [c, d] = segments[j];
      if (side(a, b, c) * side(a, b, d) < 0 && side(c, d, a) * side(c, d, b) < 0) return true;
    }
  }
  return false;
}

class PlaneCutSweep : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(PlaneCutSweep, RandomPlanesGiveClosedPartsThatConserveVolume) {
  const core::Mesh mesh = core::load_mesh(GetParam()).mesh;
  const double volume = core::signed_volume(mesh);
  ASSERT_GT(volume, 0.0);
  // Seeded by the file name, so each model's planes are the same on every run.
  std::mt19937_64 rng(std::hash<std::string>{}(GetParam().filename().string()));
  std::normal_distribution<double> gaussian;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int refused = 0;
  for (int i = 0; i < kPlanesPerModel; ++i) {
    const Vec3 normal = Vec3(gaussian(rng), gaussian(rng), gaussian(rng)).normalized();
    // A tenth of the planes pass exactly through a vertex, and a few through one aligned with the
    // axes, where models have flat faces and vertex rows; the rest anywhere across the model.
    Plane plane;
    if (i % 10 == 0) {
      const auto v = core::Mesh::VertexHandle(static_cast<int>(uniform(rng) * mesh.n_vertices()));
      const Vec3 axis = i % 20 == 0 ? Vec3::Unit(static_cast<int>(uniform(rng) * 3)) : normal;
      plane = Plane::through_point(axis, mesh.point(v));
    } else {
      double lo = 1e300;
      double hi = -1e300;
      for (auto v : mesh.vertices()) {
        const double d = normal.dot(mesh.point(v));
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      plane = Plane::from_normal_offset(normal, lo + uniform(rng) * (hi - lo));
    }
    SCOPED_TRACE(::testing::Message() << "plane " << i << ": n = " << plane.normal.transpose()
                                      << ", d = " << plane.offset);
    try {
      test::checked_cut(mesh, plane, 1e-6);
    } catch (const core::InvalidMesh& e) {
      // Allowed only where the mesh really intersects itself: its section polylines cross.
      EXPECT_TRUE(section_crosses_itself(mesh, plane)) << e.what();
      ++refused;
    }
    if (::testing::Test::HasFailure()) return;  // one failing plane says enough
  }
  RecordProperty("planes_refused_for_self_intersection", refused);
}

INSTANTIATE_TEST_SUITE_P(SharedModels, PlaneCutSweep, ::testing::ValuesIn(sweep_models()),
                         [](const auto& info) {
                           std::string name = info.param.parent_path().filename().string() + "_" +
                                              info.param.stem().string();
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace splitprint

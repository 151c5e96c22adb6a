// Property sweep (SLOW): random planes through every real mesh in ../shared/models/{paper,cad,
// organic}. Every cut must give closed, oriented, non-degenerate parts of positive volume that add up
// to the input's volume, with a cap as large as the section.

#include "paths.hpp"
#include "test_plane_cut_checks.hpp"

#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <cctype>
#include <exception>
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

class PlaneCutSweep : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(PlaneCutSweep, RandomPlanesGiveClosedPartsThatConserveVolume) {
  const core::Mesh mesh = core::load_mesh(GetParam()).mesh;
  const double volume = core::signed_volume(mesh);
  ASSERT_GT(volume, 0.0);
  // Seeded by the file name, so each model's planes are the same on every run.
  std::mt19937_64 rng(std::hash<std::string>{}(GetParam().filename().string()));
  std::normal_distribution<double> gaussian;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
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
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
    if (::testing::Test::HasFailure()) return;  // one failing plane says enough
  }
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

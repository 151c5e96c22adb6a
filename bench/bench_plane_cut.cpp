// Plane cut with capping on the largest shared models: the partition search's inner loop.
// Each model is scaled to 150 mm and cut by planes through its centroid-ish middle in several
// directions, and by one plane that misses it (the cost of copying the mesh into its components).
// Run: build-*/bench/bench_plane_cut [--benchmark_filter=...]; models are read from
// SPLITPRINT_SHARED_DIR/models (override with the environment variable of that name).

#include "bench_models.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <benchmark/benchmark.h>

#include <string>

namespace {

using splitprint::core::Mesh;
using splitprint::core::Plane;
using splitprint::core::Vec3;

const Mesh& model(const std::string& relative) { return splitprint::bench::shared_model(relative); }

// Planes through the bounding-box centre: 0 x, 1 y, 2 z, 3 oblique; 4 misses the model.
Plane bench_plane(const Mesh& mesh, int which) {
  const auto box = splitprint::core::bounding_box(mesh);
  const Vec3 centre = 0.5 * (box.min + box.max);
  static const Vec3 normals[] = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(0.48, -0.6, 0.64)};
  if (which == 4) return Plane::through_point(Vec3(0, 0, 1), box.max + Vec3(0, 0, 1));
  return Plane::through_point(normals[which], centre);
}

const char* const kPlaneNames[] = {"x", "y", "z", "oblique", "missing"};

void BM_PlaneCut(benchmark::State& state, const std::string& relative) {
  const Mesh& mesh = model(relative);
  const Plane plane = bench_plane(mesh, static_cast<int>(state.range(0)));
  std::size_t parts = 0;
  double cap_area = 0.0;
  for (auto _ : state) {
    try {
      auto cut = splitprint::core::plane_cut(mesh, plane);
      parts = cut.above.size() + cut.below.size();
      cap_area = cut.cap_area;
      benchmark::DoNotOptimize(cut);
    } catch (const splitprint::core::InvalidMesh& e) {
      state.SkipWithError(e.what());
      return;
    }
  }
  state.SetLabel(std::string(kPlaneNames[state.range(0)]) + ", " + std::to_string(mesh.n_faces()) +
                 " faces, " + std::to_string(parts) + " parts, cap " + std::to_string(static_cast<int>(cap_area)) +
                 " mm2");
}

void BM_SectionLoops(benchmark::State& state, const std::string& relative) {
  const Mesh& mesh = model(relative);
  const Plane plane = bench_plane(mesh, static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(splitprint::core::section_loops(mesh, plane));
  state.SetLabel(kPlaneNames[state.range(0)]);
}

// The largest shared models (no shared model has 70-90k faces; blade's 58k is the largest). The
// 34k-face bumpy_torus is left out: it intersects itself, so its centre cuts are refused.
const char* const kModels[] = {"train/blade.obj", "train/brain.obj", "train/pegaso.obj",
                               "paper/fertility.obj", "paper/hands.obj", "paper/tree.obj"};

const bool registered = [] {
  for (const char* m : kModels) {
    benchmark::RegisterBenchmark(("PlaneCut/" + std::string(m)).c_str(), BM_PlaneCut, std::string(m))
        ->DenseRange(0, 4)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("SectionLoops/train/blade.obj", BM_SectionLoops, std::string("train/blade.obj"))
      ->DenseRange(0, 3)
      ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace

BENCHMARK_MAIN();

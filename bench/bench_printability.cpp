// The printability check (the partition search's inner loop) on the largest shared models, each
// scaled to 150 mm, with the build direction +z; the build-direction search on two of them; and
// that search as the partition search asks it (the paper's tolerance, no ranking) of models that
// print from no direction at 135°, so that every candidate is screened.
// Run: bench_printability [--benchmark_filter=...]; results are in docs/BENCHMARKS.md.

#include "bench_models.hpp"

#include <splitprint/core/orientation.hpp>
#include <splitprint/core/printability.hpp>

#include <benchmark/benchmark.h>

#include <string>

namespace {

using namespace splitprint;

const core::Mesh& model(const std::string& relative) { return bench::shared_model(relative); }

void check_printable(benchmark::State& state, const std::string& relative, bool paper) {
  const core::Mesh& mesh = model(relative);
  const core::Plane bed = core::bed_plane(mesh, core::Vec3::UnitZ());
  const auto tolerance = paper ? core::PrintabilityTolerance::paper(150.0) : core::PrintabilityTolerance::strict();
  for (auto _ : state) {
    auto report = core::check_printable(mesh, bed, 150.0, tolerance);
    benchmark::DoNotOptimize(report);
  }
  state.counters["faces"] = static_cast<double>(mesh.n_faces());
  state.counters["faces/s"] =
      benchmark::Counter(static_cast<double>(mesh.n_faces()), benchmark::Counter::kIsIterationInvariantRate);
}

void find_build_direction(benchmark::State& state, const std::string& relative) {
  const core::Mesh& mesh = model(relative);
  int tried = 0;
  for (auto _ : state) {
    auto result = core::find_build_direction(mesh, 150.0);
    tried = result.candidates_tried;
    benchmark::DoNotOptimize(result);
  }
  state.counters["faces"] = static_cast<double>(mesh.n_faces());
  state.counters["directions"] = tried;
}

void find_no_build_direction(benchmark::State& state, const std::string& relative) {
  const core::Mesh& mesh = model(relative);
  core::OrientationOptions options;
  options.tolerance = core::PrintabilityTolerance::paper(150.0);
  options.rank_unprintable = false;
  int tried = 0;
  for (auto _ : state) {
    auto result = core::find_build_direction(mesh, 135.0, options);
    if (result.printable) state.SkipWithError("the model prints: not the case measured");
    tried = result.candidates_tried;
    benchmark::DoNotOptimize(result);
  }
  state.counters["faces"] = static_cast<double>(mesh.n_faces());
  state.counters["directions"] = tried;
}

const char* const kModels[] = {"train/blade.obj",       "train/brain.obj",    "train/bumpy_torus.obj",
                               "train/pegaso.obj",      "paper/fertility.obj", "paper/hands.obj",
                               "paper/homer.obj"};

void register_benchmarks() {
  for (const char* m : kModels) {
    benchmark::RegisterBenchmark(("check_printable/strict/" + std::string(m)).c_str(), check_printable, m, false)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("check_printable/paper/" + std::string(m)).c_str(), check_printable, m, true)
        ->Unit(benchmark::kMillisecond);
  }
  for (const char* m : {"paper/homer.obj", "paper/fertility.obj"}) {
    benchmark::RegisterBenchmark(("find_build_direction/" + std::string(m)).c_str(), find_build_direction, m)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  for (const char* m : {"paper/octopus.obj", "paper/sculpture.obj", "paper/fertility.obj"}) {
    benchmark::RegisterBenchmark(("find_build_direction/none/" + std::string(m)).c_str(), find_no_build_direction, m)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

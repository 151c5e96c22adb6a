// The voxel procedures of the partitioner (§4.2, §4.3) on the paper's shared models scaled to 150 mm:
// voxelisation at 100 voxels along the longest side, tip detection (voxelisation included), one tip
// extraction (Algorithm 2: 30 cap samples + 5×5 refinements) and T-junction detection (voxelisation
// included). The paper reports 3-7 s for its voxelisation and tip detection per model.
// Run: build-*/bench/bench_partition_procedures [--benchmark_filter=...]; models are read from
// SPLITPRINT_SHARED_DIR/models (override with the environment variable of that name).

#include "bench_models.hpp"
#include "partition/procedures.hpp"
#include "partition/voxel_grid.hpp"

#include <splitprint/core/mesh.hpp>

#include <benchmark/benchmark.h>

#include <string>

namespace {

using splitprint::core::Mesh;
namespace partition = splitprint::core::partition;

const Mesh& model(const std::string& relative) { return splitprint::bench::shared_model(relative); }

partition::ProcedureContext context() {
  partition::ProcedureContext ctx;
  ctx.theta_crit_deg = 150.0;
  ctx.model_size = splitprint::bench::kModelSize;
  return ctx;
}

void label(benchmark::State& state, const Mesh& mesh) {
  state.SetLabel(std::to_string(mesh.n_faces()) + " faces");
}

void BM_Voxelise(benchmark::State& state, const std::string& relative) {
  const Mesh& mesh = model(relative);
  std::size_t inside = 0;
  for (auto _ : state) {
    const partition::VoxelGrid grid = partition::voxelise(mesh, 100);
    inside = grid.inside_count();
    benchmark::DoNotOptimize(inside);
  }
  label(state, mesh);
  state.counters["inside_voxels"] = static_cast<double>(inside);
}

void BM_DetectTips(benchmark::State& state, const std::string& relative) {
  const Mesh& mesh = model(relative);
  std::size_t tips = 0;
  for (auto _ : state) {
    tips = partition::detect_tips(mesh, context()).size();
    benchmark::DoNotOptimize(tips);
  }
  label(state, mesh);
  state.counters["tips"] = static_cast<double>(tips);
}

void BM_ExtractTip(benchmark::State& state, const std::string& relative) {
  const Mesh& mesh = model(relative);
  const auto tips = partition::detect_tips(mesh, context());
  if (tips.empty()) {
    state.SkipWithError("no tip detected");
    return;
  }
  partition::Rng rng(1);
  for (auto _ : state) {
    auto proposal = partition::extract_tip(mesh, tips.front(), context(), rng);
    benchmark::DoNotOptimize(proposal);
  }
  label(state, mesh);
}

void BM_DetectTJunctions(benchmark::State& state, const std::string& relative) {
  const Mesh& mesh = model(relative);
  std::size_t junctions = 0;
  for (auto _ : state) {
    junctions = partition::detect_t_junctions(mesh, context()).size();
    benchmark::DoNotOptimize(junctions);
  }
  label(state, mesh);
  state.counters["junctions"] = static_cast<double>(junctions);
}

void register_all() {
  for (const char* name : {"fertility", "hands", "helix", "homer", "horse", "knot", "octopus", "sculpture", "tree"}) {
    const std::string relative = std::string("paper/") + name + ".obj";
    benchmark::RegisterBenchmark(("voxelise/" + std::string(name)).c_str(), BM_Voxelise, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("detect_tips/" + std::string(name)).c_str(), BM_DetectTips, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("extract_tip/" + std::string(name)).c_str(), BM_ExtractTip, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("detect_t_junctions/" + std::string(name)).c_str(), BM_DetectTJunctions, relative)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

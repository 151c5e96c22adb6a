// The procedures of the partitioner (§4.1-§4.3) on the paper's shared models scaled to 150 mm:
// voxelisation at 100 voxels along the longest side, the flat face graph the growths run on, tip
// detection (voxelisation included), one tip extraction (Algorithm 2: 30 cap samples + 5×5
// refinements), T-junction detection (voxelisation included), and, on the piece above a cut, the
// usable bases and one base extraction (Algorithm 1 with the union of its sub-parts) from the
// cut's cap, the bases the search meets most on curved models. The paper reports 3-7 s for its
// voxelisation and tip detection per model. Also tip detection with the pool's worker helping (as
// while one search thread is left alone), and the cost of handing a step to that worker.
// Run: build-*/bench/bench_partition_procedures [--benchmark_filter=...]; models are read from
// SPLITPRINT_SHARED_DIR/models (override with the environment variable of that name).

#include "bench_models.hpp"
#include "partition/procedures.hpp"
#include "partition/task_pool.hpp"
#include "partition/voxel_grid.hpp"

#include <splitprint/core/mesh.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <optional>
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

// The flat arrays a piece's region growths run on, built once per piece by the search.
void BM_FaceGraph(benchmark::State& state, const std::string& relative) {
  const Mesh& mesh = model(relative);
  for (auto _ : state) {
    const partition::FaceGraph graph(mesh);
    benchmark::DoNotOptimize(graph.faces_of_vertex.data());
  }
  label(state, mesh);
}

// `helpers`: with a pool of that many workers and no search thread at work, as when one search
// thread is left alone and the pool's worker takes part of its voxelisation and template sums.
void BM_DetectTips(benchmark::State& state, const std::string& relative, int helpers) {
  const Mesh& mesh = model(relative);
  std::optional<partition::TaskPool> pool;
  partition::ProcedureContext ctx = context();
  if (helpers > 0) ctx.pool = &pool.emplace(helpers + 1);
  std::size_t tips = 0;
  for (auto _ : state) {
    tips = partition::detect_tips(mesh, ctx).size();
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

// The largest piece above a horizontal cut at 40 % of the model's height: a piece as the search
// makes them (its vertices in the cut's order, a cap among its faces). Empty if nothing is above.
std::optional<Mesh> piece_above_cut(const Mesh& mesh) {
  const auto box = splitprint::core::bounding_box(mesh);
  const double height = box.min.z() + 0.4 * box.extent().z();
  auto cut = splitprint::core::plane_cut(mesh, splitprint::core::Plane{splitprint::core::Vec3::UnitZ(), height});
  if (cut.above.empty()) return std::nullopt;
  return *std::max_element(cut.above.begin(), cut.above.end(), [](const Mesh& a, const Mesh& b) {
    return a.n_faces() < b.n_faces();
  });
}

// Every planar region of a cut piece judged as a possible bed (§4.1's candidate bases): the search
// asks this of every piece it cuts.
void BM_UsableBases(benchmark::State& state, const std::string& relative) {
  const std::optional<Mesh> piece = piece_above_cut(model(relative));
  if (!piece) {
    state.SkipWithError("the cut left nothing above");
    return;
  }
  std::size_t bases = 0;
  for (auto _ : state) {
    bases = partition::usable_bases(*piece, context()).size();
    benchmark::DoNotOptimize(bases);
  }
  label(state, *piece);
  state.counters["bases"] = static_cast<double>(bases);
}

// The piece above the cut and its largest usable base (the cut's cap).
void BM_ExtractBase(benchmark::State& state, const std::string& relative) {
  const std::optional<Mesh> cut_piece = piece_above_cut(model(relative));
  if (!cut_piece) {
    state.SkipWithError("the cut left nothing above");
    return;
  }
  const Mesh& piece = *cut_piece;
  const auto bases = partition::usable_bases(piece, context());
  if (bases.empty()) {
    state.SkipWithError("no usable base");
    return;
  }
  const auto& base = *std::max_element(bases.begin(), bases.end(), [](const auto& a, const auto& b) { return a.area < b.area; });
  std::size_t union_planes = 0;
  for (auto _ : state) {
    const auto proposal = partition::extract_base(piece, base, context());
    union_planes = proposal ? proposal->union_with.size() : 0;
    benchmark::DoNotOptimize(union_planes);
  }
  label(state, piece);
  state.counters["union_planes"] = static_cast<double>(union_planes);
}

// One step split in two on the pool while a core is free, each half 50 µs of work, after `idle_us`
// of the caller's own work: the real time above 50 µs is what handing over and waiting cost.
void BM_PoolStep(benchmark::State& state) {
  const auto idle = std::chrono::microseconds(state.range(0));
  partition::TaskPool pool(2);
  const partition::TaskPool::Searching one(&pool);
  auto busy = [](std::chrono::microseconds span) {
    const auto until = std::chrono::steady_clock::now() + span;
    while (std::chrono::steady_clock::now() < until) {
    }
  };
  for (auto _ : state) {
    state.PauseTiming();
    busy(idle);
    state.ResumeTiming();
    pool.for_each_index(2, [&](std::size_t) { busy(std::chrono::microseconds(50)); });
  }
}

void register_all() {
  benchmark::RegisterBenchmark("pool_step/idle_us", BM_PoolStep)
      ->Arg(100)
      ->Arg(3000)
      ->Unit(benchmark::kMicrosecond)
      ->UseRealTime();
  for (const char* name : {"fertility", "hands", "helix", "homer", "horse", "knot", "octopus", "sculpture", "tree"}) {
    const std::string relative = std::string("paper/") + name + ".obj";
    benchmark::RegisterBenchmark(("voxelise/" + std::string(name)).c_str(), BM_Voxelise, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("face_graph/" + std::string(name)).c_str(), BM_FaceGraph, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("detect_tips/" + std::string(name)).c_str(), BM_DetectTips, relative, 0)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("detect_tips_one_helper/" + std::string(name)).c_str(), BM_DetectTips, relative, 1)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("extract_tip/" + std::string(name)).c_str(), BM_ExtractTip, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("detect_t_junctions/" + std::string(name)).c_str(), BM_DetectTJunctions, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("usable_bases/" + std::string(name)).c_str(), BM_UsableBases, relative)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("extract_base/" + std::string(name)).c_str(), BM_ExtractBase, relative)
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

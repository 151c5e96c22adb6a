#pragma once
// The shared models the benchmarks run on, loaded once and scaled to the benchmark protocol's size.

#include <splitprint/core/mesh.hpp>

#include <string>

namespace splitprint::bench {

// Longest side the models are scaled to, as in docs/RESULTS.md.
constexpr double kModelSize = 150.0;

// ../shared/models/<relative> (SPLITPRINT_SHARED_DIR in the environment overrides ../shared),
// scaled to kModelSize; cached for the process.
const core::Mesh& shared_model(const std::string& relative);

}  // namespace splitprint::bench

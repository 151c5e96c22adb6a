#pragma once
// Support-free partitioning by planar cuts (Karasik, Fattal & Werman 2019, §4): a randomised
// recursive search over base extraction, tip extraction, T-junction splitting and random planes,
// then merging and plane retraction (§4.5). Every part fits the build volume and is printable at
// θcrit from its own build direction.

#include <splitprint/core/first_layer.hpp>
#include <splitprint/core/mesh.hpp>
#include <splitprint/core/printability.hpp>
#include <splitprint/core/progress.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace splitprint::core {

// The search's probabilities (the paper's Table 1): which procedure to try (P_rand is the rest),
// and the chance p_call·q^depth of trying another one at the same recursion level.
struct SearchParameters {
  double p_call = 0.965;
  double q = 0.72;
  double p_tip = 0.6;
  double p_base = 0.3;
  double p_t_junction = 0.1;
  int max_depth = 15;
};

// Table 1's row for θcrit (≤ 142.5° uses the 135° rows, above the 150° ones) and the cut budget
// (the nearest of 1k, 3k, 5k).
SearchParameters table1_parameters(double theta_crit_deg, int cut_budget);

struct BuildVolume {
  double x = 250.0, y = 210.0, z = 210.0;  // mm; the xy footprint may turn about z
};

// Whether strict partitions must be free of ridges (printability.hpp): sharp keels lying nearly
// flat, which the paper's conditions (faces and vertices) do not see and which print as strands in
// the air. Some models have such keels wherever they are cut (a V-groove along a flat bottom).
enum class RidgeRule {
  prefer,   // judge ridges; when no partition is found, search again judging faces and vertices only
  require,  // judge ridges; no partition without them
  ignore,   // faces and vertices only, as the paper's strict conditions
};

struct PartitionOptions {
  double theta_crit_deg = 150.0;
  int cut_budget = 0;  // 0: 3000 at θcrit ≤ 142.5°, else 1000 (the paper's Table 2 protocol)
  std::uint64_t seed = 1;
  int threads = 0;     // 0: every hardware thread
  bool paper_tolerance = false;  // PrintabilityTolerance::paper(longest side) instead of strict
  RidgeRule ridges = RidgeRule::prefer;  // strict only: the paper's rule never judges ridges
  BuildVolume bed;
  bool post_process = true;      // §4.5 merge and retraction
  // Algorithm 3's search ends where it backtracks out of depth 0 (or at the budget), as the paper's:
  // one search per thread, then the pieces' own searches with the cuts left. True: each thread
  // restarts it until the cut budget is spent, and what the pieces leave goes to the whole model
  // again (slower; over docs/RESULTS.md's runs no fewer parts).
  bool restart_until_budget = false;
  // §4.1's union of the rotations' sub-parts; off, base extraction keeps the largest one's plane.
  bool unite_sub_parts = true;
  // When active, post-processing stands or cuts each part so it has a first layer (first_layer.hpp):
  // a part left on a tip too thin is cut across its build direction, and the tip printed upside down.
  FirstLayerRule first_layer;
  ProgressCallback progress;     // fraction of the cut budget used; "best N parts" in the stage
};

struct PartitionPart {
  Mesh mesh;                      // in its print pose: build direction +z, resting on z = 0
  Eigen::Matrix4d to_print;       // rigid map from input coordinates to the print pose
  Vec3 build_direction;           // in input coordinates
  double volume = 0.0;
  double base_area = 0.0;         // area of the faces on the bed
  double overhang_area = 0.0;     // area of faces beyond θcrit (non-zero only with paper tolerance)
  double weighted_violation_area = 0.0;
  int unsupported_ridges = 0;     // ridges the strict check finds (non-zero only when ridges were not judged)
  // Whether the part has a first layer under PartitionOptions::first_layer (always, when that rule
  // is off). A sliver thinner than the rule all over has none whichever way it stands.
  bool first_layer = true;
};

// One stage of the search (the whole model, its pieces alone, groups of its parts alone, the whole
// model again) as it ended: the best partition's parts so far (0: none yet), the cuts made and the
// seconds from the start, both cumulative.
struct SearchStage {
  std::string name;
  int parts = 0;
  int cuts = 0;
  double seconds = 0.0;
};

struct PartitionResult {
  std::vector<PartitionPart> parts;  // empty when no support-free partition was found
  int cuts = 0;                      // plane cuts the search performed (both searches under RidgeRule::prefer)
  // The parts as the search left them, before §4.5's merges; after a group of parts was searched
  // again (which merges the rest to count them), as that left them.
  int parts_before_post_processing = 0;
  double seconds = 0.0;
  // When the search found the partition it kept (before post-processing), in seconds from the start;
  // the rest of the budget found nothing better.
  double best_found_seconds = 0.0;
  int threads = 1;
  bool ridges_judged = false;        // false under the paper's rule, RidgeRule::ignore, or prefer's second search
  int ridge_fallback_cuts = 0;       // of `cuts`, those of prefer's second search (faces and vertices only)
  std::vector<SearchStage> stages;   // in the order they ran
  bool found() const { return !parts.empty(); }
};

// What a search that found nothing tried, for its error message: "no support-free partition of
// MODEL at theta 135 found within 3000 cuts", naming both searches when RidgeRule::prefer ran two.
std::string no_partition_message(const std::string& model, double theta_crit_deg, const PartitionResult& result);

// The input must be a closed, oriented 2-manifold (one or more components). Deterministic for a
// given seed and thread count. Throws Cancelled when the progress callback asks to stop.
PartitionResult partition_mesh(const Mesh& mesh, const PartitionOptions& options);

// The rigid transform taking `mesh` with build direction d to its print pose (d → +z, lowest point
// on z = 0, footprint's corner at the origin). Where the footprint does not fit the bed as it
// comes, it is turned about z: by 90° when that fits, else by the turn that fits with the most room
// to spare (across the diagonal, say), if any does.
Eigen::Matrix4d print_pose(const Mesh& mesh, const Vec3& build_direction, const BuildVolume& bed);

// For each face of `input` (in the coordinates partition_mesh was given), the index of the part that
// contains a point just inside the face's centroid, or -1 where none does: for a coloured preview.
std::vector<int> part_of_each_face(const Mesh& input, const std::vector<PartitionPart>& parts);

// Whether the mesh in its print pose fits the build volume.
bool fits_build_volume(const Mesh& posed, const BuildVolume& bed);

}  // namespace splitprint::core

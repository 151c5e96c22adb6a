// Can one plane cut a model into two printable parts? Random planes through the model, then a
// hill climb from the planes that leave one of two pieces printable, lowering the other piece's
// least weighted violation area (docs/RESULTS.md: hands at 150°, where the paper has 2 parts).
// For each plane that leaves every piece printable, it also says whether each side's pieces
// print standing on the cut together (one shared base, as the authors' implementation prints
// merged parts): such a plane makes two parts by that count.
//
//   single_cut_search MODEL THETA PLANES CLIMBS SEED [paper|strict]
//
// MODEL is relative to ../shared/models (e.g. paper/hands.obj), scaled to 150 mm like RESULTS.md.

#include "bench_models.hpp"

#include <splitprint/core/orientation.hpp>
#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/printability.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

namespace {

using splitprint::core::CutResult;
using splitprint::core::Mesh;
using splitprint::core::OrientationOptions;
using splitprint::core::Plane;
using splitprint::core::Vec3;

constexpr int kClimbSteps = 150;
constexpr int kStepsPerHalving = 50;
constexpr double kNormalStep = 0.1;   // Gaussian step of the normal's components
constexpr double kOffsetStep = 3.0;   // mm
constexpr double kTooManyPieces = 1e6;  // added to the violation of a plane making more than two

struct Judged {
  int pieces = 0;
  int printable = 0;
  double violation = std::numeric_limits<double>::infinity();  // sum over unprintable pieces
  int pieces_above = 0;
  bool above_on_cut = true;  // every piece above prints standing on the cut (build direction +normal)
  bool below_on_cut = true;  // likewise below (build direction -normal)
};

Judged judge(const Mesh& model, const Plane& plane, double theta, const OrientationOptions& options) {
  Judged j;
  CutResult cut;
  try {
    cut = splitprint::core::plane_cut(model, plane);
  } catch (const std::exception&) {
    return j;  // a section the cut refuses (self-intersecting): not a candidate
  }
  j.violation = 0.0;
  j.pieces_above = static_cast<int>(cut.above.size());
  for (const auto* side : {&cut.above, &cut.below}) {
    for (const Mesh& piece : *side) {
      ++j.pieces;
      const auto found = splitprint::core::find_build_direction(piece, theta, options);
      if (found.printable) {
        ++j.printable;
      } else {
        j.violation += found.report.weighted_violation_area;
      }
    }
  }
  if (j.pieces > 2) j.violation += kTooManyPieces;
  if (j.printable == j.pieces) {  // only then does sharing a base matter (and the climb never asks)
    const Plane under_above = plane, under_below{-plane.normal, -plane.offset};
    auto on = [&](const Mesh& piece, const Plane& bed) {
      return splitprint::core::check_printable(piece, bed, theta, options.tolerance).printable;
    };
    for (const Mesh& piece : cut.above) j.above_on_cut = j.above_on_cut && on(piece, under_above);
    for (const Mesh& piece : cut.below) j.below_on_cut = j.below_on_cut && on(piece, under_below);
  }
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: %s MODEL THETA PLANES CLIMBS SEED [paper|strict]\n", argv[0]);
    return 2;
  }
  const Mesh& model = splitprint::bench::shared_model(argv[1]);
  const double theta = std::atof(argv[2]);
  const int planes = std::atoi(argv[3]);
  const int climbs = std::atoi(argv[4]);
  std::mt19937_64 rng(std::strtoull(argv[5], nullptr, 10));
  const bool paper = argc < 7 || std::string(argv[6]) == "paper";

  OrientationOptions options;
  const double size = splitprint::core::bounding_box(model).longest_side();
  options.tolerance = paper ? splitprint::core::PrintabilityTolerance::paper(size)
                            : splitprint::core::PrintabilityTolerance::strict();
  options.tolerance.length_scale = splitprint::core::bounding_box(model).diagonal();
  options.rank_unprintable = true;  // the least violating direction of an unprintable piece

  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> uniform(0.05, 0.95);
  int all_printable = 0, fewest = 0, one_of_two = 0, two_shared_bases = 0;
  std::printf("| start plane | pieces | violation before | violation after %d steps |\n|---|---|---|---|\n", kClimbSteps);
  for (int i = 0; i < planes; ++i) {
    Vec3 normal = Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (auto v : model.vertices()) {
      lo = std::min(lo, normal.dot(model.point(v)));
      hi = std::max(hi, normal.dot(model.point(v)));
    }
    double offset = lo + uniform(rng) * (hi - lo);
    const Judged j = judge(model, Plane::from_normal_offset(normal, offset), theta, options);
    if (j.pieces >= 2 && j.printable == j.pieces) {
      ++all_printable;
      fewest = fewest == 0 ? j.pieces : std::min(fewest, j.pieces);
      if (j.above_on_cut && j.below_on_cut) ++two_shared_bases;
      std::fprintf(stderr, "plane %d: every piece prints; %d above (%s on the cut), %d below (%s on the cut)\n", i,
                   j.pieces_above, j.above_on_cut ? "all" : "not all", j.pieces - j.pieces_above,
                   j.below_on_cut ? "all" : "not all");
    }
    if (j.pieces != 2 || j.printable != 1) continue;
    ++one_of_two;
    if (one_of_two > climbs) continue;
    double violation = j.violation;
    const double before = violation;
    double normal_step = kNormalStep, offset_step = kOffsetStep;
    for (int k = 0; k < kClimbSteps && violation > 0.0; ++k) {
      const Vec3 n = (normal + normal_step * Vec3(gauss(rng), gauss(rng), gauss(rng))).normalized();
      const double o = offset + offset_step * gauss(rng);
      const Judged step = judge(model, Plane::from_normal_offset(n, o), theta, options);
      if (step.violation < violation) {
        violation = step.violation;
        normal = n;
        offset = o;
      }
      if (k % kStepsPerHalving == kStepsPerHalving - 1) {
        normal_step /= 2.0;
        offset_step /= 2.0;
      }
    }
    std::printf("| %d | 2 | %.1f mm² | %.1f mm² |\n", i, before, violation);
  }
  std::printf("\n%d planes: %d leave every piece printable (fewest pieces %d), %d leave one of two pieces printable\n",
              planes, all_printable, fewest, one_of_two);
  std::printf("%d of those print each side's pieces together on the cut: two parts by the authors' count\n",
              two_shared_bases);
  const double allowed = options.tolerance.allowed_weighted_area;
  std::printf("a piece prints while its weighted violation area is below %.1f mm²\n", allowed);
  return 0;
}

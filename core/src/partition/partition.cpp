// The public partitioner: Table 1 parameters, parallel independent searches, post-processing and
// the print pose of every part.

#include "partition/bed_fit.hpp"
#include "resting_regions.hpp"
#include "search.hpp"
#include "task_pool.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/plane_cut.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <future>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

namespace splitprint::core {

BoundingBox partition::rotated_bounds(const Mesh& mesh, const Eigen::Matrix3d& rotation) {
  BoundingBox box{Vec3::Constant(std::numeric_limits<double>::infinity()), Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (auto v : mesh.vertices()) {
    const Vec3 p = rotation * mesh.point(v);
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

namespace {

constexpr double kRetractionMm = 2.0;
// The share of the cut budget kept for searching pieces of the best partition again, alone
// (search_pieces_again). At 135° (fertility, helix, octopus, sculpture; 11 runs, seeds 1-3) 0.3 and
// 0.5 found the same parts on 10; octopus seed 3 made 10 parts at 0.3 and 9 at 0.5.
constexpr double kPieceSearchShare = 0.3;
// How much deeper than d_max a last resort searches (partition_mesh).
constexpr int kDeeperSearchFactor = 2;
// Fewer cuts than this left over after the pieces' searches are not worth another whole search.
constexpr int kLeftoverCuts = 50;
// The search judges pieces this much stricter than θcrit: its rotations put limiting faces exactly
// at its angle, and a part written as float32 STL must still pass at θcrit itself.
constexpr double kAngleMarginDeg = 0.01;
// Likewise a vertex's faces hold material above it, in the search, unless their area-weighted
// normal points up by this fraction of their area (PrintabilityTolerance::down_slack): well above
// float32's rounding of a wall's normal, and 6e-5° from horizontal.
constexpr double kDownMargin = 1e-6;

// Turns tried, and their step, when a part's float32 coordinates fail at θcrit (partition_mesh).
constexpr int kRoundingTurns = 24;
constexpr double kRoundingTurnDeg = 7.0;

// x rounded to float32. Through a volatile: GCC 12 at -O3 with -frounding-math (which CGAL needs)
// vectorises a double → float → double round trip into a plain copy of x and y.
double rounded_to_float(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

// The mesh in the pose, its coordinates rounded to float32 as binary STL stores them.
Mesh posed_as_written(const Mesh& mesh, const Eigen::Matrix4d& pose) {
  Mesh posed = mesh;
  transform(posed, pose.topLeftCorner<3, 3>(), pose.topRightCorner<3, 1>());
  for (auto v : posed.vertices()) {
    const Vec3& p = posed.point(v);
    posed.set_point(v, Vec3(rounded_to_float(p.x()), rounded_to_float(p.y()), rounded_to_float(p.z())));
  }
  return posed;
}

// The rigid pose that turns the mesh by `rotation` and moves its lowest corner to the origin.
Eigen::Matrix4d pose_from_origin(const Mesh& mesh, const Eigen::Matrix3d& rotation) {
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  pose.topLeftCorner<3, 3>() = rotation;
  pose.topRightCorner<3, 1>() = -partition::rotated_bounds(mesh, rotation).min;
  return pose;
}

// The pose followed by a turn of `degrees` about +z, its lowest corner moved back to the origin.
Eigen::Matrix4d turned_about_z(const Mesh& mesh, const Eigen::Matrix4d& pose, double degrees) {
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, Vec3::UnitZ()).toRotationMatrix();
  return pose_from_origin(mesh, turn * pose.topLeftCorner<3, 3>());
}

// The input's connected components: a plane below the whole mesh leaves every component above it.
std::vector<Mesh> components(const Mesh& mesh) {
  const BoundingBox box = bounding_box(mesh);
  const Plane below{Vec3::UnitZ(), box.min.z() - 1.0 - box.diagonal()};
  CutResult result = plane_cut(mesh, below);
  return std::move(result.above);
}

// Point-in-solid by the parity of crossings of the ray going up (+z) from the point, with the
// triangles bucketed by their xy bounding boxes.
class InsideTest {
 public:
  explicit InsideTest(const Mesh& mesh) {
    for (auto f : mesh.faces()) triangles_.push_back(partition::triangle_corners(mesh, f));
    const BoundingBox box = bounding_box(mesh);
    lo_ = box.min;
    hi_ = box.max;
    cells_ = std::max(1, static_cast<int>(std::sqrt(triangles_.size() / 8.0)));
    buckets_.resize(static_cast<std::size_t>(cells_) * cells_);
    for (std::size_t t = 0; t < triangles_.size(); ++t) {
      const auto& [a, b, c] = triangles_[t];
      const auto [i0, j0] = cell(a.cwiseMin(b).cwiseMin(c));
      const auto [i1, j1] = cell(a.cwiseMax(b).cwiseMax(c));
      for (int i = i0; i <= i1; ++i) {
        for (int j = j0; j <= j1; ++j) buckets_[static_cast<std::size_t>(i) * cells_ + j].push_back(t);
      }
    }
  }

  bool contains(const Vec3& p) const {
    if ((p.array() < lo_.array()).any() || (p.array() > hi_.array()).any()) return false;
    const auto [i, j] = cell(p);
    int crossings = 0;
    for (std::size_t t : buckets_[static_cast<std::size_t>(i) * cells_ + j]) {
      const auto& [a, b, c] = triangles_[t];
      const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
      if (det == 0.0) continue;
      const double w1 = ((b.x() - p.x()) * (c.y() - p.y()) - (c.x() - p.x()) * (b.y() - p.y())) / det;
      const double w2 = ((c.x() - p.x()) * (a.y() - p.y()) - (a.x() - p.x()) * (c.y() - p.y())) / det;
      const double w3 = 1.0 - w1 - w2;
      if (w1 > 0.0 && w2 > 0.0 && w3 > 0.0 && w1 * a.z() + w2 * b.z() + w3 * c.z() > p.z()) ++crossings;
    }
    return crossings % 2 == 1;
  }

 private:
  std::pair<int, int> cell(const Vec3& p) const {
    const Vec3 span = (hi_ - lo_).cwiseMax(Vec3::Constant(1e-12));
    auto index = [&](double x, double l, double s) {
      return std::clamp(static_cast<int>((x - l) / s * cells_), 0, cells_ - 1);
    };
    return {index(p.x(), lo_.x(), span.x()), index(p.y(), lo_.y(), span.y())};
  }

  std::vector<std::array<Vec3, 3>> triangles_;
  Vec3 lo_, hi_;
  int cells_ = 1;
  std::vector<std::vector<std::size_t>> buckets_;
};

}  // namespace

std::vector<int> part_of_each_face(const Mesh& input, const std::vector<PartitionPart>& parts) {
  std::vector<InsideTest> tests;
  tests.reserve(parts.size());
  for (const auto& part : parts) tests.emplace_back(part.mesh);
  const double inset = 1e-4 * std::max(bounding_box(input).longest_side(), 1e-9);
  std::vector<int> label(input.n_faces(), -1);
  for (auto f : input.faces()) {
    Vec3 centroid = Vec3::Zero();
    for (auto v : input.fv_range(f)) centroid += input.point(v);
    const Vec3 inside = centroid / 3.0 - inset * face_unit_normal(input, f);
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Vec3 posed = parts[i].to_print.topLeftCorner<3, 3>() * inside + parts[i].to_print.topRightCorner<3, 1>();
      if (tests[i].contains(posed)) {
        label[f.idx()] = static_cast<int>(i);
        break;
      }
    }
  }
  return label;
}

SearchParameters table1_parameters(double theta_crit_deg, int cut_budget) {
  // Rows: P_call, q, P_tip, P_base, P_T.
  struct Row {
    double p_call, q, p_tip, p_base, p_t;
  };
  static constexpr Row k135[] = {{0.995, 0.68, 0.5, 0.3, 0.1}, {0.985, 0.76, 0.5, 0.2, 0.2}, {0.995, 0.8, 0.6, 0.3, 0.1}};
  static constexpr Row k150[] = {{0.965, 0.72, 0.6, 0.3, 0.1}, {0.99, 0.68, 0.7, 0.2, 0.1}, {0.995, 0.8, 0.6, 0.3, 0.1}};
  const Row* rows = theta_crit_deg <= 142.5 ? k135 : k150;
  const int column = cut_budget < 2000 ? 0 : cut_budget < 4000 ? 1 : 2;
  const Row& r = rows[column];
  SearchParameters p;
  p.p_call = r.p_call;
  p.q = r.q;
  p.p_tip = r.p_tip;
  p.p_base = r.p_base;
  p.p_t_junction = r.p_t;
  return p;
}

Eigen::Matrix4d print_pose(const Mesh& mesh, const Vec3& build_direction, const BuildVolume& bed) {
  // Normalised: for a direction a hair off straight down (1e-11), FromTwoVectors' quaternion is off
  // unit length by 1e-6, and its matrix then no rotation (iron1 on a 40 × 30 × 50 bed).
  const Eigen::Matrix3d up =
      Eigen::Quaterniond::FromTwoVectors(build_direction.normalized(), Vec3::UnitZ()).normalized().toRotationMatrix();
  const Vec3 extent = partition::rotated_bounds(mesh, up).extent();
  // Turn the footprint a quarter when its long side fits only along the bed's other axis, and else
  // as far as makes it fit, if any turn does (across the diagonal, say), where its height fits.
  // The quarter turn comes first although turn_to_fit would find a fitting turn too: it keeps the
  // poses, and so the searches, that came before turns of any angle.
  std::optional<double> turn;
  if (extent.x() > bed.x || extent.y() > bed.y) {
    if (extent.y() <= bed.x && extent.x() <= bed.y) {
      turn = std::numbers::pi / 2.0;
    } else if (extent.z() <= bed.z) {
      turn = partition::turn_to_fit(mesh, up, bed);
    }
  }
  if (!turn) return pose_from_origin(mesh, up);
  return pose_from_origin(mesh, Eigen::AngleAxisd(*turn, Vec3::UnitZ()).toRotationMatrix() * up);
}

bool fits_build_volume(const Mesh& posed, const BuildVolume& bed) {
  const Vec3 e = bounding_box(posed).extent();
  const double slack = 1e-6 * std::max(e.maxCoeff(), 1.0);
  return e.x() <= bed.x + slack && e.y() <= bed.y + slack && e.z() <= bed.z + slack;
}

namespace {

// The input's components, judged: the roots of the cut tree.
std::vector<partition::NodePtr> judged_components(const Mesh& mesh, const PartitionOptions& options,
                                                  const partition::SearchSettings& settings) {
  if (options.progress && !options.progress(0.0, "judging the input")) throw Cancelled();
  std::vector<partition::NodePtr> roots;
  for (const Mesh& component : components(mesh)) {
    roots.push_back(partition::make_node(component, std::nullopt, settings));
  }
  return roots;
}

}  // namespace

std::string no_partition_message(const std::string& model, double theta_crit_deg, const PartitionResult& result) {
  std::ostringstream message;
  message << "no support-free partition of " << model << " at theta " << theta_crit_deg << " found within "
          << result.cuts << " cuts";
  if (result.ridge_fallback_cuts > 0) {
    message << " (" << result.cuts - result.ridge_fallback_cuts << " judging ridges, then "
            << result.ridge_fallback_cuts << " judging faces and vertices only)";
  }
  return message.str();
}

PartitionResult partition_mesh(const Mesh& mesh, const PartitionOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const double theta = options.theta_crit_deg;
  const int budget = options.cut_budget > 0 ? options.cut_budget : (theta <= 142.5 ? 3000 : 1000);
  const double size = bounding_box(mesh).longest_side();

  partition::SearchSettings base_settings;
  base_settings.ctx.theta_crit_deg = theta - kAngleMarginDeg;
  base_settings.ctx.model_size = size;
  base_settings.ctx.unite_sub_parts = options.unite_sub_parts;
  base_settings.ctx.tolerance =
      options.paper_tolerance ? PrintabilityTolerance::paper(size) : PrintabilityTolerance::strict();
  if (options.ridges == RidgeRule::ignore) base_settings.ctx.tolerance.check_ridges = false;
  // Parts are judged with the whole model's numerical tolerances, as verify-partition judges them.
  base_settings.ctx.tolerance.length_scale = bounding_box(mesh).diagonal();
  // A written coordinate is at most the diagonal, so rounding it to float32 moves it by at most
  // ε·diagonal, and a height difference by twice that: the search's supports keep four times that
  // in hand (92 nm at hands' 193 mm diagonal), as its angle keeps kAngleMarginDeg.
  base_settings.ctx.tolerance.support_margin =
      4.0 * std::numeric_limits<float>::epsilon() * base_settings.ctx.tolerance.length_scale;
  // And a vertex with no lower neighbour hangs unless its faces' normal points up by a margin too:
  // on a wall left vertical, rounding tips it down as often as up, and the checker calls any tip
  // down hanging (a slab's axis-aligned cap, where a loop dips by less than the height tolerance).
  base_settings.ctx.tolerance.down_slack = -kDownMargin;
  base_settings.params = table1_parameters(theta, budget);
  base_settings.bed = options.bed;
  base_settings.restart = options.restart_until_budget;
  base_settings.count_merged_parts = options.post_process;
  // The search threads seldom finish together; while one searches alone, the pool's worker takes
  // independent parts of its procedures, on the core that would otherwise stand idle.
  partition::TaskPool pool(partition::search_threads(options));
  base_settings.ctx.pool = &pool;

  PartitionResult result;
  std::uint32_t stream = 0;
  std::vector<partition::NodePtr> roots;
  std::chrono::steady_clock::time_point best_when = start;  // when the partition kept was found
  // The search proper, over `budget` cuts: the whole model (a share kept back for its pieces), then
  // each piece of what it found alone, then what the pieces left over to the whole model again.
  // The last search the rule allows spends the pieces' share deeper when it found nothing within
  // Table 1's depth bound: with the 3k row's parameters at 135°, no strict partition of the knot
  // ends within 15 levels, and twice as deep one does (docs/RESULTS.md). The ridge-free search does
  // not go deeper: there it made siga_cube 39 parts free of ridges where the fallback makes 15-16.
  auto search = [&](const std::string& stage_prefix, bool last_resort) {
    roots = judged_components(mesh, options, base_settings);
    const int start_cuts = result.cuts;
    auto left = [&] { return budget - (result.cuts - start_cuts); };
    auto progress_from_here = [&]() -> ProgressCallback {
      if (!options.progress) return {};
      const int used = budget - left(), share = left();
      return [&options, used, share, budget, stage_prefix](double fraction, std::string_view stage) {
        return options.progress((used + fraction * share) / budget, stage_prefix + std::string(stage));
      };
    };
    auto stage_ended = [&](const std::string& name, const partition::FoundPartition& found) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      result.stages.push_back({stage_prefix + name, found.empty() ? 0 : found.parts, result.cuts, seconds});
    };
    const int reserve = static_cast<int>(kPieceSearchShare * budget);
    partition::FoundPartition best = partition::search_partition(
        roots, options, base_settings, budget - reserve, stream++, progress_from_here(), result, &best_when);
    stage_ended("whole model", best);
    if (best.empty()) {  // nothing yet: the pieces' share goes to the whole model
      partition::SearchSettings settings = base_settings;
      if (last_resort) settings.params.max_depth *= kDeeperSearchFactor;
      best = partition::search_partition(roots, options, settings, left(), stream++, progress_from_here(), result,
                                         &best_when);
      stage_ended(last_resort ? "whole model, deeper" : "whole model, the pieces' share", best);
      return best;
    }
    const int fewest_possible = static_cast<int>(partition::fewest_parts_from(roots));
    if (best.parts <= fewest_possible) return best;
    best = partition::search_pieces_again(std::move(best), options, base_settings, left(), stream, result, &best_when);
    stage_ended("pieces alone", best);
    if (best.parts > fewest_possible) {
      best = partition::search_groups_again(std::move(best), options, base_settings, left(), stream, result, &best_when);
      stage_ended("groups alone", best);
    }
    // What the pieces left over goes to the whole model again: another restart, when restarts are on.
    if (options.restart_until_budget && best.parts > fewest_possible && left() >= kLeftoverCuts) {
      std::chrono::steady_clock::time_point again_when{};
      auto again = partition::search_partition(roots, options, base_settings, left(), stream++, progress_from_here(),
                                               result, &again_when);
      if (!again.empty() && again.parts < best.parts) {
        best = std::move(again);
        best_when = again_when;
      }
      stage_ended("whole model again", best);
    }
    return best;
  };
  const bool ridge_fallback = base_settings.ctx.tolerance.check_ridges && options.ridges == RidgeRule::prefer;
  partition::FoundPartition found = search("", !ridge_fallback);
  if (found.empty() && ridge_fallback) {
    base_settings.ctx.tolerance.check_ridges = false;
    const int cuts_judging_ridges = result.cuts;
    found = search("none free of ridges; faces and vertices only, ", true);
    result.ridge_fallback_cuts = result.cuts - cuts_judging_ridges;
  }
  result.ridges_judged = base_settings.ctx.tolerance.check_ridges;
  if (found.empty()) {
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  }
  result.parts_before_post_processing = static_cast<int>(found.leaves.size());
  result.best_found_seconds = std::chrono::duration<double>(best_when - start).count();
  std::vector<partition::NodePtr> best = found.leaves;
  if (options.post_process) {
    if (options.progress && !options.progress(1.0, "post-processing")) throw Cancelled();
    best = partition::post_process(found, base_settings, kRetractionMm, result.cuts);
  }
  if (options.first_layer.active()) best = partition::give_first_layers(best, base_settings, options.first_layer, result.cuts);

  std::stable_sort(best.begin(), best.end(), [](const auto& a, const auto& b) { return a->volume > b->volume; });
  PrintabilityTolerance ridge_check = PrintabilityTolerance::strict();
  ridge_check.length_scale = base_settings.ctx.tolerance.length_scale;
  // The parts as written are judged as verify-partition judges them: at θcrit, without margins or
  // slack (a vertex on a wall left vertical to 1e-16 hangs there when its normal tips down at all).
  PrintabilityTolerance as_written = base_settings.ctx.tolerance;
  as_written.support_margin = 0.0;
  as_written.down_slack = 0.0;
  for (std::size_t index = 0; index < best.size(); ++index) {
    const partition::NodePtr& leaf = best[index];
    PartitionPart part;
    part.build_direction = *leaf->build_direction;
    part.to_print = print_pose(leaf->mesh, part.build_direction, options.bed);
    part.mesh = posed_as_written(leaf->mesh, part.to_print);
    const Plane bed{Vec3::UnitZ(), 0.0};
    PrintabilityReport report = check_printable(part.mesh, bed, theta, as_written);
    // Rounding to float32 turns the normals of skinny triangles: one the search left 0.01° inside
    // θcrit can end beyond it. Turning the part about its build axis rounds its x and y anew.
    for (int k = 1; k <= kRoundingTurns && !report.printable; ++k) {
      const Eigen::Matrix4d pose = turned_about_z(leaf->mesh, part.to_print, k * kRoundingTurnDeg);
      Mesh posed = posed_as_written(leaf->mesh, pose);
      if (!fits_build_volume(posed, options.bed)) continue;
      PrintabilityReport turned = check_printable(posed, bed, theta, as_written);
      if (!turned.printable) continue;
      part.to_print = pose;
      part.mesh = std::move(posed);
      report = std::move(turned);
    }
    if (!report.printable) {
      // Nothing is written rather than a part that needs support.
      std::ostringstream message;
      message << "part " << index << " of " << best.size() << " does not print at theta " << theta
              << " once its coordinates are rounded to float32 (weighted violation area "
              << report.weighted_violation_area << " mm2); another --seed makes other parts";
      throw std::runtime_error(message.str());
    }
    part.volume = signed_volume(part.mesh);
    part.overhang_area = report.overhang_area;
    part.weighted_violation_area = report.weighted_violation_area;
    if (!result.ridges_judged) part.unsupported_ridges = static_cast<int>(check_printable(part.mesh, bed, theta, ridge_check).unsupported_ridges.size());
    part.base_area = resting_area(part.mesh, Vec3::UnitZ());
    part.first_layer = !options.first_layer.active() || first_layer_trim(part.mesh, options.first_layer).has_value();
    result.parts.push_back(std::move(part));
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace splitprint::core

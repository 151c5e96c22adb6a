// Voxelisation, tip detection and extraction (§4.2), T-junction detection and splitting (§4.3) on
// small constructed solids whose right answer is known.

#include "../../core/src/partition/procedures.hpp"
#include "../../core/src/partition/voxel_grid.hpp"
#include "shapes.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/printability.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace splitprint::core::partition {
namespace {

using test::box;
using test::downward_cone;

ProcedureContext context(double theta, double size) {
  ProcedureContext ctx;
  ctx.theta_crit_deg = theta;
  ctx.model_size = size;
  return ctx;
}

double voxel_volume(const Mesh& mesh, int resolution) {
  const VoxelGrid grid = voxelise(mesh, resolution);
  return static_cast<double>(grid.inside_count()) * grid.voxel_volume();
}

TEST(Voxelise, BoxVolumeMatchesTheMesh) {
  const Mesh m = box(10, 20, 30);
  // Centre sampling rounds each side to whole voxels (0.3 here): at most 2.5% for this box.
  EXPECT_NEAR(voxel_volume(m, 100), 6000.0, 0.03 * 6000.0);
  const VoxelGrid grid = voxelise(m, 100);
  EXPECT_EQ(grid.dims(), (VoxelCoord{34, 67, 100}));
}

TEST(Voxelise, ConeVolumeMatchesTheMesh) {
  const Mesh m = downward_cone(10, 30, 64);
  EXPECT_NEAR(voxel_volume(m, 100), signed_volume(m), 0.02 * signed_volume(m));
}

TEST(Voxelise, GridAlignedFacesAndEdgesCountOnce) {
  // Cell sides fall exactly on voxel boundaries and columns pass through shared edges' projections.
  const Mesh t = test::extruded_bitmap({"#######", "   #   ", "   #   ", "   #   "}, 1.0, 1.0);
  EXPECT_NEAR(voxel_volume(t, 70), signed_volume(t), 1e-9);
  const Mesh b = box(1, 1, 1);
  EXPECT_NEAR(voxel_volume(b, 7), 1.0, 1e-9);
}

TEST(Voxelise, RejectsAnEmptyMesh) { EXPECT_THROW(voxelise(Mesh{}, 100), InvalidMesh); }

// The tip nearest to `point` whose direction is within ~18° of `direction`, if any.
std::optional<Tip> tip_near(const std::vector<Tip>& tips, const Vec3& point, const Vec3& direction) {
  std::optional<Tip> best;
  for (const Tip& t : tips) {
    if (t.direction.dot(direction) < 0.95) continue;
    if (!best || (t.position - point).norm() < (best->position - point).norm()) best = t;
  }
  return best;
}

TEST(Tips, DownwardConeApexPointsDown) {
  const Mesh m = downward_cone(10, 30, 48);
  const auto tip = tip_near(detect_tips(m, context(150, 30)), Vec3::Zero(), -Vec3::UnitZ());
  ASSERT_TRUE(tip);
  EXPECT_LT(tip->position.norm(), 0.15 * 30);
}

TEST(Tips, UpwardSpikeApexPointsUp) {
  const Mesh m = test::upward_cone(10, 30, 48);
  const auto tip = tip_near(detect_tips(m, context(150, 30)), Vec3(0, 0, 30), Vec3::UnitZ());
  ASSERT_TRUE(tip);
  EXPECT_LT((tip->position - Vec3(0, 0, 30)).norm(), 0.15 * 30);
}

TEST(Tips, BoxRespondsAtItsCornersOnly) {
  // A voxel inside a flat face sees 18 of its 27 template taps inside: response 1.44 < 1.6 at every
  // scale. Edges (2.4) are plateaus that the corners (3.04, the strongest) suppress.
  const Vec3 size(10, 20, 30);
  const auto tips = detect_tips(box(size.x(), size.y(), size.z()), context(150, 30));
  EXPECT_EQ(tips.size(), 8u);
  const double voxel = 0.3;
  for (const Tip& t : tips) {
    Vec3 outward;
    for (int a = 0; a < 3; ++a) {
      const bool high = t.position[a] > size[a] / 2;
      EXPECT_LT(high ? size[a] - t.position[a] : t.position[a], voxel) << "axis " << a;
      outward[a] = high ? 1.0 : -1.0;
    }
    EXPECT_GT(t.direction.dot(outward.normalized()), 0.99);
  }
}

TEST(Tips, BiconeHasTipsAtBothApexes) {
  const auto tips = detect_tips(test::bicone(20, 8, 8, 48), context(150, 40));
  const auto lower = tip_near(tips, Vec3::Zero(), -Vec3::UnitZ());
  const auto upper = tip_near(tips, Vec3(0, 0, 16), Vec3::UnitZ());
  ASSERT_TRUE(lower && upper);
  EXPECT_LT(lower->position.norm(), 1.0);
  EXPECT_LT((upper->position - Vec3(0, 0, 16)).norm(), 1.0);
}

TEST(TipExtraction, BiconeLowerHalfPrintsUpsideDown) {
  // The flat lower cone overhangs; printed upside down on a cut at the equator it needs no support.
  const Mesh m = test::bicone(20, 8, 8, 48);
  for (double theta : {135.0, 150.0}) {
    const auto ctx = context(theta, 40);
    Rng rng(7);
    const auto tip = tip_near(detect_tips(m, ctx), Vec3::Zero(), -Vec3::UnitZ());
    ASSERT_TRUE(tip);
    const auto proposal = extract_tip(m, *tip, ctx, rng);
    ASSERT_TRUE(proposal);
    EXPECT_GT(proposal->plane.normal.dot(-Vec3::UnitZ()), 0.9999);
    EXPECT_NEAR(proposal->plane.offset, -8.0, 1e-6);  // the plane z = 8
    EXPECT_EQ(proposal->extracted_side, +1);
    EXPECT_GT(proposal->plane.signed_distance(proposal->anchor), 0.0);
    ASSERT_TRUE(proposal->build_direction);
    EXPECT_GT(proposal->build_direction->dot(-Vec3::UnitZ()), 0.9999);
    EXPECT_NEAR(proposal->extracted_volume, signed_volume(m) / 2, 0.05 * signed_volume(m) / 2);  // voxel count

    const CutResult cut = plane_cut(m, proposal->plane);
    ASSERT_EQ(cut.above.size(), 1u);
    const Mesh& lower = cut.above.front();
    const auto report = check_printable(lower, bed_plane(lower, *proposal->build_direction), theta);
    EXPECT_TRUE(report.printable) << theta;
    EXPECT_FALSE(check_printable(m, bed_plane(m, Vec3::UnitZ()), theta).printable);
  }
}

TEST(TipExtraction, TiltedBiconeFindsItsAxis) {
  // Tilted by 23°, off the templates' 26 directions: the cap sampling and the refinement towards the
  // limiting face still find a cut close to the equator.
  Mesh m = test::bicone(20, 8, 8, 48);
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.4, Vec3::UnitX()).toRotationMatrix();
  transform(m, rotation, Vec3::Zero());
  const Vec3 down_axis = rotation * -Vec3::UnitZ();
  const auto ctx = context(150, 40);
  Rng rng(3);
  const auto tip = tip_near(detect_tips(m, ctx), Vec3::Zero(), down_axis);
  ASSERT_TRUE(tip);
  const auto proposal = extract_tip(m, *tip, ctx, rng);
  ASSERT_TRUE(proposal && proposal->build_direction);
  EXPECT_GT(proposal->build_direction->dot(down_axis), std::cos(3.0 * std::numbers::pi / 180));
  EXPECT_GT(proposal->extracted_volume, 0.85 * signed_volume(m) / 2);
  EXPECT_LT(proposal->extracted_volume, 1.05 * signed_volume(m) / 2);
  const CutResult cut = plane_cut(m, proposal->plane);
  ASSERT_EQ(cut.above.size(), 1u);
  const Mesh& tip_part = cut.above.front();
  EXPECT_GT(signed_volume(tip_part), 0.9 * signed_volume(m) / 2);
  EXPECT_TRUE(check_printable(tip_part, bed_plane(tip_part, *proposal->build_direction), 150).printable);
}

// A wide bar on a thin stem (Figure 8's configuration): bar 150 × 30 × 30 over z ∈ [50, 80], stem
// 10 × 30 over x ∈ [70, 80], z ∈ [0, 50].
Mesh bar_on_thin_stem() {
  return test::extruded_bitmap({"###############", "###############", "###############", "       #       ",
                                "       #       ", "       #       ", "       #       ", "       #       "},
                               10, 30);
}

TEST(TJunctions, NoneInConvexSolids) {
  // Shells around points near a convex corner leave a small patch in the corner: it ends at once,
  // unlike a branch, and is not a junction.
  EXPECT_TRUE(detect_t_junctions(box(10, 20, 30), context(150, 30)).empty());
  EXPECT_TRUE(detect_t_junctions(test::bicone(20, 8, 8, 48), context(150, 40)).empty());
}

TEST(TJunctions, ThreeEqualArmsAreNoJunction) {
  // Around the joint of a T whose arms are equally thick the shell splits into three similar
  // components: no ratio of 3, as the paper's criterion intends (its junctions join a narrow
  // primitive to a wide one).
  const Mesh t = test::extruded_bitmap({"#######", "   #   ", "   #   ", "   #   "}, 10, 10);
  EXPECT_TRUE(detect_t_junctions(t, context(150, 70)).empty());
}

TEST(TJunctions, ThinStemUnderAWideBar) {
  const auto junctions = detect_t_junctions(bar_on_thin_stem(), context(150, 150));
  ASSERT_FALSE(junctions.empty());
  for (const TJunction& j : junctions) {
    // The narrow component lies across the stem below the joint, the wide one in the bar.
    EXPECT_GT(j.narrow_centre.x(), 70.0);
    EXPECT_LT(j.narrow_centre.x(), 80.0);
    EXPECT_LT(j.narrow_centre.z(), 50.0);
    EXPECT_GT(j.narrow_centre.z(), 50.0 - 20 * 1.5);  // within the largest shell radius (20 voxels)
    EXPECT_GT(j.wide_centre.z(), 50.0);
  }
}

TEST(TJunctions, SplitSeparatesTheStemFromTheBar) {
  const Mesh t = bar_on_thin_stem();
  const double stem_volume = 10.0 * 30.0 * 50.0;
  const double bar_volume = 150.0 * 30.0 * 30.0;
  for (double theta : {135.0, 150.0}) {
    const auto ctx = context(theta, 150);
    Rng rng(5);
    const auto junctions = detect_t_junctions(t, ctx);
    ASSERT_FALSE(junctions.empty());
    const auto proposal = split_t_junction(t, junctions.front(), ctx, rng);
    ASSERT_TRUE(proposal);
    EXPECT_FALSE(proposal->build_direction);  // the stem side's printability is not known
    EXPECT_GT(proposal->plane.signed_distance(proposal->anchor) * proposal->extracted_side, 0.0);

    const CutResult cut = plane_cut(t, proposal->plane);
    const auto& extracted = proposal->extracted_side > 0 ? cut.above : cut.below;
    const auto& rest = proposal->extracted_side > 0 ? cut.below : cut.above;
    ASSERT_EQ(extracted.size(), 1u);
    ASSERT_EQ(rest.size(), 1u);
    // Most of the stem comes off; the bar stays whole on the other side.
    EXPECT_GT(signed_volume(extracted.front()), 0.6 * stem_volume);
    EXPECT_LT(signed_volume(extracted.front()), 1.001 * stem_volume);
    EXPECT_GT(signed_volume(rest.front()), bar_volume);
    EXPECT_NEAR(proposal->extracted_volume, signed_volume(extracted.front()), 0.05 * stem_volume);
  }
}

}  // namespace
}  // namespace splitprint::core::partition

// Whether a posed part gives the slicer a first layer, and how much of its base must go for one.

#include "shapes.hpp"

#include <splitprint/core/first_layer.hpp>
#include <splitprint/core/partition.hpp>  // print_pose

#include <gtest/gtest.h>

namespace splitprint::core {
namespace {

// A 0.4 mm nozzle's rule at 0.2 mm layers: islands 1.5 × 0.45 mm thick, at most 10 layers trimmed.
FirstLayerRule rule_04() {
  FirstLayerRule rule;
  rule.min_thickness = 0.675;
  rule.probe_height = 0.1;
  rule.max_trim = 2.0;
  rule.step = 0.02;
  return rule;
}

Mesh posed(const Mesh& mesh, const Vec3& build_direction) {
  const Eigen::Matrix4d pose = print_pose(mesh, build_direction.normalized(), {250, 210, 210});
  Mesh out = mesh;
  transform(out, pose.topLeftCorner<3, 3>(), pose.topRightCorner<3, 1>());
  return out;
}

TEST(SectionIslands, ABoxSectionIsOneRectangle) {
  const auto islands = section_islands(test::box(10, 4, 10), Plane{Vec3::UnitZ(), 5.0});
  ASSERT_EQ(islands.size(), 1u);
  EXPECT_NEAR(islands[0].area, 40.0, 1e-9);
  EXPECT_NEAR(islands[0].perimeter, 28.0, 1e-9);
  EXPECT_NEAR(islands[0].thickness(), 80.0 / 28.0, 1e-9);
}

TEST(FirstLayerTrim, FlatBaseNeedsNone) {
  const auto trim = first_layer_trim(test::box(10, 10, 10), rule_04());
  ASSERT_TRUE(trim);
  EXPECT_EQ(*trim, 0.0);
}

// The jack on a corner (every face then leans by 54.7°): a point has no first layer, so the base
// is cut until the section is 1.5 beads thick; its radius grows by about a millimetre per mm.
TEST(FirstLayerTrim, PartOnACornerIsTrimmedToAFirstLayer) {
  const auto trim = first_layer_trim(posed(test::jack(25), {1, 1, 1}), rule_04());
  ASSERT_TRUE(trim);
  EXPECT_GT(*trim, 0.2);
  EXPECT_LT(*trim, 2.0);
}

// An upward spike stands on its base; a downward one on its tip needs its point cut off.
TEST(FirstLayerTrim, ConeTipIsTrimmedAndSliverIsHopeless) {
  const auto on_base = first_layer_trim(test::upward_cone(5, 10, 48), rule_04());
  ASSERT_TRUE(on_base);
  EXPECT_EQ(*on_base, 0.0);
  const auto on_tip = first_layer_trim(test::downward_cone(5, 10, 48), rule_04());
  ASSERT_TRUE(on_tip);
  EXPECT_GT(*on_tip, 0.5);
  // A 0.3 mm thin plate standing on its edge never gets thick enough.
  EXPECT_FALSE(first_layer_trim(posed(test::box(10, 0.3, 10), {0, 0, 1}), rule_04()));
}

// A needle-sharp downward tip (radius 0.5 mm at 10 mm) is still thinner than the rule 2 mm up.
TEST(FirstLayerTrim, ThinTipIsTooThinWithinTheTrim) {
  EXPECT_FALSE(first_layer_trim(test::downward_cone(0.5, 10, 48), rule_04()));
  EXPECT_FALSE(thick_section(test::box(10, 10, 10), 12.0, 0.1));  // above the part: no islands
}

}  // namespace
}  // namespace splitprint::core

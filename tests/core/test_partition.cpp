// The partitioner's procedures and search on small constructed solids whose right answer is known.

#include "../../core/src/partition/procedures.hpp"
#include "shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace splitprint::core::partition {
namespace {

using test::box;
using test::extruded_bitmap;

ProcedureContext context(double theta, double size) {
  ProcedureContext ctx;
  ctx.theta_crit_deg = theta;
  ctx.model_size = size;
  return ctx;
}

// The planar region whose outward normal is `normal` and which passes through `point`.
const PlanarRegion* region_at(const std::vector<PlanarRegion>& regions, const Vec3& normal, const Vec3& point) {
  for (const auto& r : regions) {
    if (r.normal.dot(normal) > 0.999999 && std::abs(r.normal.dot(point) - r.offset) < 1e-9) return &r;
  }
  return nullptr;
}

TEST(CandidateBases, EveryFaceOfABoxCanBeABase) {
  const Mesh cube = box(10, 20, 30);
  Rng rng(1);
  const auto bases = candidate_bases(cube, context(150, 30), rng);
  ASSERT_EQ(bases.size(), 6u);
  double total = 0.0;
  for (const auto& b : bases) {
    EXPECT_EQ(b.faces.size(), 2u);
    total += b.area;
  }
  EXPECT_NEAR(total, 2 * (10 * 20 + 20 * 30 + 10 * 30), 1e-9);
}

TEST(CandidateBases, DropsRegionsWithTheModelBelowThem) {
  // A mushroom (a T on its stem): the cap's undersides and the stem's sides have material below.
  const Mesh t = extruded_bitmap({"###", " # "}, 10, 10);
  Rng rng(3);
  const auto bases = candidate_bases(t, context(150, 30), rng);
  EXPECT_EQ(bases.size(), 6u);
  EXPECT_NE(region_at(bases, {0, 0, -1}, {15, 5, 0}), nullptr);   // stem bottom
  EXPECT_NE(region_at(bases, {0, 0, 1}, {15, 5, 20}), nullptr);   // cap top
  EXPECT_EQ(region_at(bases, {0, 0, -1}, {5, 5, 10}), nullptr);   // cap underside
  EXPECT_EQ(region_at(bases, {-1, 0, 0}, {10, 5, 5}), nullptr);   // stem side
}

TEST(CandidateBases, RandomisedOrderFavoursLargeRegions) {
  // A long bar: its two 1×1 ends against four 1×50 sides. Over many seeds an end comes first rarely.
  const Mesh bar = box(1, 1, 50);
  int end_first = 0;
  for (int seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    const auto bases = candidate_bases(bar, context(150, 50), rng);
    ASSERT_EQ(bases.size(), 6u);
    if (bases.front().area < 2.0) ++end_first;
  }
  EXPECT_LT(end_first, 20);
}

TEST(GrowPrintableRegion, ABoxIsPrintableFromItsBottom) {
  const Mesh cube = box(10, 10, 10);
  Rng rng(1);
  const auto bases = candidate_bases(cube, context(135, 10), rng);
  const PlanarRegion* bottom = region_at(bases, {0, 0, -1}, {5, 5, 0});
  ASSERT_NE(bottom, nullptr);
  const Growth g = grow_printable_region(cube, bottom->faces, {0, 0, 1}, 0.0, context(135, 10));
  EXPECT_TRUE(g.exhausted);
  EXPECT_NEAR(g.volume, 1000.0, 1e-6);
  EXPECT_NEAR(g.stop_height, 10.0, 1e-9);
}

TEST(GrowPrintableRegion, StopsAtTheMushroomCap) {
  const Mesh t = extruded_bitmap({"###", " # "}, 10, 10);
  Rng rng(1);
  const auto bases = candidate_bases(t, context(150, 30), rng);
  const PlanarRegion* stem = region_at(bases, {0, 0, -1}, {15, 5, 0});
  ASSERT_NE(stem, nullptr);
  const Growth g = grow_printable_region(t, stem->faces, {0, 0, 1}, 0.0, context(150, 30));
  EXPECT_FALSE(g.exhausted);
  EXPECT_NEAR(g.stop_height, 10.0, 1e-9);
  ASSERT_TRUE(g.limiting_face.has_value());  // a cap underside, or a cap corner (unsupported minimum)
  EXPECT_NEAR(t.point(*g.limiting_vertex).z(), 10.0, 1e-9);
  EXPECT_NEAR(g.volume, 1000.0, 1e-6);  // the stem
}

TEST(GrowPrintableRegion, StopsAtTheUnsupportedApexOfADownwardTip) {
  // A cone standing on its apex above a bed at z = -1: the apex is an unsupported local minimum even
  // though its faces are within θcrit = 170°. Upside down, from its flat top, it prints whole.
  const Mesh cone = test::downward_cone(5, 20, 24);
  const ProcedureContext ctx = context(170, 20);
  std::vector<Mesh::FaceHandle> top, side;
  for (auto f : cone.faces()) (face_unit_normal(cone, f).z() > 0.99 ? top : side).push_back(f);
  ASSERT_FALSE(top.empty());
  EXPECT_TRUE(grow_printable_region(cone, top, {0, 0, -1}, -20.0, ctx).exhausted);
  const Growth g = grow_printable_region(cone, std::span(side.data(), 1), {0, 0, 1}, -1.0, ctx);
  EXPECT_FALSE(g.exhausted);
  ASSERT_TRUE(g.limiting_vertex.has_value());
  EXPECT_NEAR(cone.point(*g.limiting_vertex).norm(), 0.0, 1e-9);
}

TEST(ExtractBase, TheStemOfAMushroomComesOffAtTheCap) {
  const Mesh t = extruded_bitmap({"###", " # "}, 10, 10);
  Rng rng(1);
  const ProcedureContext ctx = context(150, 30);
  const auto bases = candidate_bases(t, ctx, rng);
  const PlanarRegion* stem = region_at(bases, {0, 0, -1}, {15, 5, 0});
  ASSERT_NE(stem, nullptr);
  const auto cut = extract_base(t, *stem, ctx);
  ASSERT_TRUE(cut.has_value());
  ASSERT_TRUE(cut->build_direction.has_value());
  EXPECT_NEAR((*cut->build_direction - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_EQ(cut->extracted_side, -1);
  // The plane stays below the cap (the underside is beyond θcrit from the stem): a horizontal cut
  // just under z = 10, possibly tilted a little by the rotations, never above the cap's underside.
  EXPECT_GT(cut->plane.normal.z(), std::cos(30.0 * 3.14159265 / 180.0));
  EXPECT_NEAR(cut->extracted_volume, 1000.0, 50.0);
}

TEST(ExtractBase, AnArchLegComesOffBelowTheBridge) {
  // From one foot of an arch the printable part is that leg: the bridge's underside overhangs.
  const Mesh arch = extruded_bitmap({"###", "# #"}, 10, 10);
  Rng rng(1);
  const ProcedureContext ctx = context(150, 30);
  const auto bases = candidate_bases(arch, ctx, rng);
  const PlanarRegion* left_foot = region_at(bases, {0, 0, -1}, {5, 5, 0});
  ASSERT_NE(left_foot, nullptr);
  const auto cut = extract_base(arch, *left_foot, ctx);
  ASSERT_TRUE(cut.has_value());
  // At least the leg below the bridge; the bridge's underside limits it.
  EXPECT_GE(cut->extracted_volume, 1000.0 - 1.0);
  EXPECT_LT(cut->extracted_volume, 5000.0);
}

}  // namespace
}  // namespace splitprint::core::partition

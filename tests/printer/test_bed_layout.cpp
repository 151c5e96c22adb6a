#include <splitprint/printer/bed_layout.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace splitprint::printer {
namespace {

Footprint rectangle(const std::string& name, double w, double h, double angle_deg = 0.0, double cx = 0.0) {
  const double a = angle_deg * std::numbers::pi / 180.0;
  Footprint f{name, {}};
  for (const auto& [x, y] : {std::pair{0.0, 0.0}, {w, 0.0}, {w, h}, {0.0, h}, {w / 2, h / 2}})
    f.outline.push_back({cx + std::cos(a) * x - std::sin(a) * y, std::sin(a) * x + std::cos(a) * y});
  return f;
}

struct Box {
  double min_x, min_y, max_x, max_y;
};

Box bounds(const std::vector<Point2>& pts) {
  Box b{1e300, 1e300, -1e300, -1e300};
  for (const auto& p : pts) b = {std::min(b.min_x, p.x), std::min(b.min_y, p.y), std::max(b.max_x, p.x), std::max(b.max_y, p.y)};
  return b;
}

// Every part inside the bed's margins; parts on one plate at least `gap` apart along x or y.
void expect_valid(const BedLayout& layout, const LayoutOptions& o) {
  for (const auto& p : layout.placements) {
    const Box b = bounds(p.placed_hull);
    EXPECT_GE(b.min_x, o.edge_margin - 1e-9);
    EXPECT_GE(b.min_y, o.edge_margin - 1e-9);
    EXPECT_LE(b.max_x, o.bed_x - o.edge_margin + 1e-9);
    EXPECT_LE(b.max_y, o.bed_y - o.edge_margin + 1e-9);
  }
  for (std::size_t i = 0; i < layout.placements.size(); ++i) {
    for (std::size_t j = i + 1; j < layout.placements.size(); ++j) {
      if (layout.placements[i].plate != layout.placements[j].plate) continue;
      const Box a = bounds(layout.placements[i].placed_hull), b = bounds(layout.placements[j].placed_hull);
      const double apart = std::max({b.min_x - a.max_x, a.min_x - b.max_x, b.min_y - a.max_y, a.min_y - b.max_y});
      EXPECT_GE(apart, o.gap - 1e-9) << "parts " << i << " and " << j;
    }
  }
}

TEST(ConvexHull, DropsInteriorAndCollinearPoints) {
  const auto hull = convex_hull({{0, 0}, {2, 0}, {1, 0}, {2, 2}, {0, 2}, {1, 1}, {0, 2}});
  EXPECT_EQ(hull.size(), 4u);
  EXPECT_DOUBLE_EQ(polygon_area(hull), 4.0);
}

TEST(BedLayout, FourSquaresShareOnePlate) {
  const LayoutOptions o{220, 220, 5, 2};
  std::vector<Footprint> parts;
  for (int i = 0; i < 4; ++i) parts.push_back(rectangle("square" + std::to_string(i), 100, 100, 0, 500.0 * i));
  const auto layout = layout_parts(parts, o);
  ASSERT_TRUE(layout) << layout.error().message;
  ASSERT_EQ(layout->plates.size(), 1u);
  EXPECT_NEAR(layout->plates[0].fill_ratio, 4 * 100.0 * 100.0 / (220.0 * 220.0), 1e-9);
  expect_valid(*layout, o);
}

TEST(BedLayout, FifthSquareOpensASecondPlate) {
  const LayoutOptions o{220, 220, 5, 2};
  std::vector<Footprint> parts;
  for (int i = 0; i < 5; ++i) parts.push_back(rectangle("square" + std::to_string(i), 100, 100));
  const auto layout = layout_parts(parts, o);
  ASSERT_TRUE(layout) << layout.error().message;
  EXPECT_EQ(layout->plates.size(), 2u);
  EXPECT_EQ(layout->plates[0].parts.size() + layout->plates[1].parts.size(), 5u);
  expect_valid(*layout, o);
}

TEST(BedLayout, TiltedBarsAreTurnedAlongAHullEdge) {
  // 200 × 20 bars drawn at 30°: axis-aligned they need 183 × 117 mm each, one per plate; laid
  // along their long edge five stack on one plate.
  const LayoutOptions o{220, 220, 5, 2};
  std::vector<Footprint> parts;
  for (int i = 0; i < 5; ++i) parts.push_back(rectangle("bar" + std::to_string(i), 200, 20, 30));
  const auto layout = layout_parts(parts, o);
  ASSERT_TRUE(layout) << layout.error().message;
  EXPECT_EQ(layout->plates.size(), 1u);
  expect_valid(*layout, o);
  for (const auto& p : layout->placements) EXPECT_NEAR(std::abs(polygon_area(p.placed_hull)), 4000.0, 1e-6);
}

TEST(BedLayout, RotationAndTranslationMapTheFootprint) {
  const LayoutOptions o{220, 220, 5, 2};
  const Footprint bar = rectangle("bar", 200, 20, 30);
  const auto layout = layout_parts({bar}, o);
  ASSERT_TRUE(layout);
  const Placement& p = layout->placements[0];
  const double a = p.rotation_deg * std::numbers::pi / 180.0;
  std::vector<Point2> mapped;
  for (const auto& q : bar.outline)
    mapped.push_back({std::cos(a) * q.x - std::sin(a) * q.y + p.dx, std::sin(a) * q.x + std::cos(a) * q.y + p.dy});
  const Box got = bounds(mapped), want = bounds(p.placed_hull);
  EXPECT_NEAR(got.min_x, want.min_x, 1e-9);
  EXPECT_NEAR(got.max_y, want.max_y, 1e-9);
}

TEST(BedLayout, PartTooLargeIsNamed) {
  const auto layout = layout_parts({rectangle("small", 10, 10), rectangle("left leg", 400, 10)}, {220, 220, 5, 2});
  ASSERT_FALSE(layout);
  EXPECT_EQ(layout.error().code, make_error_code(LayoutErrc::part_too_large));
  EXPECT_NE(layout.error().message.find("\"left leg\""), std::string::npos) << layout.error().message;
}

TEST(BedLayout, DegenerateFootprintIsNamed) {
  const auto layout = layout_parts({Footprint{"needle", {{0, 0}, {5, 0}, {10, 0}}}}, {220, 220, 5, 2});
  ASSERT_FALSE(layout);
  EXPECT_EQ(layout.error().code, make_error_code(LayoutErrc::bad_footprint));
  EXPECT_NE(layout.error().message.find("needle"), std::string::npos);
}

TEST(BedLayout, ManySmallPartsFillPlatesDensely) {
  const LayoutOptions o{200, 200, 2, 0};
  std::vector<Footprint> parts;
  for (int i = 0; i < 60; ++i) parts.push_back(rectangle("p" + std::to_string(i), 30 + (i % 3) * 5, 20 + (i % 4) * 5));
  const auto layout = layout_parts(parts, o);
  ASSERT_TRUE(layout) << layout.error().message;
  double area = 0;
  for (const auto& f : parts) area += polygon_area(convex_hull(f.outline));
  // A perfect packing would need ceil(area / bed) plates; allow one more for the gaps.
  EXPECT_LE(layout->plates.size(), static_cast<std::size_t>(std::ceil(area / (200.0 * 200.0))) + 1);
  expect_valid(*layout, o);
}

}  // namespace
}  // namespace splitprint::printer

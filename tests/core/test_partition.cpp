// The partitioner's procedures and search on small constructed solids whose right answer is known.

#include "../../core/src/partition/bed_fit.hpp"
#include "../../core/src/partition/procedures.hpp"
#include "../../core/src/partition/search.hpp"
#include "../../core/src/partition/task_pool.hpp"
#include "../../core/src/partition/union_cut.hpp"
#include "../../core/src/resting_regions.hpp"
#include "paths.hpp"
#include "procedure_context.hpp"
#include "same_mesh.hpp"
#include "shapes.hpp"
#include "test_plane_cut_checks.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/first_layer.hpp>
#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/printability.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace splitprint::core::partition {
namespace {

using test::box;
using test::extruded_bitmap;
using test::procedure_context;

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
  const auto bases = candidate_bases(cube, procedure_context(150, 30), rng);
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
  const auto bases = candidate_bases(t, procedure_context(150, 30), rng);
  EXPECT_EQ(bases.size(), 6u);
  EXPECT_NE(region_at(bases, {0, 0, -1}, {15, 5, 0}), nullptr);   // stem bottom
  EXPECT_NE(region_at(bases, {0, 0, 1}, {15, 5, 20}), nullptr);   // cap top
  EXPECT_EQ(region_at(bases, {0, 0, -1}, {5, 5, 10}), nullptr);   // cap underside
  EXPECT_EQ(region_at(bases, {-1, 0, 0}, {10, 5, 5}), nullptr);   // stem side
}

TEST(CandidateBases, RegionsSumTheMeshsOwnFaceAreasAndNormalsInFaceOrder) {
  // The search's bases decide its cuts, so a region's area and normal must be exactly what
  // face_area and face_unit_normal give, summed over its faces in order (octopus cut at its middle:
  // the cut's cap and the caps of the arms).
  Mesh octopus = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  scale_uniform(octopus, 150.0 / bounding_box(octopus).extent().maxCoeff());
  const BoundingBox box = bounding_box(octopus);
  const CutResult halves = plane_cut(octopus, Plane::through_point(Vec3::UnitZ(), 0.5 * (box.min + box.max)));
  int checked = 0;
  for (const auto* side : {&halves.above, &halves.below}) {
    for (const Mesh& piece : *side) {
      for (const PlanarRegion& base : usable_bases(piece, procedure_context(150, 150))) {
        double area = 0.0;
        Vec3 weighted = Vec3::Zero();
        for (auto f : base.faces) {
          area += face_area(piece, f);
          weighted += face_area(piece, f) * face_unit_normal(piece, f);
        }
        EXPECT_EQ(base.area, area);
        EXPECT_EQ(base.normal, Vec3(weighted.normalized()));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 2);
}

TEST(CandidateBases, RandomisedOrderFavoursLargeRegions) {
  // A long bar: its two 1×1 ends against four 1×50 sides. Over many seeds an end comes first rarely.
  const Mesh bar = box(1, 1, 50);
  int end_first = 0;
  for (int seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    const auto bases = candidate_bases(bar, procedure_context(150, 50), rng);
    ASSERT_EQ(bases.size(), 6u);
    if (bases.front().area < 2.0) ++end_first;
  }
  EXPECT_LT(end_first, 20);
}

TEST(GrowPrintableRegion, ABoxIsPrintableFromItsBottom) {
  const Mesh cube = box(10, 10, 10);
  Rng rng(1);
  const auto bases = candidate_bases(cube, procedure_context(135, 10), rng);
  const PlanarRegion* bottom = region_at(bases, {0, 0, -1}, {5, 5, 0});
  ASSERT_NE(bottom, nullptr);
  const Growth g = grow_printable_region(cube, bottom->faces, {0, 0, 1}, 0.0, procedure_context(135, 10));
  EXPECT_TRUE(g.exhausted);
  EXPECT_NEAR(g.volume, 1000.0, 1e-6);
  EXPECT_NEAR(g.stop_height, 10.0, 1e-9);
}

TEST(GrowPrintableRegion, StopsAtTheMushroomCap) {
  const Mesh t = extruded_bitmap({"###", " # "}, 10, 10);
  Rng rng(1);
  const auto bases = candidate_bases(t, procedure_context(150, 30), rng);
  const PlanarRegion* stem = region_at(bases, {0, 0, -1}, {15, 5, 0});
  ASSERT_NE(stem, nullptr);
  const Growth g = grow_printable_region(t, stem->faces, {0, 0, 1}, 0.0, procedure_context(150, 30));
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
  const ProcedureContext ctx = procedure_context(170, 20);
  std::vector<Mesh::FaceHandle> top, side;
  for (auto f : cone.faces()) (face_unit_normal(cone, f).z() > 0.99 ? top : side).push_back(f);
  ASSERT_FALSE(top.empty());
  EXPECT_TRUE(grow_printable_region(cone, top, {0, 0, -1}, -20.0, ctx).exhausted);
  const Growth g = grow_printable_region(cone, std::span(side.data(), 1), {0, 0, 1}, -1.0, ctx);
  EXPECT_FALSE(g.exhausted);
  ASSERT_TRUE(g.limiting_vertex.has_value());
  EXPECT_NEAR(cone.point(*g.limiting_vertex).norm(), 0.0, 1e-9);
}

// Base extraction at θcrit 150° from the bottom region through `point` (on z = 0), as the search runs
// it; nullopt when there is no such candidate base or nothing to extract.
std::optional<CutProposal> extract_from_bottom(const Mesh& mesh, const Vec3& point) {
  Rng rng(1);
  const ProcedureContext ctx = procedure_context(150, 30);
  const auto bases = candidate_bases(mesh, ctx, rng);
  const PlanarRegion* base = region_at(bases, {0, 0, -1}, point);
  if (base == nullptr) return std::nullopt;
  return extract_base(mesh, *base, ctx);
}

TEST(ExtractBase, TheStemOfAMushroomComesOffAtTheCap) {
  const Mesh t = extruded_bitmap({"###", " # "}, 10, 10);
  const auto cut = extract_from_bottom(t, {15, 5, 0});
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
  const auto cut = extract_from_bottom(arch, {5, 5, 0});  // the left foot
  ASSERT_TRUE(cut.has_value());
  // At least the leg below the bridge; the bridge's underside limits it.
  EXPECT_GE(cut->extracted_volume, 1000.0 - 1.0);
  EXPECT_LT(cut->extracted_volume, 5000.0);
}

TEST(ExtractBase, TheUprightOfAnLComesOffBelowItsArm) {
  // An L standing on its upright with the arm reaching out at the top: from the foot, the arm's
  // underside overhangs, so the part extracted is the upright below it.
  const Mesh ell = extruded_bitmap({"###", "#  ", "#  "}, 10, 10);
  const auto cut = extract_from_bottom(ell, {5, 5, 0});  // the foot
  ASSERT_TRUE(cut.has_value());
  ASSERT_TRUE(cut->build_direction.has_value());
  EXPECT_NEAR((*cut->build_direction - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_GE(cut->extracted_volume, 2000.0 - 1.0);  // the whole upright under the arm
  EXPECT_LT(cut->extracted_volume, 4000.0);         // and not the arm's overhanging cells
}

TEST(ExtractBase, TheSubPartsOfEveryRotationAreUnited) {
  // A stem with arms reaching out at the top, the right one's underside lower (z = 20) than the
  // left one's (z = 30). From the foot, growth stops at the right underside; the plane tilted
  // towards it stops at the left underside, below z = 20 on the right. Each sub-part holds some of
  // the stem the other does not, and the union of all rotations' sub-parts holds more than any.
  const Mesh stem = extruded_bitmap({"#####", "#####", " ####", " ### ", " ### "}, 10, 10);
  const auto cut = extract_from_bottom(stem, {25, 5, 0});
  ASSERT_TRUE(cut.has_value());
  ASSERT_FALSE(cut->union_with.empty());
  std::vector<Plane> planes{cut->plane};
  planes.insert(planes.end(), cut->union_with.begin(), cut->union_with.end());
  const auto united = union_cut(stem, planes, cut->extracted_side, cut->anchor, 30.0);
  const auto largest = union_cut(stem, std::span(&cut->plane, 1), cut->extracted_side, cut->anchor, 30.0);
  ASSERT_TRUE(united && largest);
  test::expect_closed_part(united->extracted);
  EXPECT_GT(signed_volume(united->extracted), signed_volume(largest->extracted) + 1.0);
  EXPECT_LT(signed_volume(united->extracted), 9000.0);  // the stem below the left underside at most
  EXPECT_TRUE(check_printable(united->extracted, Plane{Vec3::UnitZ(), 0.0}, 150.0).printable);
}

TEST(ExtractBase, UnionsOnTheCapsOfASharedModelPrintAndTileThePiece) {
  // The search's bases are mostly the caps of its cuts: octopus (150 mm) cut through its centre
  // across each axis, every base of every piece extracted. Each union must be a closed part that
  // prints from its base, hold the largest sub-part, and with the rest make up the piece.
  Mesh octopus = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  scale_uniform(octopus, 150.0 / bounding_box(octopus).extent().maxCoeff());
  const ProcedureContext ctx = procedure_context(150, 150);
  const BoundingBox box = bounding_box(octopus);
  const Vec3 centre = 0.5 * (box.min + box.max);
  int unions = 0;
  for (const Vec3& axis : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ())}) {
    CutResult halves = plane_cut(octopus, Plane::through_point(axis, centre));
    for (const auto* side : {&halves.above, &halves.below}) {
      for (const Mesh& piece : *side) {
        for (const PlanarRegion& base : usable_bases(piece, ctx)) {
          const auto cut = extract_base(piece, base, ctx);
          if (!cut || cut->union_with.empty()) continue;
          ++unions;
          ASSERT_TRUE(cut->united);
          const UnionCut& united = *cut->united;
          test::expect_closed_part(united.extracted);
          EXPECT_TRUE(check_printable(united.extracted, bed_plane(united.extracted, *cut->build_direction),
                                      ctx.theta_crit_deg)
                          .printable);
          const auto largest = union_cut(piece, std::span(&cut->plane, 1), cut->extracted_side, cut->anchor, 150.0);
          ASSERT_TRUE(largest.has_value());
          EXPECT_GE(signed_volume(united.extracted), signed_volume(largest->extracted) * (1 - 1e-9));
          for (const Mesh& rest : united.rest) test::expect_closed_part(rest);
          EXPECT_NEAR(signed_volume(united.extracted) + test::total_volume(united.rest), signed_volume(piece),
                      1e-9 * signed_volume(piece));
        }
      }
    }
  }
  EXPECT_GT(unions, 0);
}

// A union cut's pieces: closed 2-manifolds, the union first, with the volumes expected.
void expect_union(const std::optional<UnionCut>& cut, double extracted_volume, const std::vector<double>& rest_volumes) {
  ASSERT_TRUE(cut.has_value());
  test::expect_closed_part(cut->extracted);
  EXPECT_NEAR(signed_volume(cut->extracted), extracted_volume, 1e-9 * extracted_volume);
  ASSERT_EQ(cut->rest.size(), rest_volumes.size());
  for (std::size_t i = 0; i < rest_volumes.size(); ++i) {
    test::expect_closed_part(cut->rest[i]);
    EXPECT_NEAR(signed_volume(cut->rest[i]), rest_volumes[i], 1e-9 * rest_volumes[i]);
  }
}

TEST(UnionCut, TwoPlanesTakeAnLOutOfABox) {
  // Below z = 5 or left of x = 10: the box less its upper right block, glued back along z = 5 for
  // x < 10, where both planes' sub-parts meet. The block is the rest.
  const Mesh block = box(30, 10, 10);
  const std::vector<Plane> planes{Plane{Vec3::UnitZ(), 5.0}, Plane{Vec3::UnitX(), 10.0}};
  const auto cut = union_cut(block, planes, -1, {5, 5, 0}, 30.0);
  expect_union(cut, 2000.0, {1000.0});
  // No face of the union lies inside the box: the caps the two cells shared are gone.
  for (auto f : cut->extracted.faces()) {
    Vec3 c = Vec3::Zero();
    for (auto v : cut->extracted.fv_range(f)) c += cut->extracted.point(v) / 3.0;
    const bool on_box = c.x() < 1e-9 || c.y() < 1e-9 || c.z() < 1e-9 || c.y() > 10 - 1e-9 || c.x() > 30 - 1e-9;
    const bool on_step = std::abs(c.x() - 10) < 1e-9 || std::abs(c.z() - 5) < 1e-9 || std::abs(c.z() - 10) < 1e-9;
    EXPECT_TRUE(on_box || on_step) << c.transpose();
    if (std::abs(c.z() - 5) < 1e-9) {
      EXPECT_GT(c.x(), 10.0);  // the step's tread, not the cap under the upright
    }
  }
  EXPECT_TRUE(check_printable(cut->extracted, Plane{Vec3::UnitZ(), 0.0}, 150.0).printable);
}

TEST(UnionCut, EachSubPartIsTheComponentHoldingTheAnchor) {
  // An arch on its two feet, from the left foot: below z = 5 that is the left foot alone (the right
  // foot is another component), left of x = 5 a strip up through the bridge. The rest, the right
  // leg with the bridge and the left leg's inner upper half, is one piece.
  const Mesh arch = extruded_bitmap({"###", "# #"}, 10, 10);
  const std::vector<Plane> planes{Plane{Vec3::UnitZ(), 5.0}, Plane{Vec3::UnitX(), 5.0}};
  expect_union(union_cut(arch, planes, -1, {5, 5, 0}, 30.0), 500.0 + 1000.0 - 250.0, {3750.0});
  // Above the planes instead (side +1), from the bridge's top right corner: the bridge and legs
  // right of x = 5 and everything above z = 5; the rest is the left foot's outer lower quarter.
  expect_union(union_cut(arch, planes, +1, {30, 5, 20}, 30.0), 5000.0 - 250.0, {250.0});
}

// A shared model and three planes through its box's centre: the later ones cross several cells.
struct ModelAndPlanes {
  Mesh model;
  BoundingBox box;
  std::vector<Plane> planes;
};

ModelAndPlanes octopus_and_three_planes() {
  ModelAndPlanes m{load_mesh(test::shared_path("models/paper/octopus.obj")).mesh, {}, {}};
  m.box = bounding_box(m.model);
  const Vec3 centre = 0.5 * (m.box.min + m.box.max);
  m.planes = {Plane::through_point(Vec3(0, 0, 1), centre), Plane::through_point(Vec3(1, 0.2, 0).normalized(), centre),
              Plane::through_point(Vec3(0.1, 1, 0.3).normalized(), centre)};
  return m;
}

TEST(UnionCut, CellsCutSideBySideGiveTheSameUnion) {
  // A pool with a free core cuts the cells a plane crosses side by side. The union and the rest
  // are the same meshes, point for point.
  const auto [model, box, planes] = octopus_and_three_planes();
  const double length = box.diagonal();
  const auto alone = union_cut(model, planes, -1, box.min, length);
  TaskPool pool(2);
  const TaskPool::Searching one(&pool);  // one search of two: the worker helps
  const auto side_by_side = union_cut(model, planes, -1, box.min, length, &pool);
  ASSERT_TRUE(alone.has_value());
  ASSERT_TRUE(side_by_side.has_value());
  test::expect_same_mesh(alone->extracted, side_by_side->extracted);
  test::expect_same_meshes(alone->rest, side_by_side->rest);
}

TEST(UnionCut, CellsLeftUnbuiltGiveTheSameUnionAndCells) {
  // The union trials' cut: cells on the sub-parts' side of no plane leave their far piece unbuilt.
  // Without the rest the union is the same; once built, the cells are those of a full cut, and so
  // is the union with its rest.
  const auto [model, box, planes] = octopus_and_three_planes();
  const double length = box.diagonal();
  for (const int side : {-1, +1}) {
    SCOPED_TRACE(side);
    const Vec3 anchor = side < 0 ? box.min : box.max;
    std::optional<CellComplex> full = CellComplex(model), trial = CellComplex(model);
    bool left_unbuilt = false;
    for (const Plane& plane : planes) {
      full = full->cut(plane);
      trial = trial->cut(plane, nullptr, side);
      ASSERT_TRUE(full && trial);
      for (const auto& cell : trial->cells()) left_unbuilt = left_unbuilt || !cell.mesh;
      const auto full_union = full->unite(side, anchor, length, /*with_rest=*/false);
      const auto trial_union = trial->unite(side, anchor, length, /*with_rest=*/false);
      ASSERT_EQ(full_union.has_value(), trial_union.has_value());
      if (full_union) test::expect_same_mesh(full_union->extracted, trial_union->extracted);
      EXPECT_THROW(trial->unite(side, anchor, length, /*with_rest=*/true), std::logic_error);
      ASSERT_TRUE(trial->build_cells());
      ASSERT_EQ(trial->cells().size(), full->cells().size());
      for (std::size_t c = 0; c < full->cells().size(); ++c) {
        EXPECT_EQ(trial->cells()[c].sides, full->cells()[c].sides);
        test::expect_same_mesh(*trial->cells()[c].mesh, *full->cells()[c].mesh);
      }
    }
    EXPECT_TRUE(left_unbuilt);
    const auto full_union = full->unite(side, anchor, length, /*with_rest=*/true);
    const auto trial_union = trial->unite(side, anchor, length, /*with_rest=*/true);
    ASSERT_TRUE(full_union && trial_union);
    test::expect_same_mesh(full_union->extracted, trial_union->extracted);
    test::expect_same_meshes(full_union->rest, trial_union->rest);
  }
}

TEST(UnionCut, NothingWhenNoSubPartIsLeft) {
  // Both planes leave the whole block on their normal side: below them there is nothing to take.
  const Mesh block = box(30, 10, 10);
  const std::vector<Plane> planes{Plane{Vec3::UnitZ(), -1.0}, Plane{Vec3::UnitX(), -2.0}};
  EXPECT_FALSE(union_cut(block, planes, -1, {5, 5, 0}, 30.0).has_value());
}

TEST(UnionCut, SurfaceDistanceSkipsOnlyTrianglesThatCannotBeNearer) {
  // Against every triangle measured, for points on, inside, near and far from the octopus: the same
  // distance to the last bit, and under a limit, the same where it is within the limit.
  const Mesh model = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  const BoundingBox box = bounding_box(model);
  Rng rng(3);
  std::uniform_real_distribution<double> unit(-0.2, 1.2);
  int within = 0;
  for (int i = 0; i < 200; ++i) {
    Vec3 p = box.min + Vec3(unit(rng), unit(rng), unit(rng)).cwiseProduct(box.extent());
    if (i % 4 == 0) p = model.point(Mesh::VertexHandle(i * 7 % static_cast<int>(model.n_vertices())));
    double every = std::numeric_limits<double>::infinity();
    for (auto f : model.faces()) {
      const auto [a, b, c] = triangle_corners(model, f);
      every = std::min(every, point_triangle_distance_squared(p, a, b, c));
    }
    EXPECT_EQ(surface_distance_squared(p, model), every);
    const double limit2 = 0.01 * box.diagonal() * box.diagonal();
    const double limited = surface_distance_squared(p, model, limit2);
    if (every <= limit2) {
      EXPECT_EQ(limited, every);
      ++within;
    } else {
      EXPECT_GT(limited, limit2);
    }
  }
  EXPECT_GT(within, 50);
}

TEST(UnionCut, SoupsHaveTheNeedlesTheirGluedMeshesHave) {
  // Base extraction tests a union's triangles for needles before gluing them. A plane passing just
  // beyond the snapping distance of a vertex leaves needles; the soup's test must find them where
  // the glued meshes' test does, and only there.
  Mesh model = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  scale_uniform(model, 150.0 / bounding_box(model).extent().maxCoeff());
  const BoundingBox box = bounding_box(model);
  const double snap = 1e-6 * box.diagonal();
  const Plane first = Plane::through_point(Vec3::UnitZ(), 0.5 * (box.min + box.max));
  const Vec3 n = Vec3(0.3, 0.5, 0.8).normalized();
  int needles = 0, compared = 0;
  for (int v = 0; v < static_cast<int>(model.n_vertices()); v += 97) {
    const Vec3 p = model.point(Mesh::VertexHandle(v));
    for (double beyond : {2.0 * snap, 50.0 * snap}) {
      const std::optional<CellComplex> complex = CellComplex(model).cut(first)->cut(Plane::through_point(n, p - beyond * n));
      if (!complex) continue;
      const WeldedCells welded(*complex);
      std::vector<char> below(complex->cells().size());
      for (std::size_t c = 0; c < below.size(); ++c) below[c] = complex->cells()[c].sides[0] < 0;
      const auto soup = welded.soup(below, 1);
      std::vector<Mesh> glued;
      try {
        glued = welded.glue(soup);
      } catch (const InvalidMesh&) {
        continue;
      }
      for (const Plane& plane : complex->planes()) {
        const bool in_soup = welded.has_needle_at(soup, std::span(&plane, 1), 150.0);
        EXPECT_EQ(in_soup, has_needle_at(glued, plane, 150.0));
        needles += in_soup;
        ++compared;
      }
    }
  }
  EXPECT_GT(needles, 0);
  EXPECT_GT(compared - needles, 0);
}

// Every part of a result: closed (volume positive), in print pose (on z = 0, build direction +z),
// printable there, fitting the bed, and the volumes adding up to the input's.
void expect_valid_partition(const Mesh& input, const PartitionResult& result, double theta, const BuildVolume& bed,
                            const PrintabilityTolerance& tolerance = {}) {
  ASSERT_TRUE(result.found());
  double total = 0.0;
  for (const auto& part : result.parts) {
    const BoundingBox box = bounding_box(part.mesh);
    EXPECT_NEAR(box.min.z(), 0.0, 1e-6);
    EXPECT_TRUE(check_printable(part.mesh, Plane{Vec3::UnitZ(), 0.0}, theta, tolerance).printable);
    EXPECT_TRUE(fits_build_volume(part.mesh, bed));
    const Eigen::Matrix3d r = part.to_print.topLeftCorner<3, 3>();
    EXPECT_NEAR((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-9);
    EXPECT_NEAR((r * part.build_direction - Vec3::UnitZ()).norm(), 0.0, 1e-9);
    EXPECT_GT(part.volume, 0.0);
    total += part.volume;
  }
  EXPECT_NEAR(total, signed_volume(input), 1e-6 * signed_volume(input));
}

// partition_mesh at `theta` within `budget` cuts (0: the default), on `threads` (0: every hardware
// thread) and `bed`, its result checked as above.
PartitionResult checked_partition(const Mesh& input, double theta, int budget, int threads = 0,
                                  const BuildVolume& bed = {}) {
  PartitionOptions options;
  options.theta_crit_deg = theta;
  options.cut_budget = budget;
  options.threads = threads;
  options.bed = bed;
  PartitionResult result = partition_mesh(input, options);
  expect_valid_partition(input, result, theta, options.bed);
  return result;
}

TEST(Partition, APrintableBoxStaysWhole) {
  const Mesh cube = box(20, 30, 40);
  const PartitionResult result = checked_partition(cube, 135, 0);
  EXPECT_EQ(result.parts.size(), 1u);
  EXPECT_EQ(result.cuts, 0);
}

TEST(Partition, AJackIsCutIntoPrintableParts) {
  const Mesh j = test::jack(50);
  PartitionOptions options;
  options.theta_crit_deg = 135;
  options.cut_budget = 200;
  options.threads = 2;
  const PartitionResult result = partition_mesh(j, options);
  expect_valid_partition(j, result, 135, options.bed);
  // Whole, it prints only along a body diagonal, balanced on the corners of three bar ends, which
  // the direction search does not try and the merges must not bring back.
  EXPECT_GE(result.parts.size(), 2u);
  EXPECT_LE(result.parts.size(), 4u);
}

TEST(Partition, AnLPrintsWholeLyingOnItsSide) {
  // Standing, the arm overhangs; lying on its side the profile is on the bed and every wall is
  // vertical: one part, built along the extrusion axis.
  const Mesh ell = extruded_bitmap({"###", "#  ", "#  "}, 10, 10);
  const PartitionResult result = checked_partition(ell, 150, 100);
  ASSERT_EQ(result.parts.size(), 1u);
  EXPECT_NEAR(std::abs(result.parts[0].build_direction.y()), 1.0, 1e-9);
  EXPECT_EQ(result.cuts, 0);
}

TEST(Partition, ASpoolIsCutThroughItsAxle) {
  // Two 3x3 discs joined by a one-cell axle. Upright, the top disc overhangs; on a side, the axle
  // and half of each disc hang over nothing. Cut through the axle, each half prints on its disc.
  std::vector<std::array<int, 3>> cells{{1, 1, 1}};
  for (int k : {0, 2}) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) cells.push_back({i, j, k});
    }
  }
  const Mesh spool = test::voxel_solid(cells, 10);
  const PartitionResult result = checked_partition(spool, 150, 200);
  ASSERT_EQ(result.parts.size(), 2u);
  EXPECT_LT(result.cuts, 200);  // two parts is the fewest possible: the search stops
  for (const auto& part : result.parts) {
    EXPECT_GT(part.volume, 9000.0 - 1.0);  // a disc and some of the axle
    EXPECT_LT(part.volume, 10000.0 + 1.0);
  }
}

TEST(Partition, IsDeterministicForASeedAndThreadCount) {
  const Mesh j = test::jack(50);
  PartitionOptions options;
  options.theta_crit_deg = 150;
  options.cut_budget = 100;
  options.threads = 2;
  options.seed = 42;
  const PartitionResult a = partition_mesh(j, options);
  const PartitionResult b = partition_mesh(j, options);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  EXPECT_EQ(a.cuts, b.cuts);
  for (std::size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].mesh.n_faces(), b.parts[i].mesh.n_faces());
    EXPECT_DOUBLE_EQ(a.parts[i].volume, b.parts[i].volume);
  }
}

TEST(Partition, CutsAPartTooLargeForTheBed) {
  const Mesh bar = box(400, 20, 20);  // longer than the build volume's diagonal (387 mm)
  const PartitionResult result = checked_partition(bar, 150, 200);
  EXPECT_GE(result.parts.size(), 2u);
}

TEST(Partition, ABarLongerThanTheBedPrintsWholeAcrossItsDiagonal) {
  // 300 mm along x, on a bed 250 × 210 and too low (30 mm) to stand it up or tilt it: it fits only
  // turned about 39° (245.7 × 204.3 mm), a turn neither the bar's sides nor a quarter turn give.
  // It was cut in two before.
  const Mesh bar = box(300, 20, 20);
  const PartitionResult result = checked_partition(bar, 150, 200, 0, BuildVolume{250, 210, 30});
  ASSERT_EQ(result.parts.size(), 1u);
  EXPECT_EQ(result.cuts, 0);
}

TEST(Partition, TheProgressCallbackCancels) {
  const Mesh j = test::jack(50);
  PartitionOptions options;
  options.theta_crit_deg = 135;
  options.cut_budget = 100000;
  options.progress = [](double, std::string_view) { return false; };
  EXPECT_THROW(partition_mesh(j, options), Cancelled);
}

TEST(PostProcess, RestingAreaIsEveryFaceOnTheBedSummedInOrder) {
  // For a CAD part's flat regions and for tilted directions, alone and through one probe: the faces
  // with every corner within the tolerance of the lowest point, their areas summed in face order,
  // to the last bit.
  const Mesh part = load_mesh(test::shared_path("models/cad/casting.obj")).mesh;
  const double eps = 1e-6 * bounding_box(part).diagonal();
  std::vector<Vec3> directions;
  for (const RestingCandidate& region : resting_candidates(part, 0.0)) directions.push_back(region.direction);
  directions.resize(std::min<std::size_t>(directions.size(), 40));
  for (const Vec3& tilted : {Vec3(0.3, -0.2, 1.0), Vec3(1, 1, 1), Vec3(-0.7, 0.1, -0.2)}) directions.push_back(tilted);
  int flat = 0;
  RestingAreaProbe probe(part);  // one probe asked every direction in turn: the same, bit for bit
  for (const Vec3& direction : directions) {
    const Vec3 d = direction.normalized();
    double lowest = std::numeric_limits<double>::infinity();
    for (auto v : part.vertices()) lowest = std::min(lowest, d.dot(part.point(v)));
    double every = 0.0;
    for (auto f : part.faces()) {
      bool on_bed = true;
      for (auto v : part.fv_range(f)) on_bed = on_bed && d.dot(part.point(v)) <= lowest + eps;
      if (on_bed) every += face_area(part, f);
    }
    EXPECT_EQ(resting_area(part, direction), every);
    EXPECT_EQ(probe(direction), every);
    flat += every > 0.0;
  }
  EXPECT_GT(flat, 5);
}

// A leaf as the search may leave it: printable, but standing on a corner.
TEST(PostProcess, APartOnACornerIsStoodOnItsBroadestFace) {
  auto leaf = std::make_shared<Node>();
  leaf->mesh = box(20, 10, 5);
  const Vec3 corner_down = Vec3(1, 1, 1).normalized();  // its lowest faces lean 54.7° out: fine at 135°
  leaf->build_direction = corner_down;
  SearchSettings settings;
  settings.ctx = procedure_context(135, 20);
  ASSERT_TRUE(check_printable(leaf->mesh, bed_plane(leaf->mesh, corner_down), 135).printable);
  EXPECT_DOUBLE_EQ(resting_area(leaf->mesh, corner_down), 0.0);
  int cuts = 0;
  const std::vector<NodePtr> settled = post_process({{leaf}, 1}, settings, 2.0, cuts);
  ASSERT_EQ(settled.size(), 1u);
  EXPECT_NEAR(resting_area(settled[0]->mesh, *settled[0]->build_direction), 200.0, 1e-9);
  EXPECT_NEAR(std::abs(settled[0]->build_direction->z()), 1.0, 1e-12);
}

// A column under a slab with a knob on its far end, cut across the column (z = 5), then the rest
// across the slab (x = 15): the foot, and the left and right pieces of the upper part.
struct GammaCuts {
  SearchSettings settings;
  Mesh gamma;
  NodePtr foot, upper, left, right;
};

GammaCuts gamma_cuts() {
  GammaCuts g;
  g.gamma = extruded_bitmap({"  #", "###", "#  "}, 10, 10);
  g.settings.ctx = procedure_context(150, 30);
  auto root = std::make_shared<Node>();
  root->mesh = g.gamma;
  auto child = [&](Mesh mesh, const NodePtr& parent, const Plane& cut, int cut_id, std::optional<Vec3> direction) {
    auto node = std::make_shared<Node>();
    node->mesh = std::move(mesh);
    node->parent = parent;
    node->cut = cut;
    node->cut_id = cut_id;
    node->sibling_count = 2;
    if (direction) {
      EXPECT_TRUE(printable_from(node->mesh, *direction, g.settings));
      node->build_direction = direction;
    }
    return node;
  };
  const Plane across_column{Vec3::UnitZ(), 5.0}, across_slab{Vec3::UnitX(), 15.0};
  CutResult first = plane_cut(g.gamma, across_column);
  EXPECT_EQ(first.below.size(), 1u);
  EXPECT_EQ(first.above.size(), 1u);
  g.foot = child(first.below.at(0), root, across_column, 0, Vec3::UnitZ());
  g.upper = child(first.above.at(0), root, across_column, 0, std::nullopt);
  CutResult second = plane_cut(g.upper->mesh, across_slab);
  EXPECT_EQ(second.below.size(), 1u);
  EXPECT_EQ(second.above.size(), 1u);
  g.left = child(second.below.at(0), g.upper, across_slab, 1, -Vec3::UnitZ());
  g.right = child(second.above.at(0), g.upper, across_slab, 1, Vec3::UnitZ());
  return g;
}

// The foot and the left piece are no siblings, yet they interface and their union prints upside
// down; the two pieces of the second cut do not print as one on a bed too small for the upper
// part to stand on an end, nor does the whole, so the sibling merge finds nothing. Foot and left
// merge, and then the rest would be the whole input again.
TEST(MergeInterfacingParts, MergesPartsOfDifferentCutsThatPrintTogether) {
  GammaCuts g = gamma_cuts();
  g.settings.bed = BuildVolume{20, 20, 30};
  EXPECT_FALSE(printable_direction(g.upper->mesh, {}, g.settings));
  for (const Vec3& d : std::array<Vec3, 2>{Vec3::UnitZ(), -Vec3::UnitZ()}) {
    EXPECT_FALSE(printable_from(g.gamma, d, g.settings));
  }

  const std::vector<NodePtr> merged = merge_interfacing_parts({g.foot, g.left, g.right}, g.settings);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[1], g.right);
  const Mesh& united = merged[0]->mesh;
  test::expect_closed_part(united);
  EXPECT_NEAR(signed_volume(united), signed_volume(g.foot->mesh) + signed_volume(g.left->mesh), 1e-9);
  const BoundingBox b = bounding_box(united);
  EXPECT_NEAR(b.max.x(), 15.0, 1e-9);
  EXPECT_NEAR(b.min.z(), 0.0, 1e-9);
  EXPECT_NEAR(b.max.z(), 20.0, 1e-9);
  ASSERT_TRUE(merged[0]->build_direction);
  EXPECT_TRUE(merged[0]->build_direction->isApprox(-Vec3::UnitZ()));
  EXPECT_TRUE(printable_from(united, -Vec3::UnitZ(), g.settings));
  EXPECT_FALSE(merged[0]->parent);
}

// Left and right print as one (the upper part, a prism) only standing on an end of the extrusion:
// from neither of their own directions. Tried first, they merge in the direction the merge finds
// itself; the foot then stays apart (with it, the whole input again).
TEST(MergeInterfacingParts, MergesAPairThatPrintsOnlyFromAnotherDirection) {
  const GammaCuts g = gamma_cuts();
  for (const Vec3& d : {*g.left->build_direction, *g.right->build_direction}) {
    EXPECT_FALSE(printable_from(g.upper->mesh, d, g.settings));
  }

  const std::vector<NodePtr> merged = merge_interfacing_parts({g.left, g.right, g.foot}, g.settings);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[1], g.foot);
  test::expect_closed_part(merged[0]->mesh);
  EXPECT_NEAR(signed_volume(merged[0]->mesh), signed_volume(g.upper->mesh), 1e-9);
  ASSERT_TRUE(merged[0]->build_direction);
  EXPECT_TRUE(printable_from(merged[0]->mesh, *merged[0]->build_direction, g.settings));
  EXPECT_NEAR(std::abs(merged[0]->build_direction->y()), 1.0, 1e-9);
}

// Four leaves in a row, A B C D: B with C, A with B and C with D print as one, no three of them
// do. Merging the first pair that merges (B with C) leaves three parts; the fewest groups are two.
TEST(FewestGroups, FindsTheCoverThatMergingPairByPairBlocks) {
  const LeafSet a = 1, b = 2, c = 4, d = 8;
  const std::vector<LeafSet> groups{a, b, c, d, b | c, a | b, c | d};
  std::vector<std::size_t> chosen = fewest_groups(groups, a | b | c | d);
  std::sort(chosen.begin(), chosen.end());
  EXPECT_EQ(chosen, (std::vector<std::size_t>{5, 6}));
}

TEST(FewestGroups, TiesGoToTheCoverMetFirstAndNoCoverGivesNone) {
  const LeafSet a = 1, b = 2, c = 4;
  // {a, b} + {c} and {a} + {b, c}: both two parts; a's first group is a alone.
  EXPECT_EQ(fewest_groups(std::vector<LeafSet>{a, b, c, a | b, b | c}, a | b | c),
            (std::vector<std::size_t>{0, 4}));
  EXPECT_EQ(fewest_groups(std::vector<LeafSet>{a, b, c}, a | b | c), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_TRUE(fewest_groups(std::vector<LeafSet>{a, b | c | 8}, a | b | c).empty());
}

// A slab 260 × 200 × 30 mm prints from any face, but on a bed of 250 × 210 mm and 270 mm high it fits
// only standing on one of its 200 × 30 mm ends: not on the faces the direction search tries first.
TEST(PrintableDirection, FindsThePoseThatFitsWhenTheFirstPrintableOneDoesNot) {
  const Mesh slab = box(260, 200, 30);
  SearchSettings settings;
  settings.ctx = procedure_context(150, 260);
  settings.bed = BuildVolume{250, 210, 270};
  const auto d = printable_direction(slab, {}, settings);
  ASSERT_TRUE(d);
  // Lying flat, as first tried, it fits in no turn; standing on a side or an end, it does (on its
  // long side, turned across the bed's diagonal).
  EXPECT_NEAR(d->z(), 0.0, 1e-9);
  EXPECT_TRUE(printable_from(slab, *d, settings));

  settings.bed = BuildVolume{250, 210, 25};  // then in no pose: too low to stand, too wide to lie
  EXPECT_FALSE(printable_direction(slab, {}, settings));
}

std::vector<Plane> slab_planes(const Mesh& mesh, const Vec3& direction, const BuildVolume& bed) {
  std::vector<Plane> planes;
  for (const CutProposal& cut : slab_cuts(mesh, direction, bed)) {
    EXPECT_NEAR(cut.plane.signed_distance(cut.anchor), 0.0, 1e-9);
    planes.push_back(cut.plane);
  }
  return planes;
}

// Build directions a hair off straight down (as the direction search finds them) still pose a part
// by a rotation, which takes the direction to +z.
TEST(PrintPose, IsARotationForADirectionAlmostStraightDown) {
  const Mesh cube = box(10, 10, 10);
  for (const Vec3& d : {Vec3(5.94e-6, 5.93e-6, -1.0), Vec3(1e-9, 0, -1.0), Vec3(0, 0, -1.0), Vec3(1e-7, -2e-7, 1.0)}) {
    const Eigen::Matrix4d pose = print_pose(cube, d, BuildVolume{});
    const Eigen::Matrix3d r = pose.topLeftCorner<3, 3>();
    EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12) << d.transpose();
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12) << d.transpose();
    // Within 1.4e-6 rad of straight down, Eigen takes a direction as straight down.
    EXPECT_LT((r * d.normalized() - Vec3::UnitZ()).norm(), 1e-8) << d.transpose();
  }
}

TEST(PrintPose, TurnsTheFootprintAsFarAsItTakesToFitTheBed) {
  const Mesh bar = box(300, 20, 20);
  const BuildVolume bed{250, 210, 30};
  const Eigen::Matrix4d pose = print_pose(bar, Vec3::UnitZ(), bed);
  Mesh posed = bar;
  transform(posed, pose.topLeftCorner<3, 3>(), pose.topRightCorner<3, 1>());
  EXPECT_TRUE(fits_build_volume(posed, bed));
  EXPECT_NEAR(bounding_box(posed).min.norm(), 0.0, 1e-9);
  EXPECT_NEAR((pose.topLeftCorner<3, 3>() * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 0.0, 1e-12);  // about z only
  // The turn leaves the most room: as much across the bed as along it, within a half degree's step.
  const Vec3 e = bounding_box(posed).extent();
  EXPECT_NEAR(bed.x - e.x(), bed.y - e.y(), 2.0) << e.transpose();

  // No turn fits a footprint wider than the bed's diagonal allows, nor does any turn come into it
  // where the part fits as it is.
  EXPECT_FALSE(partition::turn_to_fit(box(400, 20, 20), Eigen::Matrix3d::Identity(), bed));
  const Eigen::Matrix4d as_is = print_pose(box(200, 20, 20), Vec3::UnitZ(), bed);
  const Eigen::Matrix3d unturned = as_is.topLeftCorner<3, 3>();
  EXPECT_TRUE(unturned.isIdentity(1e-12)) << unturned;
}

// The planes are all across `axis`, at these offsets along it (in any order, either normal).
void expect_offsets_along(const std::vector<Plane>& planes, const Vec3& axis, std::vector<double> expected) {
  std::vector<double> offsets;
  for (const Plane& p : planes) {
    EXPECT_NEAR(std::abs(p.normal.dot(axis)), 1.0, 1e-9);
    offsets.push_back(p.offset * p.normal.dot(axis));
  }
  std::sort(offsets.begin(), offsets.end());
  ASSERT_EQ(offsets.size(), expected.size());
  for (std::size_t i = 0; i < offsets.size(); ++i) EXPECT_NEAR(offsets[i], expected[i], 1e-9);
}

// A box posed on the 250 × 210 × 210 bed is cut into the fewest equal slabs that fit across the
// axis it overshoots most.
TEST(SlabCuts, CutTheFewestEqualSlabsThatFit) {
  // 300 mm on its 250 mm axis: halved.
  expect_offsets_along(slab_planes(box(300, 100, 50), Vec3::UnitZ(), BuildVolume{}), Vec3::UnitX(), {150});
  // 600 mm: three slabs of 200, where halving twice would make four.
  expect_offsets_along(slab_planes(box(600, 100, 50), Vec3::UnitZ(), BuildVolume{}), Vec3::UnitX(), {200, 400});
  // 500 mm is two bed lengths exactly: two slabs, not three.
  expect_offsets_along(slab_planes(box(500, 100, 50), Vec3::UnitZ(), BuildVolume{}), Vec3::UnitX(), {250});
  // 500 mm across the 210 mm axis is halved too: each half turns to lie along the 250 mm one.
  expect_offsets_along(slab_planes(box(100, 500, 50), Vec3::UnitZ(), BuildVolume{}), Vec3::UnitY(), {250});
  // Standing on its end, 300 mm high against 210: cut across its height.
  expect_offsets_along(slab_planes(box(300, 100, 50), Vec3::UnitX(), BuildVolume{}), Vec3::UnitX(), {150});
  // On its end and 700 mm high: four slabs, none turns.
  expect_offsets_along(slab_planes(box(700, 100, 50), Vec3::UnitX(), BuildVolume{}), Vec3::UnitX(),
                       {175, 350, 525});
}

// A 300 mm cube prints from any face but fits the 250 × 210 × 210 bed in no pose; the search's own
// procedures leave it whole (its faces are bases it prints from entirely) and random planes
// seldom make every piece small enough. Slab cuts make eight parts that fit.
TEST(Partition, ACubeTooLargeForTheBedIsCutIntoPartsThatFit) {
  const Mesh cube = box(300, 300, 300);
  SearchSettings settings;
  settings.ctx = procedure_context(150, 300);
  const NodePtr node = make_node(cube, std::nullopt, settings);
  EXPECT_FALSE(node->printable());
  ASSERT_TRUE(node->oversized_direction);
  EXPECT_TRUE(prints_from(cube, *node->oversized_direction, settings.ctx));
  const PartitionResult result = checked_partition(cube, 150, 100);
  EXPECT_EQ(result.parts.size(), 8u);
}

// A 600 × 500 × 40 mm slab lying flat prints in 6 parts: three slabs of 200 mm across its length,
// each halved across its 500 mm once turned along the bed's 250 mm. Halving what overshoots most
// made 8 (300 × 250 halves, each halved again across its 300 mm).
TEST(Partition, ASlabTooLargeForTheBedIsCutIntoTheFewestSlabs) {
  EXPECT_EQ(checked_partition(box(600, 500, 40), 150, 200, 1).parts.size(), 6u);
}

// On a bed of 80 mm every way the cube needs four pieces along each axis: 63 cuts, more than the
// search's 15 levels, so the slab cuts make them all in one step (each a cut of the whole model's
// share of the budget, 140 here).
TEST(Partition, ACubeManyTimesTheBedsSizeIsSlicedInOneStep) {
  EXPECT_EQ(checked_partition(box(300, 300, 300), 150, 200, 1, BuildVolume{80, 80, 80}).parts.size(), 64u);
}

// An I-beam too long to stand on end (240 mm against the bed's 100 mm height) prints in no
// direction at 135°: each flange overhangs one way or the other. Two parts do: cut through the
// stem under the upper flange. (On a bed 210 mm high, three of quartered_beam's four parts print
// together with the beam tilted 35° up from the bed, about 205 mm high; every tilt that spares
// their faces the overhang is over 118 mm high, so the low bed keeps them apart.)
Mesh i_beam() { return extruded_bitmap({"###", " # ", "###"}, 20, 240); }
constexpr BuildVolume kBeamBed{250, 210, 100};

SearchSettings strict_settings(double theta, const Mesh& model, int budget) {
  SearchSettings settings;
  settings.ctx = procedure_context(theta, bounding_box(model).longest_side());
  settings.ctx.tolerance.length_scale = bounding_box(model).diagonal();
  settings.params = table1_parameters(theta, budget);
  return settings;
}

// The I-beam's settings, strict at 135°, on kBeamBed.
SearchSettings beam_settings() {
  SearchSettings settings = strict_settings(135, i_beam(), 300);
  settings.bed = kBeamBed;
  return settings;
}

// A piece of the cut tree as the whole model's search may leave it: the I-beam in three slabs.
struct SlicedBeam {
  NodePtr model, beam;
  std::vector<NodePtr> leaves;
};
SlicedBeam sliced_beam(const SearchSettings& settings) {
  SlicedBeam t;
  t.model = make_node(box(10, 10, 10), std::nullopt, settings);  // stands for the input it came from
  auto beam = make_node(i_beam(), std::nullopt, settings);
  beam->parent = t.model;
  t.beam = beam;
  CutResult lower = plane_cut(beam->mesh, Plane{Vec3::UnitZ(), 20.0});
  CutResult upper = plane_cut(lower.above.at(0), Plane{Vec3::UnitZ(), 40.0});
  for (Mesh* slab : {&lower.below.at(0), &upper.below.at(0), &upper.above.at(0)}) {
    auto leaf = make_node(*slab, std::nullopt, settings);
    leaf->parent = t.beam;
    t.leaves.push_back(leaf);
  }
  return t;
}

TEST(SearchPiecesAgain, FindsThePiecesSplitIntoThreeOrMoreParts) {
  const SearchSettings settings = beam_settings();
  const SlicedBeam t = sliced_beam(settings);
  ASSERT_FALSE(t.beam->printable());
  for (const auto& leaf : t.leaves) ASSERT_TRUE(leaf->printable());
  const auto pieces = split_pieces(t.leaves);
  ASSERT_EQ(pieces.size(), 1u);  // the beam; never the input's own component
  EXPECT_EQ(pieces[0].first, t.beam);
  EXPECT_EQ(pieces[0].second, 3);
  EXPECT_TRUE(split_pieces({t.leaves[0], t.leaves[1]}).empty());
}

TEST(SearchPiecesAgain, ASearchOfThePieceAloneMakesItTwoParts) {
  const SearchSettings settings = beam_settings();
  const SlicedBeam t = sliced_beam(settings);
  PartitionOptions options;
  options.threads = 2;
  PartitionResult result;
  std::uint32_t stream = 0;
  const FoundPartition found =
      search_pieces_again({t.leaves, static_cast<int>(t.leaves.size())}, options, settings, 300, stream, result);
  const std::vector<NodePtr>& leaves = found.leaves;
  ASSERT_EQ(leaves.size(), 2u);
  EXPECT_EQ(found.parts, 2);
  double volume = 0.0;
  for (const auto& leaf : leaves) {
    EXPECT_TRUE(leaf->printable());
    volume += signed_volume(leaf->mesh);
  }
  EXPECT_NEAR(volume, signed_volume(i_beam()), 1e-6 * volume);
  EXPECT_GT(result.cuts, 0);
  EXPECT_LE(result.cuts, 300);
  EXPECT_GE(stream, 1u);
}

// The I-beam as an input piece in four parts of different cuts: cut under the upper flange, the
// lower part then cut under the stem and the flange in two halves (x = 30). No piece of the cut
// tree but the beam holds three of them.
struct QuarteredBeam {
  NodePtr beam;
  std::vector<NodePtr> leaves;  // lower flange, stem, left and right upper flange
};
QuarteredBeam quartered_beam(const SearchSettings& settings) {
  QuarteredBeam t;
  t.beam = make_node(i_beam(), std::nullopt, settings);
  auto leaf = [&](Mesh mesh, const NodePtr& parent, const Plane& cut, int cut_id) {
    auto node = make_node(mesh, std::nullopt, settings);
    node->parent = parent;
    node->cut = cut;
    node->cut_id = cut_id;
    node->sibling_count = 2;
    return node;
  };
  const Plane upper{Vec3::UnitZ(), 40.0}, lower{Vec3::UnitZ(), 20.0}, middle{Vec3::UnitX(), 30.0};
  CutResult first = plane_cut(t.beam->mesh, upper);
  const NodePtr below = leaf(first.below.at(0), t.beam, upper, 0);
  const NodePtr flange = leaf(first.above.at(0), t.beam, upper, 0);
  CutResult second = plane_cut(below->mesh, lower);
  CutResult third = plane_cut(flange->mesh, middle);
  t.leaves = {leaf(second.below.at(0), below, lower, 1), leaf(second.above.at(0), below, lower, 1),
              leaf(third.below.at(0), flange, middle, 2), leaf(third.above.at(0), flange, middle, 2)};
  return t;
}

TEST(FewestPartsFrom, OneForEachPieceThatPrintsTwoForEachThatDoesNot) {
  const SearchSettings settings = beam_settings();
  const NodePtr block = make_node(box(10, 10, 10), std::nullopt, settings);
  const NodePtr beam = make_node(i_beam(), std::nullopt, settings);
  ASSERT_TRUE(block->printable());
  ASSERT_FALSE(beam->printable());
  EXPECT_EQ(fewest_parts_from({}), 0u);
  EXPECT_EQ(fewest_parts_from({block}), 1u);
  EXPECT_EQ(fewest_parts_from({beam}), 2u);
  EXPECT_EQ(fewest_parts_from({block, beam, block}), 4u);
}

// A piece searched alone replaces its parts only with fewer, so its search goes no deeper than
// that many cuts; its leaves are not merged with the rest's there.
TEST(SearchAlone, DepthBoundKeepsToFewerParts) {
  SearchSettings settings = beam_settings();
  settings.count_merged_parts = true;
  ASSERT_EQ(settings.params.max_depth, 15);
  EXPECT_EQ(alone(settings, 3).params.max_depth, 1);
  EXPECT_EQ(alone(settings, 6).params.max_depth, 4);
  EXPECT_EQ(alone(settings, 40).params.max_depth, 15);
  EXPECT_FALSE(alone(settings, 3).count_merged_parts);
  EXPECT_EQ(alone(settings, 3).cut_budget, settings.cut_budget);
}

// Merges aside (count_merged_parts off), three parts that share caps are glued and searched as
// one piece: lower flange, stem and half the upper flange make two parts, so the beam three. Both
// groups of that kind are searched at once (two threads); the second, whose parts the first took,
// is left alone: the volumes add up to the beam's once.
TEST(SearchGroupsAgain, ThreePartsOfDifferentCutsSearchedAsOneMakeTwo) {
  const SearchSettings settings = beam_settings();
  ASSERT_FALSE(settings.count_merged_parts);
  const QuarteredBeam t = quartered_beam(settings);
  ASSERT_FALSE(t.beam->printable());
  for (const auto& leaf : t.leaves) ASSERT_TRUE(leaf->printable());
  ASSERT_TRUE(split_pieces(t.leaves).empty());
  PartitionOptions options;
  options.threads = 2;
  PartitionResult result;
  std::uint32_t stream = 0;
  const FoundPartition found = search_groups_again({t.leaves, 4}, options, settings, 300, stream, result);
  EXPECT_EQ(found.parts, 3);
  ASSERT_EQ(found.leaves.size(), 3u);
  double volume = 0.0;
  for (const auto& leaf : found.leaves) {
    test::expect_closed_part(leaf->mesh);
    EXPECT_TRUE(leaf->printable());
    EXPECT_EQ(input_piece_of(leaf), t.beam);
    volume += signed_volume(leaf->mesh);
  }
  EXPECT_NEAR(volume, signed_volume(i_beam()), 1e-6 * volume);
  EXPECT_GT(result.cuts, 0);
  EXPECT_LE(result.cuts, 300);
  EXPECT_GE(stream, 1u);

  // Three parts: their only group is the whole beam, which the search proper has had.
  PartitionResult again;
  const FoundPartition same = search_groups_again(found, options, settings, 300, stream, again);
  EXPECT_EQ(same.leaves, found.leaves);
  EXPECT_EQ(again.cuts, 0);
}

// The groups' and pieces' searches run side by side, one thread each; which ends first changes
// nothing: their results are taken in search order, and their random streams are numbered so.
TEST(SearchAlone, SideBySideSearchesGiveTheSameResultEveryTime) {
  const SearchSettings settings = beam_settings();
  PartitionOptions options;
  options.threads = 2;
  auto same = [](const FoundPartition& a, const FoundPartition& b) {
    ASSERT_EQ(a.parts, b.parts);
    ASSERT_EQ(a.leaves.size(), b.leaves.size());
    for (std::size_t i = 0; i < a.leaves.size(); ++i) {
      EXPECT_EQ(a.leaves[i]->mesh.n_faces(), b.leaves[i]->mesh.n_faces());
      EXPECT_DOUBLE_EQ(signed_volume(a.leaves[i]->mesh), signed_volume(b.leaves[i]->mesh));
    }
  };
  const QuarteredBeam quartered = quartered_beam(settings);
  const SlicedBeam sliced = sliced_beam(settings);
  std::vector<FoundPartition> groups, pieces;
  std::vector<int> group_cuts, piece_cuts;
  for (int run = 0; run < 3; ++run) {
    PartitionResult result;
    std::uint32_t stream = 0;
    groups.push_back(search_groups_again({quartered.leaves, 4}, options, settings, 300, stream, result));
    group_cuts.push_back(result.cuts);
    PartitionResult piece_result;
    stream = 0;
    pieces.push_back(search_pieces_again({sliced.leaves, 3}, options, settings, 300, stream, piece_result));
    piece_cuts.push_back(piece_result.cuts);
  }
  for (int run = 1; run < 3; ++run) {
    same(groups[0], groups[static_cast<std::size_t>(run)]);
    same(pieces[0], pieces[static_cast<std::size_t>(run)]);
    EXPECT_EQ(group_cuts[0], group_cuts[static_cast<std::size_t>(run)]);
    EXPECT_EQ(piece_cuts[0], piece_cuts[static_cast<std::size_t>(run)]);
  }
}

// A cancel asked for while the groups' searches run side by side stops them both, even searches
// that end before the first 200 ms poll, and reaches the caller; the stage names what was searched.
TEST(SearchAlone, ACancelStopsTheSearchesSideBySide) {
  const SearchSettings settings = beam_settings();
  const QuarteredBeam t = quartered_beam(settings);
  std::vector<std::string> stages;
  PartitionOptions options;
  options.threads = 2;
  options.progress = [&stages](double, std::string_view stage) {
    stages.emplace_back(stage);
    return false;
  };
  PartitionResult result;
  std::uint32_t stream = 0;
  EXPECT_THROW(search_groups_again({t.leaves, 4}, options, settings, 300, stream, result), Cancelled);
  ASSERT_FALSE(stages.empty());
  EXPECT_NE(stages.front().find("a group of 3 parts alone"), std::string::npos) << stages.front();
  EXPECT_LT(result.cuts, 300);

  // Without the cancel the same searches run to the end.
  options.progress = [](double, std::string_view) { return true; };
  PartitionResult finished;
  stream = 0;
  EXPECT_EQ(search_groups_again({t.leaves, 4}, options, settings, 300, stream, finished).parts, 3);
}

// A branch is searched only while a partition completed from its pieces could make fewer parts
// than the best found: a printable piece makes one part at least, an unprintable one two. Where
// merges are counted, a few parts over the best may still merge below it.
TEST(Search, ABranchIsSearchedOnlyWhileItMayMakeFewerParts) {
  const SearchSettings settings = beam_settings();
  const NodePtr prints = make_node(box(20, 20, 10), std::nullopt, settings);
  const NodePtr does_not = make_node(i_beam(), std::nullopt, settings);
  ASSERT_TRUE(prints->printable());
  ASSERT_FALSE(does_not->printable());
  const std::vector<NodePtr> pieces{prints, prints, does_not};  // four parts at least
  EXPECT_EQ(fewest_parts_from(pieces), 4u);
  EXPECT_TRUE(may_improve_on(pieces, 5, false));
  EXPECT_FALSE(may_improve_on(pieces, 4, false));
  EXPECT_FALSE(may_improve_on(pieces, 3, false));
  EXPECT_TRUE(may_improve_on(pieces, 4, true));
  EXPECT_TRUE(may_improve_on(pieces, 2, true));
  EXPECT_FALSE(may_improve_on(pieces, static_cast<int>(4 - kMergeSavings), true));
}

// Without restarts a thread's search ends where it backtracks out of depth 0, as the paper's does:
// the same search as the first of the restarting one (same random sequence), so it finds the same
// partitions up to there, and it leaves most of a large budget unspent.
// Octopus (150 mm) at 150° with the paper's tolerance takes more than two parts, so no search stops
// for having reached them.
Mesh octopus_150mm() {
  Mesh model = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  scale_uniform(model, 150.0 / bounding_box(model).extent().maxCoeff());
  return model;
}

SearchSettings paper_settings_150(const Mesh& model, int budget) {
  SearchSettings settings = strict_settings(150, model, budget);
  settings.ctx.tolerance = PrintabilityTolerance::paper(150);
  settings.ctx.tolerance.length_scale = bounding_box(model).diagonal();
  settings.cut_budget = budget;
  return settings;
}

TEST(Search, WithoutRestartsEndsWithTheFirstSearch) {
  const Mesh model = octopus_150mm();
  SearchSettings settings = paper_settings_150(model, 300);
  auto outcome = [&](bool restart) {
    settings.restart = restart;
    Rng rng(7);
    SearchMonitor monitor;
    return run_search({make_node(model, std::nullopt, settings)}, settings, rng, monitor);
  };
  const SearchOutcome once = outcome(false), restarting = outcome(true);
  ASSERT_FALSE(once.improvements.empty());
  EXPECT_LT(once.cuts, 300);
  EXPECT_GT(restarting.cuts, once.cuts);
  ASSERT_GE(restarting.improvements.size(), once.improvements.size());
  for (std::size_t i = 0; i < once.improvements.size(); ++i) {
    EXPECT_EQ(once.improvements[i].found_at_cut, restarting.improvements[i].found_at_cut);
    EXPECT_EQ(once.improvements[i].partition.parts, restarting.improvements[i].partition.parts);
  }
}

// Counting merges, the search keeps partitions by the parts §4.5's merges leave: each improvement's
// count is what merged_leaves makes of its leaves, some of them merge, and post-processing writes
// as many parts as the search counted.
TEST(Search, CountsThePartsThatMergesLeave) {
  const Mesh model = octopus_150mm();
  SearchSettings settings = paper_settings_150(model, 300);
  settings.count_merged_parts = true;
  Rng rng(7);
  SearchMonitor monitor;
  const SearchOutcome outcome = run_search({make_node(model, std::nullopt, settings)}, settings, rng, monitor);
  ASSERT_FALSE(outcome.improvements.empty());
  bool merged_some = false;
  std::size_t previous = std::numeric_limits<std::size_t>::max();
  for (const auto& improvement : outcome.improvements) {
    const FoundPartition& found = improvement.partition;
    const auto parts = static_cast<std::size_t>(found.parts);
    EXPECT_LT(parts, previous);
    previous = parts;
    const std::vector<NodePtr> merged = merged_leaves(found.leaves, settings);
    EXPECT_EQ(parts, merged.size());
    if (parts < found.leaves.size()) {
      // The partition keeps the merge it was counted by, and that is the merge made afresh.
      merged_some = true;
      ASSERT_TRUE(found.merge);
      EXPECT_EQ(found.merge->of, found.leaves);
      ASSERT_EQ(found.merge->parts.size(), merged.size());
      for (std::size_t i = 0; i < merged.size(); ++i) {
        test::expect_same_mesh(found.merge->parts[i]->mesh, merged[i]->mesh);
        EXPECT_EQ(found.merge->parts[i]->build_direction, merged[i]->build_direction);
      }
    }
  }
  EXPECT_TRUE(merged_some);
  // Post-processing from the merge the search kept writes what it writes from the leaves alone.
  int cuts = 0, cuts_afresh = 0;
  const FoundPartition& best = outcome.improvements.back().partition;
  const auto written = post_process(best, settings, 2.0, cuts);
  const auto written_afresh = post_process({best.leaves, best.parts}, settings, 2.0, cuts_afresh);
  EXPECT_EQ(written.size(), previous);
  ASSERT_EQ(written.size(), written_afresh.size());
  EXPECT_EQ(cuts, cuts_afresh);
  for (std::size_t i = 0; i < written.size(); ++i) {
    EXPECT_TRUE(written[i]->printable());
    test::expect_same_mesh(written[i]->mesh, written_afresh[i]->mesh);
    EXPECT_EQ(written[i]->build_direction, written_afresh[i]->build_direction);
  }
}

// The search's phases (the whole model, its pieces alone, the whole again with what is left) share
// one budget. These models mostly reach their fewest parts early; the pieces' own searches are held
// to their share in SearchPiecesAgain.ASearchOfThePieceAloneMakesItTwoParts.
TEST(Partition, SpendsAtMostItsCutBudget) {
  PartitionOptions options;
  options.theta_crit_deg = 135;
  options.cut_budget = 40;
  options.post_process = false;  // its retraction cuts come on top
  for (const Mesh& model : {test::jack(50), i_beam(), test::torus(30, 8, 32, 16)}) {
    for (int threads : {1, 2}) {
      options.threads = threads;
      const PartitionResult result = partition_mesh(model, options);
      EXPECT_TRUE(result.found());
      EXPECT_LE(result.cuts, 40) << threads << " threads";
    }
  }
}

// A double cone of 45° flanks prints only standing on a tip, whole. With the rule, the partition
// cuts the lower tip off where the section is thick: the rest stands on the cap, the tip (turned
// over) on its own, and every part has a first layer within the trim.
TEST(PartitionFirstLayer, ADoubleConeOnItsTipIsCutForAFirstLayer) {
  const Mesh spinning_top = test::bicone(10, 10, 10, 64);
  PartitionOptions options;
  options.theta_crit_deg = 150;
  options.cut_budget = 50;
  options.threads = 1;
  const PartitionResult whole = partition_mesh(spinning_top, options);
  ASSERT_EQ(whole.parts.size(), 1u);
  EXPECT_LT(whole.parts[0].base_area, 1e-9);

  options.first_layer.min_thickness = 3.0;  // a 3 mm radius: out of reach of the 2 mm trim
  const PartitionResult cut = partition_mesh(spinning_top, options);
  expect_valid_partition(spinning_top, cut, 150, options.bed);
  ASSERT_EQ(cut.parts.size(), 2u);
  for (const PartitionPart& part : cut.parts) {
    const auto trim = first_layer_trim(part.mesh, options.first_layer);
    ASSERT_TRUE(trim);
    EXPECT_EQ(*trim, 0.0);  // both stand on the cap
    EXPECT_GT(part.base_area, 28.0);  // at least the 3 mm-radius disc
  }
  EXPECT_GT(cut.cuts, whole.cuts);
}

TEST(Partition, TheNoPartitionMessageNamesBothSearchesOfTheRidgeFallback) {
  PartitionResult result;
  result.cuts = 3000;
  EXPECT_EQ(no_partition_message("knot.obj", 135, result),
            "no support-free partition of knot.obj at theta 135 found within 3000 cuts");
  result.cuts = 6000;
  result.ridge_fallback_cuts = 3000;
  EXPECT_EQ(no_partition_message("knot.obj", 137.5, result),
            "no support-free partition of knot.obj at theta 137.5 found within 6000 cuts (3000 judging ridges, then "
            "3000 judging faces and vertices only)");
}

TEST(Partition, Table1ParametersFollowThetaAndBudget) {
  const SearchParameters p135 = table1_parameters(135, 3000);
  EXPECT_DOUBLE_EQ(p135.p_call, 0.985);
  EXPECT_DOUBLE_EQ(p135.p_t_junction, 0.2);
  const SearchParameters p160 = table1_parameters(160, 1000);  // 160° uses 150°'s
  EXPECT_DOUBLE_EQ(p160.p_call, 0.965);
  EXPECT_DOUBLE_EQ(p160.p_tip, 0.6);
  EXPECT_EQ(p160.max_depth, 15);
}

}  // namespace
}  // namespace splitprint::core::partition

// Voxelisation, tip detection and extraction (§4.2), T-junction detection and splitting (§4.3) on
// small constructed solids whose right answer is known.

#include "../../core/src/partition/procedures.hpp"
#include "../../core/src/partition/task_pool.hpp"
#include "../../core/src/partition/voxel_grid.hpp"
#include "paths.hpp"
#include "procedure_context.hpp"
#include "shapes.hpp"

#include <splitprint/core/errors.hpp>
#include <splitprint/core/plane_cut.hpp>
#include <splitprint/core/printability.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

namespace splitprint::core::partition {
namespace {

using test::box;
using test::downward_cone;
using test::procedure_context;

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

TEST(Voxelise, ChunksTakenSideBySideGiveTheSameGrid) {
  // With a free core the faces and columns are taken in chunks on two threads; every voxel is the same.
  const Mesh octopus = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  const VoxelGrid alone = voxelise(octopus, 100);
  TaskPool pool(2);
  const TaskPool::Searching one(&pool);  // one search of two: the worker helps
  const VoxelGrid side_by_side = voxelise(octopus, 100, &pool);
  ASSERT_EQ(alone.dims(), side_by_side.dims());
  EXPECT_GT(alone.inside_count(), 10000u);
  EXPECT_TRUE(std::equal(alone.values().begin(), alone.values().end(), side_by_side.values().begin()));
}

TEST(Voxelise, RejectsAnEmptyMesh) { EXPECT_THROW(voxelise(Mesh{}, 100), InvalidMesh); }

// A grid of `dims` voxels of unit size with the given voxels inside.
VoxelGrid grid_with(VoxelCoord dims, const std::vector<VoxelCoord>& inside) {
  VoxelGrid grid(dims, Vec3::Zero(), 1.0);
  for (const VoxelCoord& c : inside) grid.set(grid.index(c), 1);
  return grid;
}

VoxelGrid solid_block(int side) {
  std::vector<VoxelCoord> inside;
  for (int z = 0; z < side; ++z)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) inside.push_back({x, y, z});
  return grid_with({side, side, side}, inside);
}

// A line of voxels along x from the origin.
std::vector<VoxelCoord> line_along_x(int length) {
  std::vector<VoxelCoord> line;
  for (int x = 0; x < length; ++x) line.push_back({x, 0, 0});
  return line;
}

TEST(ShellWalk, ShellsInASolidBlockAreOctahedra) {
  // In the open, the voxels at graph distance k form one connected shell of 4k² + 2.
  const VoxelGrid grid = solid_block(41);
  ShellWalk walk(grid);
  walk.start({20, 20, 20});
  for (int k = 1; k <= 20; ++k) {
    const auto expected = static_cast<std::size_t>(4 * k * k + 2);
    ASSERT_EQ(walk.next_shell(), expected);
    EXPECT_EQ(walk.distance(), k);
    const std::vector<std::size_t>& sizes = walk.shell_components();
    ASSERT_EQ(sizes, std::vector<std::size_t>{expected});
    EXPECT_TRUE(walk.component_mean(0).isApprox(Vec3(20, 20, 20)));
  }
  // The block's corners are 60 steps from its centre, the last shell.
  while (walk.next_shell() > 0) {
  }
  EXPECT_EQ(walk.distance(), 61);
}

TEST(ShellWalk, ABranchSplitsTheShellAndReachesAsFarAsItGoes) {
  // A line along x with a side branch of five voxels along y at x = 20.
  std::vector<VoxelCoord> inside = line_along_x(41);
  for (int y = 1; y <= 5; ++y) inside.push_back({20, y, 0});
  const VoxelGrid grid = grid_with({41, 6, 1}, inside);
  ShellWalk walk(grid);
  walk.start({0, 0, 0});
  for (int k = 1; k <= 22; ++k) walk.next_shell();
  // Shell 22: (22, 0) on the line, (20, 2) on the branch; apart by more than an edge diagonal.
  ASSERT_EQ(walk.shell_components(), (std::vector<std::size_t>{1, 1}));
  const std::size_t branch = walk.component_mean(0).y() > 0.0 ? 0 : 1;
  EXPECT_TRUE(walk.component_mean(branch).isApprox(Vec3(20, 2, 0)));
  EXPECT_TRUE(walk.component_mean(1 - branch).isApprox(Vec3(22, 0, 0)));
  EXPECT_EQ(walk.reach_beyond(branch, 10), 3);       // y = 3, 4, 5
  EXPECT_EQ(walk.reach_beyond(1 - branch, 10), 10);  // the line goes on to x = 40
  EXPECT_EQ(walk.reach_beyond(1 - branch, 30), 18);
}

TEST(ShellWalk, ProbesLeaveTheWalkOpenHoweverMany) {
  // Each probe marks voxels ahead of the walk with a stamp of its own; after more probes than a
  // walk has stamps for, the marks are cleared, and the walk goes on unhindered either way.
  const VoxelGrid grid = grid_with({60, 1, 1}, line_along_x(60));
  ShellWalk walk(grid);
  walk.start({0, 0, 0});
  for (int k = 1; k <= 10; ++k) walk.next_shell();
  ASSERT_EQ(walk.shell_components(), std::vector<std::size_t>{1});
  for (int probe = 0; probe < 500; ++probe) ASSERT_EQ(walk.reach_beyond(0, 5), 5) << "probe " << probe;
  for (int k = 11; k < 60; ++k) ASSERT_EQ(walk.next_shell(), 1u) << "shell " << k;
  EXPECT_EQ(walk.next_shell(), 0u);
}

TEST(ShellWalk, AWalkEndsAfterItsLargestDistance) {
  const VoxelGrid grid = grid_with({150, 1, 1}, line_along_x(150));
  ShellWalk walk(grid);
  walk.start({0, 0, 0});
  for (int k = 1; k <= ShellWalk::kMaxDistance; ++k) ASSERT_EQ(walk.next_shell(), 1u);
  EXPECT_EQ(walk.next_shell(), 0u);
}

TEST(ShellWalk, StampsUsedUpStartAfresh) {
  // Every start takes the next block of stamps; after 254 starts they run out and every voxel is
  // opened again. Walks after that, several times over, see what a fresh walk sees.
  const VoxelGrid grid = solid_block(9);
  ShellWalk fresh(grid), worn(grid);
  for (int i = 0; i < 1000; ++i) {
    worn.start({4, 4, 4});
    for (int k = 1; k <= 3; ++k) worn.next_shell();
  }
  fresh.start({1, 2, 3});
  worn.start({1, 2, 3});
  for (int k = 1; k <= 14; ++k) {
    ASSERT_EQ(worn.next_shell(), fresh.next_shell()) << "shell " << k;
    ASSERT_EQ(worn.shell_components(), fresh.shell_components()) << "shell " << k;
  }
}

// Each shell's component sizes, largest first, found the slow way: graph distances by breadth-first
// search over the inside voxels, then each shell's voxels grouped by 26-neighbour flood fill (the
// grid reads as outside beyond its bounds).
std::vector<std::vector<std::size_t>> shell_sizes_by_flood_fill(const VoxelGrid& grid, const VoxelCoord& start,
                                                                int shells) {
  std::vector<int> distance(grid.values().size(), -1);
  distance[grid.index(start)] = 0;
  std::vector<VoxelCoord> frontier{start};
  std::vector<std::vector<VoxelCoord>> shell_voxels;
  for (int k = 1; k <= shells && !frontier.empty(); ++k) {
    std::vector<VoxelCoord> next;
    for (const VoxelCoord& c : frontier) {
      for (int a = 0; a < 3; ++a) {
        for (int step : {-1, 1}) {
          VoxelCoord m = c;
          m[a] += step;
          if (grid.inside(m) && distance[grid.index(m)] < 0) {
            distance[grid.index(m)] = k;
            next.push_back(m);
          }
        }
      }
    }
    shell_voxels.push_back(next);
    frontier = next;
  }
  std::vector<std::vector<std::size_t>> sizes;
  for (std::size_t s = 0; s < shell_voxels.size(); ++s) {
    const int k = static_cast<int>(s) + 1;
    std::vector<char> done(grid.values().size(), 0);
    std::vector<std::size_t> shell;
    for (const VoxelCoord& seed : shell_voxels[s]) {
      if (done[grid.index(seed)]) continue;
      done[grid.index(seed)] = 1;
      std::vector<VoxelCoord> stack{seed};
      std::size_t size = 0;
      while (!stack.empty()) {
        const VoxelCoord c = stack.back();
        stack.pop_back();
        ++size;
        for (const VoxelCoord& d : neighbour_offsets26()) {
          const VoxelCoord m{c[0] + d[0], c[1] + d[1], c[2] + d[2]};
          if (grid.inside(m) && distance[grid.index(m)] == k && !done[grid.index(m)]) {
            done[grid.index(m)] = 1;
            stack.push_back(m);
          }
        }
      }
      shell.push_back(size);
    }
    std::stable_sort(shell.begin(), shell.end(), std::greater<>());
    sizes.push_back(shell);
  }
  return sizes;
}

TEST(ShellWalk, ComponentsAreThoseAFloodFillFinds) {
  // Solid blocks, one walled off above the start but for one voxel, others with holes drilled at
  // random: walks from the centre see whole spheres first, then shells that the wall, the holes and
  // the block's faces break up (beyond the wall's opening, shell 4 is the main shell and one voxel);
  // every shell's components are the slow way's.
  const VoxelCoord centre{11, 11, 11};
  std::vector<VoxelGrid> blocks{solid_block(23)};
  for (int y = 0; y < 23; ++y) {
    for (int x = 0; x < 23; ++x) {
      if (x != 11 || y != 11) blocks.back().set(blocks.back().index(VoxelCoord{x, y, 14}), -1);
    }
  }
  ASSERT_EQ(shell_sizes_by_flood_fill(blocks.back(), centre, 4)[3], (std::vector<std::size_t>{61, 1}));
  Rng rng(11);
  std::uniform_int_distribution<int> coordinate(0, 22);
  for (int holes : {0, 40, 400, 1500}) {
    blocks.push_back(solid_block(23));
    for (int h = 0; h < holes; ++h) {
      const VoxelCoord c{coordinate(rng), coordinate(rng), coordinate(rng)};
      if (c != centre) blocks.back().set(blocks.back().index(c), -1);
    }
  }
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const auto expected = shell_sizes_by_flood_fill(blocks[b], centre, 25);
    ShellWalk walk(blocks[b]);
    walk.start(centre);
    for (std::size_t s = 0; s < expected.size(); ++s) {
      ASSERT_EQ(walk.next_shell(), std::accumulate(expected[s].begin(), expected[s].end(), std::size_t{0}))
          << "block " << b << ", shell " << s + 1;
      if (expected[s].empty()) break;
      EXPECT_EQ(walk.shell_components(), expected[s]) << "block " << b << ", shell " << s + 1;
    }
  }
}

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
  const auto tip = tip_near(detect_tips(m, procedure_context(150, 30)), Vec3::Zero(), -Vec3::UnitZ());
  ASSERT_TRUE(tip);
  EXPECT_LT(tip->position.norm(), 0.15 * 30);
}

TEST(Tips, UpwardSpikeApexPointsUp) {
  const Mesh m = test::upward_cone(10, 30, 48);
  const auto tip = tip_near(detect_tips(m, procedure_context(150, 30)), Vec3(0, 0, 30), Vec3::UnitZ());
  ASSERT_TRUE(tip);
  EXPECT_LT((tip->position - Vec3(0, 0, 30)).norm(), 0.15 * 30);
}

TEST(Tips, BoxRespondsAtItsCornersOnly) {
  // A voxel inside a flat face sees 18 of its 27 template taps inside: response 1.44 < 1.6 at every
  // scale. Edges (2.4) are plateaus that the corners (3.04, the strongest) suppress.
  const Vec3 size(10, 20, 30);
  const auto tips = detect_tips(box(size.x(), size.y(), size.z()), procedure_context(150, 30));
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
  const auto tips = detect_tips(test::bicone(20, 8, 8, 48), procedure_context(150, 40));
  const auto lower = tip_near(tips, Vec3::Zero(), -Vec3::UnitZ());
  const auto upper = tip_near(tips, Vec3(0, 0, 16), Vec3::UnitZ());
  ASSERT_TRUE(lower && upper);
  EXPECT_LT(lower->position.norm(), 1.0);
  EXPECT_LT((upper->position - Vec3(0, 0, 16)).norm(), 1.0);
}

TEST(Tips, LevelsSummedSideBySideFindTheSameTips) {
  // The octopus's eight legs end in tips. With a free core the levels' template sums and the passes
  // over the inside voxels run on two threads; the tips are the same, in the same order. A hundred
  // pillars detected first leave their edges' strong responses all over the reused arrays, so a
  // pass that read a value this grid did not write would show.
  const Mesh octopus = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  ProcedureContext ctx = procedure_context(150, bounding_box(octopus).extent().maxCoeff());
  const std::vector<Tip> alone = detect_tips(octopus, ctx);
  ASSERT_GE(alone.size(), 8u);
  TaskPool pool(2);
  const TaskPool::Searching one(&pool);  // one search of two: the worker helps
  ctx.pool = &pool;
  std::vector<std::string> rows;
  for (int r = 0; r < 10; ++r) rows.insert(rows.end(), {"# # # # # # # # # #", ""});
  EXPECT_FALSE(detect_tips(test::extruded_bitmap(rows, 1.0, 19.0), ctx).empty());
  const std::vector<Tip> side_by_side = detect_tips(octopus, ctx);
  ASSERT_EQ(alone.size(), side_by_side.size());
  for (std::size_t i = 0; i < alone.size(); ++i) {
    EXPECT_EQ(alone[i].position, side_by_side[i].position);
    EXPECT_EQ(alone[i].direction, side_by_side[i].direction);
  }
}

TEST(TipExtraction, BiconeLowerHalfPrintsUpsideDown) {
  // The flat lower cone overhangs; printed upside down on a cut at the equator it needs no support.
  const Mesh m = test::bicone(20, 8, 8, 48);
  for (double theta : {135.0, 150.0}) {
    const auto ctx = procedure_context(theta, 40);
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
  const auto ctx = procedure_context(150, 40);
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
  EXPECT_TRUE(detect_t_junctions(box(10, 20, 30), procedure_context(150, 30)).empty());
  EXPECT_TRUE(detect_t_junctions(test::bicone(20, 8, 8, 48), procedure_context(150, 40)).empty());
}

TEST(TJunctions, ThreeEqualArmsAreNoJunction) {
  // Around the joint of a T whose arms are equally thick the shell splits into three similar
  // components: no ratio of 3, as the paper's criterion intends (its junctions join a narrow
  // primitive to a wide one).
  const Mesh t = test::extruded_bitmap({"#######", "   #   ", "   #   ", "   #   "}, 10, 10);
  EXPECT_TRUE(detect_t_junctions(t, procedure_context(150, 70)).empty());
}

TEST(TJunctions, ThinStemUnderAWideBar) {
  const auto junctions = detect_t_junctions(bar_on_thin_stem(), procedure_context(150, 150));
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

TEST(TJunctions, PlanesWalkedSideBySideFindTheSameJunctions) {
  // The octopus's legs meet its body in many junctions. With a free core the sample planes are
  // walked on two threads; the junctions are the same, in the same order.
  const Mesh octopus = load_mesh(test::shared_path("models/paper/octopus.obj")).mesh;
  ProcedureContext ctx = procedure_context(150, bounding_box(octopus).extent().maxCoeff());
  const std::vector<TJunction> alone = detect_t_junctions(octopus, ctx);
  TaskPool pool(2);
  const TaskPool::Searching one(&pool);  // one search of two: the worker helps
  ctx.pool = &pool;
  const std::vector<TJunction> side_by_side = detect_t_junctions(octopus, ctx);
  ASSERT_GE(alone.size(), 3u);
  ASSERT_EQ(alone.size(), side_by_side.size());
  for (std::size_t i = 0; i < alone.size(); ++i) {
    EXPECT_EQ(alone[i].narrow_centre, side_by_side[i].narrow_centre);
    EXPECT_EQ(alone[i].wide_centre, side_by_side[i].wide_centre);
  }
}

TEST(TJunctions, SplitSeparatesTheStemFromTheBar) {
  const Mesh t = bar_on_thin_stem();
  const double stem_volume = 10.0 * 30.0 * 50.0;
  const double bar_volume = 150.0 * 30.0 * 30.0;
  for (double theta : {135.0, 150.0}) {
    const auto ctx = procedure_context(theta, 150);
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

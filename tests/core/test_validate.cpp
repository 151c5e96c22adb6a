#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "paths.hpp"
#include "shapes.hpp"

using namespace splitprint;

namespace {

core::TriangleSoup cube(double size = 1.0, core::Vec3 offset = core::Vec3::Zero()) {
  auto soup = core::soup_from_mesh(test::box(size, size, size));
  for (auto& p : soup.vertices) p += offset;
  return soup;
}

// Appends b to a as a separate set of vertices.
void append(core::TriangleSoup& a, const core::TriangleSoup& b) {
  const int base = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

void flip(std::array<int, 3>& t) { std::swap(t[1], t[2]); }

bool mentions(const std::vector<std::string>& lines, const std::string& text) {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(text) != std::string::npos; });
}

// The message of the InvalidMesh load_mesh throws, or a failure when it accepts the file.
std::string rejection(const std::string& bad_file, bool repair) {
  const auto path = test::shared_path("models/bad/" + bad_file);
  try {
    core::load_mesh(path, {.repair = repair});
  } catch (const core::InvalidMesh& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    return message;
  }
  ADD_FAILURE() << bad_file << " was accepted";
  return {};
}

}  // namespace

TEST(Validate, ClosedCubeIsOk) {
  const auto report = core::validate(cube(2.0));
  EXPECT_TRUE(report.ok());
  EXPECT_TRUE(report.problems().empty());
  EXPECT_EQ(report.vertices, 8u);
  EXPECT_EQ(report.triangles, 12u);
  EXPECT_EQ(report.components, 1u);
  EXPECT_NEAR(report.signed_volume, 8.0, 1e-12);
}

TEST(Validate, NonFiniteCoordinates) {
  auto soup = cube();
  soup.vertices[0].x() = std::numeric_limits<double>::quiet_NaN();
  soup.vertices[3].z() = std::numeric_limits<double>::infinity();
  const auto report = core::validate(soup);
  EXPECT_EQ(report.non_finite_vertices, 2u);
  EXPECT_FALSE(report.ok());
  EXPECT_TRUE(mentions(report.problems(), "2 vertices with a non-finite (NaN or infinite) coordinate"));
}

TEST(Validate, SizesBeyondWhatDoublesHoldAreRejected) {
  // At 1e300 mm the volume is infinite and no face's normal is finite; at 1e-300 mm every area is 0.
  for (const double size : {1e300, 2e9, 1e-300, 1e-7}) {
    const auto report = core::validate(cube(size));
    EXPECT_FALSE(report.ok()) << size;
    EXPECT_TRUE(mentions(report.problems(), "splitprint handles")) << size;
    EXPECT_FALSE(mentions(report.problems(), "inside out")) << size;  // no volume to judge
  }
  // A small cube far off is beyond the coordinates held, though its own size is not.
  EXPECT_TRUE(mentions(core::validate(cube(1.0, core::Vec3(0, 0, -5e9))).problems(), "coordinates reach 5e+09 mm"));
  for (const double size : {1e8, 1e-5}) EXPECT_TRUE(core::validate(cube(size)).ok()) << size;
}

TEST(ExtentProblem, NamesTheLimitCrossed) {
  EXPECT_EQ(core::extent_problem({core::Vec3(-1, -1, -1), core::Vec3(1, 1, 1)}), "");
  EXPECT_EQ(core::extent_problem({core::Vec3(0, 0, 0), core::Vec3(3e9, 1, 1)}),
            "coordinates reach 3e+09 mm, beyond the 1e+09 mm splitprint handles");
  EXPECT_EQ(core::extent_problem({core::Vec3(0, 0, 0), core::Vec3(5e-7, 1e-7, 1e-7)}),
            "its longest side is 5e-07 mm, below the 1e-06 mm splitprint handles");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(core::extent_problem({core::Vec3(nan, 0, 0), core::Vec3(1, 1, 1)}), "");
}

TEST(Validate, OutOfRangeIndices) {
  auto soup = cube();
  soup.triangles.push_back({0, 8, -1});
  const auto report = core::validate(soup);
  EXPECT_EQ(report.out_of_range_indices, 2u);
  EXPECT_EQ(report.boundary_edges, 0u);  // the broken triangle takes no part in the topology
  EXPECT_TRUE(mentions(report.problems(), "2 triangle corners refer to a vertex that does not exist"));
}

TEST(Validate, DegenerateTriangles) {
  auto soup = cube();
  soup.triangles.push_back({0, 0, 1});  // repeated vertex
  soup.vertices.push_back((soup.vertices[0] + soup.vertices[1]) / 2);
  soup.triangles.push_back({0, 1, 8});  // collinear: zero area
  const auto report = core::validate(soup);
  EXPECT_EQ(report.degenerate_triangles, 2u);
  EXPECT_TRUE(mentions(report.problems(), "2 degenerate triangles"));
  EXPECT_FALSE(report.ok());
}

TEST(Validate, DuplicateTrianglesInEitherOrientation) {
  auto soup = cube();
  soup.triangles.push_back(soup.triangles[0]);
  auto reversed = soup.triangles[1];
  flip(reversed);
  soup.triangles.push_back(reversed);
  const auto report = core::validate(soup);
  EXPECT_EQ(report.duplicate_triangles, 2u);
  EXPECT_EQ(report.non_manifold_edges, 0u);  // the copies are counted once, as duplicates
  EXPECT_TRUE(mentions(report.problems(), "2 duplicate triangles"));
}

TEST(Validate, BoundaryEdgesOfAnOpenBox) {
  auto soup = cube();
  soup.triangles.pop_back();
  soup.triangles.pop_back();  // the box's last side, two triangles
  const auto report = core::validate(soup);
  EXPECT_EQ(report.boundary_edges, 4u);
  EXPECT_TRUE(mentions(report.problems(), "4 boundary edges (the mesh is open)"));
  EXPECT_FALSE(report.ok());
}

TEST(Validate, NonManifoldEdgeWhereTwoCubesShareOne) {
  auto soup = cube();
  append(soup, cube(1.0, core::Vec3(1, 1, 0)));
  // Weld the second cube's edge x=y=1 onto the first cube's.
  for (std::size_t v = 8; v < soup.vertices.size(); ++v)
    for (int u = 0; u < 8; ++u)
      if (soup.vertices[v] == soup.vertices[u])
        for (auto& t : soup.triangles)
          for (int& i : t)
            if (i == static_cast<int>(v)) i = u;
  const auto report = core::validate(soup);
  EXPECT_EQ(report.non_manifold_edges, 1u);
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_EQ(report.components, 1u);
  EXPECT_TRUE(mentions(report.problems(), "1 non-manifold edge (shared by more than two triangles)"));
}

TEST(Validate, NonManifoldVertexWhereTwoCubesTouchAtACorner) {
  auto soup = cube();
  append(soup, cube(1.0, core::Vec3(1, 1, 1)));
  // The second cube's corner (1,1,1) becomes the first cube's.
  int first = -1, second = -1;
  for (int v = 0; v < 16; ++v)
    if (soup.vertices[v] == core::Vec3(1, 1, 1)) (v < 8 ? first : second) = v;
  for (auto& t : soup.triangles)
    for (int& i : t)
      if (i == second) i = first;
  const auto report = core::validate(soup);
  EXPECT_EQ(report.non_manifold_vertices, 1u);
  EXPECT_EQ(report.non_manifold_edges, 0u);
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_TRUE(mentions(report.problems(), "1 non-manifold vertex"));
}

TEST(Validate, InconsistentOrientation) {
  auto soup = cube();
  flip(soup.triangles[4]);
  const auto report = core::validate(soup);
  EXPECT_EQ(report.inconsistent_edges, 3u);
  EXPECT_TRUE(mentions(report.problems(), "3 edges with inconsistent orientation"));
}

TEST(Validate, InsideOutIsRejected) {
  auto soup = cube(2.0);
  for (auto& t : soup.triangles) flip(t);
  const auto report = core::validate(soup);
  EXPECT_NEAR(report.signed_volume, -8.0, 1e-12);
  EXPECT_EQ(report.inconsistent_edges, 0u);
  EXPECT_FALSE(report.ok());
  EXPECT_TRUE(mentions(report.problems(), "inside out"));
}

TEST(Validate, SeveralComponentsAreCountedButAllowed) {
  auto soup = cube();
  append(soup, cube(1.0, core::Vec3(5, 0, 0)));
  append(soup, cube(1.0, core::Vec3(0, 5, 0)));
  const auto report = core::validate(soup);
  EXPECT_EQ(report.components, 3u);
  EXPECT_TRUE(report.ok());
}

TEST(Repair, TurnsAnInsideOutCubeOutward) {
  auto soup = cube();
  for (auto& t : soup.triangles) flip(t);
  const auto log = core::repair(soup);
  EXPECT_EQ(log.flipped_components, 1u);
  EXPECT_EQ(log.flipped_triangles, 0u);
  EXPECT_TRUE(mentions(log.lines(), "turned 1 inside-out component outward"));
  EXPECT_TRUE(core::validate(soup).ok());
}

TEST(Repair, FlipsTheMinorityToMatchItsNeighbours) {
  auto soup = cube();
  flip(soup.triangles[2]);
  flip(soup.triangles[7]);
  const auto log = core::repair(soup);
  EXPECT_EQ(log.flipped_triangles, 2u);
  EXPECT_EQ(log.flipped_components, 0u);
  EXPECT_TRUE(mentions(log.lines(), "flipped 2 triangles to agree with their neighbours"));
  EXPECT_TRUE(core::validate(soup).ok());
}

TEST(Repair, KeepsACavityInwardAndTurnsAWrongOne) {
  auto hollow = cube(3.0);
  auto cavity = cube(1.0, core::Vec3(1, 1, 1));
  for (auto& t : cavity.triangles) flip(t);  // correct: a cavity's surface faces into the hole
  append(hollow, cavity);
  auto wrong = hollow;
  const auto kept = core::repair(hollow);
  EXPECT_EQ(kept.flipped_components, 0u);
  EXPECT_NEAR(core::validate(hollow).signed_volume, 27.0 - 1.0, 1e-9);

  for (std::size_t t = 12; t < wrong.triangles.size(); ++t) flip(wrong.triangles[t]);
  const auto turned = core::repair(wrong);
  EXPECT_EQ(turned.flipped_components, 1u);
  EXPECT_NEAR(core::validate(wrong).signed_volume, 26.0, 1e-9);
}

TEST(Repair, WeldsNearlyCoincidentCornersAndDropsBadTriangles) {
  // STL-like: every triangle has its own corners, some off by far less than the tolerance.
  const auto shared = cube(10.0);
  core::TriangleSoup soup;
  for (std::size_t t = 0; t < shared.triangles.size(); ++t) {
    std::array<int, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      tri[k] = static_cast<int>(soup.vertices.size());
      soup.vertices.push_back(shared.vertices[shared.triangles[t][k]] + core::Vec3::Constant(t % 2 ? 1e-12 : 0.0));
    }
    soup.triangles.push_back(tri);
  }
  soup.triangles.push_back(soup.triangles[0]);         // a duplicate
  soup.triangles.push_back({0, 0, 1});                 // a degenerate
  EXPECT_EQ(core::validate(soup).boundary_edges, 36u);
  const auto log = core::repair(soup);
  EXPECT_EQ(log.welded_vertices, 36u - 8u);
  EXPECT_EQ(log.dropped_degenerate, 1u);
  EXPECT_EQ(log.dropped_duplicate, 1u);
  const auto lines = log.lines();
  EXPECT_TRUE(mentions(lines, "welded 28 coincident vertices"));
  EXPECT_TRUE(mentions(lines, "dropped 1 degenerate triangle"));
  EXPECT_TRUE(mentions(lines, "dropped 1 duplicate triangle"));
  const auto report = core::validate(soup);
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_EQ(report.triangles, 12u);
}

TEST(Repair, NeverClosesAHole) {
  auto soup = cube();
  soup.triangles.pop_back();
  const auto log = core::repair(soup);
  EXPECT_TRUE(log.lines().empty());
  EXPECT_EQ(core::validate(soup).boundary_edges, 3u);
}

TEST(LoadMesh, BadSharedFilesAreRejectedWithTheirProblems) {
  EXPECT_NE(rejection("nan-vertex.obj", false).find("1 vertex with a non-finite"), std::string::npos);
  EXPECT_NE(rejection("open-cube.obj", false).find("4 boundary edges (the mesh is open)"), std::string::npos);
  EXPECT_NE(rejection("teapot-open.obj", false).find("boundary edges (the mesh is open)"), std::string::npos);
  const std::string cctv = rejection("cctv-open-nonmanifold.obj", false);
  EXPECT_NE(cctv.find("3 boundary edges"), std::string::npos) << cctv;
  EXPECT_NE(cctv.find("2 non-manifold edges"), std::string::npos) << cctv;
  // The file indexes the two cubes separately; their coincident corners are one point all the same.
  EXPECT_NE(rejection("two-cubes-sharing-an-edge.obj", false).find("1 non-manifold edge"), std::string::npos);
  EXPECT_NE(rejection("inside-out-cube.obj", false).find("inside out"), std::string::npos);
  EXPECT_NE(rejection("degenerate-faces.obj", false).find("2 degenerate triangles"), std::string::npos);
}

TEST(LoadMesh, OpenAndNonManifoldMeshesStayRejectedAfterRepair) {
  for (const std::string name : {"open-cube.obj", "teapot-open.obj", "cctv-open-nonmanifold.obj"})
    EXPECT_NE(rejection(name, true).find("boundary edge"), std::string::npos) << name;
  EXPECT_NE(rejection("two-cubes-sharing-an-edge.obj", true).find("non-manifold edge"), std::string::npos);
  EXPECT_NE(rejection("nan-vertex.obj", true).find("non-finite"), std::string::npos);
}

TEST(LoadMesh, RepairFixesInsideOutAndDegenerateFilesAndSaysSo) {
  const auto inside_out = core::load_mesh(test::shared_path("models/bad/inside-out-cube.obj"), {.repair = true});
  EXPECT_TRUE(mentions(inside_out.repairs.lines(), "turned 1 inside-out component outward"));
  EXPECT_NEAR(core::signed_volume(inside_out.mesh), 8000.0, 1e-9);

  const auto degenerate = core::load_mesh(test::shared_path("models/bad/degenerate-faces.obj"), {.repair = true});
  EXPECT_EQ(degenerate.repairs.dropped_degenerate, 2u);
  EXPECT_TRUE(mentions(degenerate.repairs.lines(), "dropped 2 degenerate triangles"));
  EXPECT_EQ(degenerate.mesh.n_faces(), 12u);
  EXPECT_EQ(degenerate.mesh.n_vertices(), 8u);  // the vertex only the dropped triangle used is gone
  EXPECT_NEAR(core::signed_volume(degenerate.mesh), 8000.0, 1e-9);
}

TEST(LoadMesh, GoodFileNeedsNoRepair) {
  const auto loaded = core::load_mesh(test::shared_path("models/cad/joint.obj"), {.repair = true});
  EXPECT_TRUE(loaded.repairs.lines().empty());
  EXPECT_TRUE(loaded.report.ok());
}

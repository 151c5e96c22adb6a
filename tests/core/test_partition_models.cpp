// The partition end to end on a few shared models, small budgets: our own checks of every part and
// the independent ../shared/tools/verify-partition on the written folder.

#include "paths.hpp"

#include <splitprint/core/first_layer.hpp>
#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/partition.hpp>
#include <splitprint/core/printability.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <limits>
#include <ostream>

namespace splitprint::core {
namespace {

struct ModelCase {
  const char* file;
  double theta;
  int cuts;
  double first_layer = 0.0;  // --first-layer MM
  const char* ridges = "prefer";  // --ridges
  bool expect_ridges = false;     // no ridge-free partition within the budget: prefer falls back
  const char* bed = "250,210,210";  // --bed
};

// How gtest names a case in its output (a byte dump otherwise).
void PrintTo(const ModelCase& c, std::ostream* os) {
  *os << c.file << " at " << c.theta << " deg, " << c.cuts << " cuts";
  if (c.first_layer > 0.0) *os << ", first layer " << c.first_layer << " mm";
  *os << ", ridges " << c.ridges << ", bed " << c.bed;
}

class PartitionModels : public ::testing::TestWithParam<ModelCase> {};

TEST_P(PartitionModels, EveryPartPrintsAndTheCheckerAgrees) {
  const ModelCase& c = GetParam();
  const auto path = test::shared_path(std::string("models/") + c.file);
  test::TempDir dir;
  const auto out = dir.path() / "parts";
  std::string output;
  const std::string command = test::cli_path().string() + " partition " + path.string() + " --theta " +
                              std::to_string(c.theta) + " --size 150 --cuts " + std::to_string(c.cuts) +
                              " --seed 1 --first-layer " + std::to_string(c.first_layer) + " --ridges " + c.ridges +
                              " --bed " + c.bed + " --out " + out.string();
  ASSERT_EQ(test::run_command(command, &output), 0) << output;

  // Our own properties, on the parts as written, judged with the whole model's numerical
  // tolerances as verify-partition judges them.
  Mesh input = load_mesh(out / "preview.ply").mesh;
  PrintabilityTolerance tolerance = PrintabilityTolerance::strict();
  tolerance.length_scale = bounding_box(input).diagonal();
  tolerance.down_slack = 0.0;
  FirstLayerRule first_layer;
  first_layer.min_thickness = c.first_layer;
  std::ifstream summary_file(out / "partition.json");
  const nlohmann::json summary = nlohmann::json::parse(summary_file);
  // Ridges were judged unless no partition free of them was found (then the parts' are counted).
  const bool ridges_judged = summary["ridges_judged"].get<bool>();
  EXPECT_EQ(ridges_judged, std::string(c.ridges) != "ignore" && !c.expect_ridges);
  double total = 0.0;
  double without_first_layer = 0.0;
  for (int i = 0;; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "part-%03d.stl", i);
    if (!std::filesystem::exists(out / name)) break;
    const LoadedMesh part = load_mesh(out / name);
    EXPECT_TRUE(part.report.ok()) << name;
    EXPECT_NEAR(bounding_box(part.mesh).min.z(), 0.0, 1e-4) << name;
    const PrintabilityReport report = check_printable(part.mesh, Plane{Vec3::UnitZ(), 0.0}, c.theta, tolerance);
    EXPECT_EQ(summary["parts"][i]["unsupported_ridges"].get<std::size_t>(), report.unsupported_ridges.size()) << name;
    if (ridges_judged) {
      EXPECT_TRUE(report.printable) << name;
    } else {
      PrintabilityTolerance faces_and_vertices = tolerance;
      faces_and_vertices.check_ridges = false;
      EXPECT_TRUE(check_printable(part.mesh, Plane{Vec3::UnitZ(), 0.0}, c.theta, faces_and_vertices).printable) << name;
    }
    BuildVolume bed;
    ASSERT_EQ(std::sscanf(c.bed, "%lf,%lf,%lf", &bed.x, &bed.y, &bed.z), 3);
    EXPECT_TRUE(fits_build_volume(part.mesh, bed)) << name;
    // partition.json says which parts have no first layer: slivers thin all over, which stay rare.
    const bool has_first_layer = !first_layer.active() || first_layer_trim(part.mesh, first_layer).has_value();
    EXPECT_EQ(summary["parts"][i]["first_layer"].get<bool>(), has_first_layer) << name;
    // The rest of the output contract for this part.
    const nlohmann::json& entry = summary["parts"][i];
    EXPECT_EQ(entry["file"].get<std::string>(), name);
    EXPECT_EQ(entry["faces"].get<std::size_t>(), part.mesh.n_faces()) << name;
    EXPECT_NEAR(entry["volume_mm3"].get<double>(), signed_volume(part.mesh), 1e-3 * signed_volume(part.mesh)) << name;
    EXPECT_GE(entry["base_area_mm2"].get<double>(), 0.0) << name;  // 0: on a point or an edge (a tip)
    ASSERT_EQ(entry["to_print"].size(), 4u) << name;  // rows
    Eigen::Matrix4d to_print;
    for (std::size_t row = 0; row < 4; ++row) {
      ASSERT_EQ(entry["to_print"][row].size(), 4u) << name;
      for (std::size_t col = 0; col < 4; ++col) {
        to_print(static_cast<int>(row), static_cast<int>(col)) = entry["to_print"][row][col].get<double>();
      }
    }
    const Eigen::Matrix3d r = to_print.topLeftCorner<3, 3>();
    EXPECT_NEAR((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9) << name;
    EXPECT_NEAR(r.determinant(), 1.0, 1e-9) << name;
    EXPECT_EQ(to_print.row(3), Eigen::RowVector4d(0, 0, 0, 1)) << name;
    if (!has_first_layer) without_first_layer += signed_volume(part.mesh);
    total += signed_volume(part.mesh);
  }
  EXPECT_NEAR(total, signed_volume(input), 2e-3 * signed_volume(input));
  EXPECT_EQ(summary["theta_crit_deg"].get<double>(), c.theta);
  EXPECT_EQ(summary["units"].get<std::string>(), "mm");
  EXPECT_EQ(summary["input"].get<std::string>(), path.string());
  const nlohmann::json& stats = summary["stats"];
  EXPECT_GT(stats["cuts"].get<int>(), 0);
  EXPECT_LE(stats["cuts"].get<int>(), (c.expect_ridges ? 2 : 1) * c.cuts + 100);  // + post-processing's cuts
  EXPECT_EQ(stats["seed"].get<int>(), 1);
  EXPECT_GE(stats["threads"].get<int>(), 1);
  EXPECT_GE(stats["best_found_seconds"].get<double>(), 0.0);
  EXPECT_LE(stats["best_found_seconds"].get<double>(), stats["seconds"].get<double>());
  // The stages, in order: each as it ended, cuts and seconds cumulative, the best partition's parts
  // never rising; the parts written are at most the last stage's (post-processing only merges).
  const nlohmann::json& stages = stats["stages"];
  ASSERT_FALSE(stages.empty());
  EXPECT_TRUE(stages[0]["stage"].get<std::string>().ends_with("whole model"));
  int cuts_before = 0, parts_before = std::numeric_limits<int>::max();
  double seconds_before = 0.0;
  for (const nlohmann::json& stage : stages) {
    EXPECT_GE(stage["cuts"].get<int>(), cuts_before);
    EXPECT_GE(stage["seconds"].get<double>(), seconds_before);
    cuts_before = stage["cuts"].get<int>();
    seconds_before = stage["seconds"].get<double>();
    if (stage["parts"].get<int>() > 0) {
      EXPECT_LE(stage["parts"].get<int>(), parts_before);
      parts_before = stage["parts"].get<int>();
    }
  }
  EXPECT_LE(cuts_before, stats["cuts"].get<int>());
  EXPECT_LE(seconds_before, stats["seconds"].get<double>());
  EXPECT_GT(stages.back()["parts"].get<int>(), 0);
  if (c.first_layer == 0.0) {
    EXPECT_LE(summary["parts"].size(), static_cast<std::size_t>(stages.back()["parts"].get<int>()));
  }
  // octopus at 150°, 300 cuts, seed 1: one sliver of 14.7 mm³ in 101,000 (15 parts before the
  // pieces were searched again and 2.5 mm³ then; 12 now).
  EXPECT_LT(without_first_layer, 2e-4 * signed_volume(input));

  // The independent checker (preview.ply is the scaled input the matrices map from).
  const std::string verify = test::shared_path("tools/verify-partition").string() + " " + (out / "preview.ply").string() +
                             " " + out.string() + " --theta " + std::to_string(c.theta) + " --bed " + c.bed;
  EXPECT_EQ(test::run_command(verify, &output), 0) << output;
}

INSTANTIATE_TEST_SUITE_P(Shared, PartitionModels,
                         ::testing::Values(ModelCase{"paper/homer.obj", 150, 200}, ModelCase{"cad/bracket.stl", 150, 200},
                                           ModelCase{"paper/octopus.obj", 150, 300},
                                           // tentacle tips left standing on their points are cut
                                           ModelCase{"paper/octopus.obj", 150, 300, 0.675},
                                           // a cut just outside the snapping distance of a vertex
                                           // used to leave needle triangles here
                                           ModelCase{"cad/iron1.obj", 150, 200},
                                           // ridges in every partition within the budget: prefer falls back
                                           ModelCase{"cad/casting.obj", 150, 200, 0.0, "prefer", true},
                                           ModelCase{"cad/bracket.stl", 150, 200, 0.0, "ignore"},
                                           // nothing within d_max = 15: the pieces' share searches deeper
                                           ModelCase{"paper/knot.obj", 135, 3000, 0.0, "ignore"},
                                           // 49 parts on a 25 mm bed, most from slab cuts, whose caps
                                           // leave walls vertical as written: a vertex there whose
                                           // normal tips down at all the checker calls hanging
                                           ModelCase{"paper/horse.obj", 150, 1000, 0.0, "prefer", false, "25,25,25"}));

// Without the fallback, a model whose every partition has ridges gets none: a clear error, exit 4,
// and nothing written.
TEST(PartitionModelsRidges, RequireFindsNothingForCastingAndWritesNothing) {
  test::TempDir dir;
  const auto out = dir.path() / "parts";
  std::string output;
  const std::string command = test::cli_path().string() + " partition " +
                              test::shared_path("models/cad/casting.obj").string() +
                              " --theta 150 --size 150 --cuts 200 --seed 1 --ridges require --out " + out.string();
  EXPECT_EQ(test::run_command(command, &output), 4) << output;
  EXPECT_NE(output.find("no support-free partition"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(PartitionModelsRidges, BadRidgeOptionsAreRefusedByName) {
  test::TempDir dir;
  const auto out = dir.path() / "parts";
  const std::string base = test::cli_path().string() + " partition " +
                           test::shared_path("models/paper/homer.obj").string() + " --theta 150 --out " + out.string();
  std::string output;
  EXPECT_NE(test::run_command(base + " --ridges sometimes", &output), 0);
  EXPECT_NE(output.find("--ridges must be prefer, require or ignore"), std::string::npos) << output;
  EXPECT_NE(test::run_command(base + " --tolerance paper --ridges ignore", &output), 0);
  EXPECT_NE(output.find("--ridges applies to --tolerance strict only"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace splitprint::core

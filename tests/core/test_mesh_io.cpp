#include <splitprint/core/errors.hpp>
#include <splitprint/core/mesh_io.hpp>
#include <splitprint/core/validate.hpp>

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>

#include "paths.hpp"
#include "shapes.hpp"

using namespace splitprint;
namespace fs = std::filesystem;

namespace {

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The message of the IoError read_soup throws, or a failure when it throws nothing.
std::string read_error(const fs::path& path) {
  try {
    core::read_soup(path);
  } catch (const core::IoError& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " was read without error";
  return {};
}

// Bytes of a value in the given byte order.
template <typename T>
std::string encode(T value, bool big_endian) {
  using U = std::conditional_t<sizeof(T) == 1, std::uint8_t,
            std::conditional_t<sizeof(T) == 2, std::uint16_t,
            std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
  const auto bits = std::bit_cast<U>(value);
  std::string out(sizeof(T), '\0');
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    const std::size_t byte = big_endian ? sizeof(T) - 1 - i : i;
    out[i] = static_cast<char>((static_cast<std::uint64_t>(bits) >> (8 * byte)) & 0xff);
  }
  return out;
}

std::string ascii_stl(const core::TriangleSoup& soup) {
  std::ostringstream out;
  out.precision(17);
  out << "solid cube\n";
  for (const auto& t : soup.triangles) {
    out << "  facet normal 0 0 0\n    outer loop\n";
    for (int i : t) {
      const auto& p = soup.vertices[i];
      out << "      vertex " << p.x() << ' ' << p.y() << ' ' << p.z() << "\n";
    }
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid cube\n";
  return out.str();
}

void expect_same_soup(const core::TriangleSoup& a, const core::TriangleSoup& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t t = 0; t < a.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(a.vertices[a.triangles[t][k]], b.vertices[b.triangles[t][k]]) << "triangle " << t;
}

const core::TriangleSoup& cube_soup() {
  static const core::TriangleSoup soup = core::soup_from_mesh(test::box(2, 3, 4));
  return soup;
}

}  // namespace

TEST(MeshIo, BinaryStlRoundTripWeldsCorners) {
  test::TempDir dir;
  const auto path = dir.path() / "cube.stl";
  core::write_stl_binary(path, test::box(2, 3, 4));
  EXPECT_EQ(fs::file_size(path), 84u + 50u * 12u);
  const auto soup = core::read_soup(path);
  EXPECT_EQ(soup.vertices.size(), 8u);  // 36 stored corners, welded where bit-identical
  expect_same_soup(soup, cube_soup());
  EXPECT_TRUE(core::validate(soup).ok());
}

TEST(MeshIo, AsciiStlRoundTrip) {
  test::TempDir dir;
  const auto path = dir.path() / "cube.stl";
  write_file(path, ascii_stl(cube_soup()));
  const auto soup = core::read_soup(path);
  EXPECT_EQ(soup.vertices.size(), 8u);
  expect_same_soup(soup, cube_soup());
}

TEST(MeshIo, AsciiStlWithSeveralSolidsAndSignedExponents) {
  test::TempDir dir;
  const auto path = dir.path() / "two.stl";
  write_file(path,
             "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex +1.0e+00 0 0\nvertex 0 1E0 0\n"
             "endloop\nendfacet\nendsolid a\nsolid b\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
             "vertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid b\n");
  const auto soup = core::read_soup(path);
  EXPECT_EQ(soup.triangles.size(), 2u);
  EXPECT_EQ(soup.vertices.size(), 4u);
}

TEST(MeshIo, BinaryStlWithSolidHeaderIsReadAsBinary) {
  const auto soup = core::read_soup(test::shared_path("models/bad/binary-with-solid-header.stl"));
  EXPECT_EQ(soup.triangles.size(), 12u);
  EXPECT_EQ(soup.vertices.size(), 8u);
  EXPECT_TRUE(core::validate(soup).ok());
}

TEST(MeshIo, PlyWithFaceColoursRoundTrip) {
  test::TempDir dir;
  const auto path = dir.path() / "cube.ply";
  const auto mesh = test::box(2, 3, 4);
  std::vector<std::array<unsigned char, 3>> colours;
  for (std::size_t f = 0; f < mesh.n_faces(); ++f)
    colours.push_back({static_cast<unsigned char>(f * 20), 7, static_cast<unsigned char>(255 - f)});
  core::write_ply_face_colours(path, mesh, colours);
  expect_same_soup(core::read_soup(path), cube_soup());
  const std::string bytes = read_file(path);
  EXPECT_NE(bytes.find("property uchar red\nproperty uchar green\nproperty uchar blue\n"), std::string::npos);
  // The last face record ends with its colour.
  EXPECT_EQ(bytes.substr(bytes.size() - 3), std::string({char(11 * 20), char(7), char(255 - 11)}));
  EXPECT_THROW(core::write_ply_face_colours(path, mesh, {}), std::invalid_argument);
}

TEST(MeshIo, AsciiPlySkipsOtherPropertiesAndElements) {
  test::TempDir dir;
  const auto path = dir.path() / "tet.ply";
  write_file(path,
             "ply\nformat ascii 1.0\ncomment a tetrahedron\nelement vertex 4\nproperty float nx\n"
             "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
             "element face 3\nproperty int flags\nproperty list uchar uint vertex_indices\n"
             "property list uchar float texcoord\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n"
             "end_header\n"
             "9 0 0 0 1\n9 1 0 0 2\n9 0 1 0 3\n9 0 0 1 4\n"
             "5 3 0 2 1 0\n5 4 0 1 3 2 2 0.5 0.5\n6 3 0 3 2 0\n"
             "0 1\n");
  const auto soup = core::read_soup(path);
  ASSERT_EQ(soup.vertices.size(), 4u);
  EXPECT_EQ(soup.vertices[1], core::Vec3(1, 0, 0));
  ASSERT_EQ(soup.triangles.size(), 4u);  // the quad is fanned into two
  EXPECT_EQ(soup.triangles[1], (std::array<int, 3>{0, 1, 3}));
  EXPECT_EQ(soup.triangles[2], (std::array<int, 3>{0, 3, 2}));
}

class BinaryPly : public ::testing::TestWithParam<bool> {};

TEST_P(BinaryPly, ReadsEitherByteOrderAndAnyIntegerType) {
  const bool big = GetParam();
  std::string ply = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                    "property uchar alpha\nelement face 2\nproperty list ushort short vertex_indices\n"
                    "property double quality\nend_header\n";
  const float xyz[4][3] = {{0, 0, 0}, {1.5f, 0, 0}, {0, -2.25f, 0}, {0, 0, 3}};
  for (const auto& p : xyz) {
    for (float c : p) ply += encode(c, big);
    ply += encode<std::uint8_t>(255, big);
  }
  ply += encode<std::uint16_t>(4, big);  // a quad
  for (std::int16_t i : {0, 2, 1, 3}) ply += encode(i, big);
  ply += encode(0.5, big);
  ply += encode<std::uint16_t>(3, big);
  for (std::int16_t i : {0, 3, 2}) ply += encode(i, big);
  ply += encode(0.25, big);
  test::TempDir dir;
  write_file(dir.path() / "mesh.ply", ply);
  const auto soup = core::read_soup(dir.path() / "mesh.ply");
  ASSERT_EQ(soup.vertices.size(), 4u);
  EXPECT_EQ(soup.vertices[2], core::Vec3(0, -2.25, 0));
  ASSERT_EQ(soup.triangles.size(), 3u);
  EXPECT_EQ(soup.triangles[0], (std::array<int, 3>{0, 2, 1}));
  EXPECT_EQ(soup.triangles[1], (std::array<int, 3>{0, 1, 3}));
  EXPECT_EQ(soup.triangles[2], (std::array<int, 3>{0, 3, 2}));

  // The same file cut short anywhere in its body is a read error, never a crash.
  const std::size_t body = ply.find("end_header\n") + 11;
  for (std::size_t size = body; size < ply.size(); ++size) {
    write_file(dir.path() / "cut.ply", ply.substr(0, size));
    const std::string message = read_error(dir.path() / "cut.ply");
    EXPECT_NE(message.find("cut.ply"), std::string::npos) << message;
  }
}

INSTANTIATE_TEST_SUITE_P(ByteOrder, BinaryPly, ::testing::Values(false, true));

TEST(MeshIo, ObjPolygonsRelativeIndicesAndSlashForms) {
  test::TempDir dir;
  const auto path = dir.path() / "mesh.obj";
  write_file(path,
             "# comment\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\n"
             "vt 0 0\nvn 0 0 1\ng group\nusemtl m\ns off\n"
             "f 1/1/1 2/1/1 3/1/1 4/1/1\n"  // a quad: two triangles
             "v 0 0 1 # a comment after a vertex\n"
             "f -1//1 -4//1 -3//1\n"         // relative: 5 2 3
             "f 5/1 4/1 1/1\n"
             "l 1 2\n");
  const auto soup = core::read_soup(path);
  ASSERT_EQ(soup.vertices.size(), 5u);
  ASSERT_EQ(soup.triangles.size(), 4u);
  EXPECT_EQ(soup.triangles[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(soup.triangles[1], (std::array<int, 3>{0, 2, 3}));
  EXPECT_EQ(soup.triangles[2], (std::array<int, 3>{4, 1, 2}));
  EXPECT_EQ(soup.triangles[3], (std::array<int, 3>{4, 3, 0}));
}

TEST(MeshIo, ObjWithByteOrderMarkAndCrLf) {
  test::TempDir dir;
  write_file(dir.path() / "bom.obj", "\xEF\xBB\xBFv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n");
  const auto soup = core::read_soup(dir.path() / "bom.obj");
  EXPECT_EQ(soup.vertices.size(), 3u);
  EXPECT_EQ(soup.triangles.size(), 1u);
}

TEST(MeshIo, ObjRoundTripThroughText) {
  test::TempDir dir;
  std::ostringstream text;
  text.precision(17);
  for (const auto& p : cube_soup().vertices) text << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << "\n";
  for (const auto& t : cube_soup().triangles) text << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << "\n";
  write_file(dir.path() / "cube.obj", text.str());
  expect_same_soup(core::read_soup(dir.path() / "cube.obj"), cube_soup());
}

TEST(MeshIo, OffWithCommentsColoursAndPolygons) {
  test::TempDir dir;
  write_file(dir.path() / "a.off",
             "OFF\n# a pyramid\n5 5 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1 # apex\n"
             "4 0 3 2 1 255 0 0\n3 0 1 4\n3 1 2 4 0.5 0.5 0.5\n3 2 3 4\n3 3 0 4\n");
  const auto soup = core::read_soup(dir.path() / "a.off");
  ASSERT_EQ(soup.vertices.size(), 5u);
  ASSERT_EQ(soup.triangles.size(), 6u);
  EXPECT_EQ(soup.triangles[0], (std::array<int, 3>{0, 3, 2}));
  EXPECT_EQ(soup.triangles[1], (std::array<int, 3>{0, 2, 1}));
  EXPECT_TRUE(core::validate(soup).ok());

  write_file(dir.path() / "b.off", "COFF 3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n");
  EXPECT_EQ(core::read_soup(dir.path() / "b.off").triangles.size(), 1u);
}

TEST(MeshIo, OffRoundTripThroughText) {
  test::TempDir dir;
  std::ostringstream text;
  text.precision(17);
  text << "OFF\n" << cube_soup().vertices.size() << ' ' << cube_soup().triangles.size() << " 0\n";
  for (const auto& p : cube_soup().vertices) text << p.x() << ' ' << p.y() << ' ' << p.z() << "\n";
  for (const auto& t : cube_soup().triangles) text << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << "\n";
  write_file(dir.path() / "cube.off", text.str());
  expect_same_soup(core::read_soup(dir.path() / "cube.off"), cube_soup());
}

// Each broken shared file gets the reason the models README expects, with the file's name.
TEST(MeshIo, BadSharedFilesGiveTheExpectedReadErrors) {
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"empty.stl", "the file is empty"},
      {"garbage.stl", "binary STL"},
      {"truncated-binary.stl", "truncated binary STL: the header declares 12 triangles"},
      {"ascii-truncated.stl", "truncated"},
      {"lying-face-count.stl", "declares 1000000000 triangles"},
      {"not-a-mesh.ply", "no 'y' property"},
      {"index-out-of-range.obj", "refers to vertex 100 (counting from 1), but the file has 8 vertices"},
  };
  for (const auto& [name, reason] : expected) {
    const auto path = test::shared_path("models/bad/" + name);
    const std::string message = read_error(path);
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find(reason), std::string::npos) << name << ": " << message;
  }
}

TEST(MeshIo, ConstructedBadInputsGiveClearErrors) {
  test::TempDir dir;
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"m.xyz", "v 0 0 0\n", "unknown mesh format '.xyz'"},
      {"words.obj", "v 0 zero 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: expected a vertex coordinate but found 'zero'"},
      {"short.obj", "v 0 0\n", "line 1: a vertex has fewer than 3 coordinates"},
      {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: bad vertex reference '0'"},
      {"before.obj", "v 0 0 0\nf -2 -1 -1\n", "before the first vertex"},
      {"line.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "fewer than 3 vertices"},
      {"nofaces.obj", "v 0 0 0\n", "no triangles"},
      {"lying.off", "OFF\n1000000000 1000000000 0\n0 0 0\n", "more than the"},
      {"cut.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "truncated"},
      {"range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "refers to vertex 4"},
      {"nosig.off", "3 1 0\n", "must begin with 'OFF'"},
      {"noply.ply", "not a ply\n", "must begin with a 'ply' line"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n", "no 'end_header'"},
      {"lying.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n" +
           std::string(36, '\0'),
       "truncated PLY: element 'face' declares 4000000000 records"},
      {"empty-element.ply",
       "ply\nformat binary_little_endian 1.0\nelement nothing 9223372036854775807\nelement vertex 3\n"
       "property float x\nproperty float y\nproperty float z\nelement face 1\n"
       "property list uchar int vertex_indices\nend_header\n" + std::string(36, '\0') + "\x03",
       "face 0 is truncated"},  // and no endless loop over the empty element
      // The largest int as an index: its message once overflowed counting it from 1 (the fuzzer).
      {"intmax.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
           std::string(36, '\0') + std::string("\x03\0\0\0\0\x01\0\0\0\xff\xff\xff\x7f", 13),
       "refers to vertex 2147483648 (counting from 1), but the file has 3 vertices"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "unknown PLY property type"},
      {"ascii.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 x\n",
       "expected a PLY integer but found 'x'"},
      {"trunc.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n",
       "ends before 'endsolid'"},
      {"tiny.stl", "abc", "too short for a binary STL"},
  };
  for (const auto& [name, content, reason] : cases) {
    write_file(dir.path() / name, content);
    const std::string message = read_error(dir.path() / name);
    EXPECT_NE(message.find(name), std::string::npos) << message;
    EXPECT_NE(message.find(reason), std::string::npos) << name << ": " << message;
  }
  EXPECT_NE(read_error(dir.path() / "missing.stl").find("no such file"), std::string::npos);
  EXPECT_NE(read_error(dir.path()).find("is a directory"), std::string::npos);
}

TEST(MeshIo, WritesAreAtomicAndFailuresAreIoErrors) {
  test::TempDir dir;
  const auto mesh = test::box(1, 1, 1);
  EXPECT_THROW(core::write_stl_binary(dir.path() / "no-such-dir" / "a.stl", mesh), core::IoError);
  core::write_stl_binary(dir.path() / "a.stl", mesh);
  core::write_stl_binary(dir.path() / "a.stl", test::box(2, 2, 2));  // replaces in one step
  std::vector<fs::path> left;
  for (const auto& entry : fs::directory_iterator(dir.path())) left.push_back(entry.path().filename());
  EXPECT_EQ(left, std::vector<fs::path>{"a.stl"});  // no temporary file left behind
  double largest = 0.0;
  for (const auto& p : core::read_soup(dir.path() / "a.stl").vertices) largest = std::max(largest, p.maxCoeff());
  EXPECT_EQ(largest, 2.0);
}

// Cut short or with bytes overwritten, real files give a clean read error or a soup whose indices
// are all valid: never a crash, a hang or another exception type.
TEST(MeshIo, ReadersSurviveRandomTruncationAndCorruption) {
  test::TempDir dir;
  const std::vector<fs::path> sources = {test::shared_path("models/cad/joint.obj"),
                                         test::shared_path("models/cad/moon_wrench.stl"),
                                         test::shared_path("models/cad/loop_hinge.stl")};
  const auto ply = dir.path() / "box.ply";
  core::write_ply_face_colours(ply, test::box(1, 2, 3), std::vector<std::array<unsigned char, 3>>(12));
  std::vector<std::pair<fs::path, std::string>> files;
  for (const auto& s : sources) files.emplace_back(s, read_file(s));
  files.emplace_back(ply, read_file(ply));
  std::mt19937 random(12345);
  for (const auto& [source, bytes] : files) {
    const auto target = dir.path() / ("mutant" + source.extension().string());
    for (int trial = 0; trial < 60; ++trial) {
      std::string mutant = bytes;
      if (trial % 2 == 0) {
        mutant.resize(std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(random));
      } else {
        for (int k = 0; k < 8; ++k)
          mutant[std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(random)] =
              static_cast<char>(random() & 0xff);
      }
      write_file(target, mutant);
      try {
        const auto soup = core::read_soup(target);
        for (const auto& t : soup.triangles)
          for (int i : t) ASSERT_TRUE(i >= 0 && i < static_cast<int>(soup.vertices.size()));
      } catch (const core::IoError& e) {
        EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos);
      }
    }
  }
}

TEST(MeshIo, EveryClosedSharedModelLoadsAndValidates) {
  for (const std::string folder : {"paper", "cad", "organic", "calibration"}) {
    const auto models = test::shared_models(folder);
    EXPECT_FALSE(models.empty()) << folder;
    for (const auto& path : models) {
      const auto loaded = core::load_mesh(path);
      EXPECT_TRUE(loaded.report.ok()) << path;
      EXPECT_GT(loaded.mesh.n_faces(), 0u) << path;
      EXPECT_GT(core::signed_volume(loaded.mesh), 0.0) << path;
    }
  }
}

TEST(MeshIo, EveryTrainingModelLoadsAndValidates) {
  const auto models = test::shared_models("train");
  EXPECT_FALSE(models.empty());
  for (const auto& path : models) EXPECT_TRUE(core::load_mesh(path).report.ok()) << path;
}

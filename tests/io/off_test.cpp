// Tests of the OFF reader and writer: exact parses of small hand-written files (every header
// prefix and their combinations, the dimension line, counts in odd places, comments, vertex and
// face colours of both kinds, polygons), exact writer output, round trips of every real OFF in
// ../shared/data, and atomic writes. The error messages are in malformed_obj_off_test.cpp.
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "normalkit/error.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Values = std::vector<double>;

const char* const real_offs[] = {
    "meshes/Wuson.off", "meshes/armadillo.off", "meshes/bunny00.off",      "meshes/camel.off",
    "meshes/cow.off",   "meshes/fandisk.off",   "meshes/polygon_mesh.off", "meshes/refined_elephant.off"};

Mesh read_text(std::string_view text) { return read_off(text, "test.off"); }

std::string file_text(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string written_off(const Mesh& mesh) {
  const std::filesystem::path path = test::temp_dir("off-write") / "mesh.off";
  write_mesh(path, mesh);
  return file_text(path);
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);) lines.push_back(line);
  return lines;
}

// ---- field-by-field mesh comparison, floats bit for bit

std::string show(const Vec3& v) {
  return "(" + std::to_string(v.x) + ", " + std::to_string(v.y) + ", " + std::to_string(v.z) + ")";
}
std::string show(const Vec2& v) { return "(" + std::to_string(v.x) + ", " + std::to_string(v.y) + ")"; }
std::string show(const std::string& s) { return "'" + s + "'"; }
template <typename Number>
std::string show(Number n) {
  return std::to_string(n);
}

bool same(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same(const Vec2& a, const Vec2& b) { return std::memcmp(&a, &b, sizeof a) == 0; }
template <typename T>
bool same(const T& a, const T& b) {
  return a == b;
}

template <typename T>
void expect_same(const std::vector<T>& actual, const std::vector<T>& expected, const std::string& what) {
  ASSERT_EQ(actual.size(), expected.size()) << what;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (!same(actual[i], expected[i])) {
      ADD_FAILURE() << what << " differ first at " << i << ": " << show(actual[i]) << ", expected "
                    << show(expected[i]);
      return;
    }
  }
}

// Checks one property exactly: name, type, values.
void expect_property(const Property& property, const char* name, ScalarType type, const Values& values) {
  EXPECT_EQ(property.name, name);
  EXPECT_EQ(property.type, type) << name;
  EXPECT_FALSE(property.is_list) << name;
  expect_same(property.values, values, name);
}

void expect_same_properties(const std::vector<Property>& actual, const std::vector<Property>& expected,
                            const std::string& what) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  for (std::size_t p = 0; p < expected.size(); ++p) {
    EXPECT_EQ(expected[p].name, actual[p].name) << what;
    EXPECT_EQ(expected[p].type, actual[p].type) << what << " " << expected[p].name;
    expect_same(actual[p].values, expected[p].values, what + " " + expected[p].name);
  }
}

void expect_same_mesh(const Mesh& actual, const Mesh& expected) {
  expect_same(actual.positions, expected.positions, "positions");
  expect_same(actual.indices, expected.indices, "indices");
  expect_same(actual.face_offsets, expected.face_offsets, "face_offsets");
  expect_same(actual.normals, expected.normals, "normals");
  expect_same(actual.normal_indices, expected.normal_indices, "normal_indices");
  expect_same(actual.texcoords, expected.texcoords, "texcoords");
  expect_same(actual.texcoord_indices, expected.texcoord_indices, "texcoord_indices");
  expect_same_properties(actual.vertex_properties, expected.vertex_properties, "vertex_properties");
  expect_same_properties(actual.face_properties, expected.face_properties, "face_properties");
  expect_same(actual.comments, expected.comments, "comments");
}

constexpr const char* three_vertices = "0 0 0\n1 0 0\n0 1 0\n";

// ---- reading

TEST(OffRead, PlainTriangles) {
  const Mesh mesh = read_text("OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0.5\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  expect_same(mesh.positions, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.5f}, {0, 1, 0}}, "positions");
  expect_same(mesh.indices, {0, 1, 2, 0, 2, 3}, "indices");
  EXPECT_TRUE(mesh.face_offsets.empty());
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_TRUE(mesh.texcoords.empty());
  EXPECT_TRUE(mesh.vertex_properties.empty());
  EXPECT_TRUE(mesh.face_properties.empty());
  EXPECT_TRUE(mesh.comments.empty());
}

TEST(OffRead, PolygonsFillFaceOffsets) {
  const Mesh mesh = read_text("OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n-1 0.5 0\n3 0 1 2\n4 0 1 2 3\n5 0 1 2 3 4\n");
  expect_same(mesh.face_offsets, {0, 3, 7, 12}, "face_offsets");
  expect_same(mesh.indices, {0, 1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 4}, "indices");
}

TEST(OffRead, IntegerVertexColoursAreUInt8) {
  const Mesh mesh = read_text("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 128\n0 1 0 0 0 255 0\n3 0 1 2\n");
  ASSERT_EQ(mesh.vertex_properties.size(), 4u);
  expect_property(mesh.vertex_properties[0], "red", ScalarType::UInt8, {255, 0, 0});
  expect_property(mesh.vertex_properties[1], "green", ScalarType::UInt8, {0, 255, 0});
  expect_property(mesh.vertex_properties[2], "blue", ScalarType::UInt8, {0, 0, 255});
  expect_property(mesh.vertex_properties[3], "alpha", ScalarType::UInt8, {255, 128, 0});
}

TEST(OffRead, RealVertexColoursAreFloat32AndMissingAlphaIsOpaque) {
  const Mesh mesh = read_text("COFF\n3 1 0\n0 0 0 1 0 0\n1 0 0 0.5 1 0 0.25\n0 1 0 0 0 1\n3 0 1 2\n");
  ASSERT_EQ(mesh.vertex_properties.size(), 4u);
  expect_property(mesh.vertex_properties[0], "red", ScalarType::Float32, {1, 0.5, 0});
  expect_property(mesh.vertex_properties[3], "alpha", ScalarType::Float32, {1, 0.25, 1});
  // Three integer components and no alpha at all: UInt8, no alpha column.
  const Mesh rgb = read_text("COFF\n3 1 0\n0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9\n3 0 1 2\n");
  ASSERT_EQ(rgb.vertex_properties.size(), 3u);
  expect_property(rgb.vertex_properties[2], "blue", ScalarType::UInt8, {3, 6, 9});
}

TEST(OffRead, NormalsAndTexcoordsPerVertex) {
  const Mesh normals = read_text("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0.6 0.8\n0 1 0 1 0 0\n3 0 1 2\n");
  expect_same(normals.normals, {{0, 0, 1}, {0, 0.6f, 0.8f}, {1, 0, 0}}, "normals");
  EXPECT_TRUE(normals.has_per_vertex_normals());

  const Mesh texcoords = read_text("STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0.5 1\n3 0 1 2\n");
  expect_same(texcoords.texcoords, {{0, 0}, {1, 0}, {0.5f, 1}}, "texcoords");
  EXPECT_TRUE(texcoords.texcoord_indices.empty());
}

TEST(OffRead, AllPrefixesTogetherInGeomviewOrder) {
  // x y z, normal, colour, texcoord — in that order, whatever order the prefixes are written in.
  for (const char* keyword : {"STCNOFF", "CNSTOFF", "NCSTOFF"}) {
    SCOPED_TRACE(keyword);
    const Mesh mesh = read_text(std::string(keyword) +
                                "\n3 1 0\n0 0 0  0 0 1  255 0 0  0.5 0.5\n1 0 0  0 1 0  0 255 0 1 0\n"
                                "0 1 0  1 0 0  0 0 255 0 1\n3 0 1 2\n");
    expect_same(mesh.positions, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "positions");
    expect_same(mesh.normals, {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}}, "normals");
    expect_same(mesh.texcoords, {{0.5f, 0.5f}, {1, 0}, {0, 1}}, "texcoords");
    ASSERT_EQ(mesh.vertex_properties.size(), 3u);
    expect_property(mesh.vertex_properties[1], "green", ScalarType::UInt8, {0, 255, 0});
  }
  const Mesh colour_normal =
      read_text("CNOFF\n3 1 0\n0 0 0 0 0 1 9 8 7\n1 0 0 0 0 1 1 2 3\n0 1 0 0 0 1 4 5 6\n3 0 1 2\n");
  expect_same(colour_normal.normals, {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}}, "normals");
  expect_property(colour_normal.vertex_properties[0], "red", ScalarType::UInt8, {9, 1, 4});
}

TEST(OffRead, DimensionLineAndCountsInEveryPlace) {
  const std::string body = std::string(three_vertices) + "3 0 1 2\n";
  for (const std::string header : {"OFF\n3 1 0\n", "OFF 3 1 0\n", "OFF3 1 0\n", "OFF\n3 1\n", "nOFF\n3\n3 1 0\n",
                                   "nOFF 3\n3 1 0\n", "OFF\n\n  3\t1   0  \n\n"}) {
    SCOPED_TRACE(header);
    const Mesh mesh = read_text(header + body);
    EXPECT_EQ(mesh.vertex_count(), 3u);
    expect_same(mesh.indices, {0, 1, 2}, "indices");
  }
}

TEST(OffRead, CrlfTabsAndByteOrderMark) {
  const Mesh mesh = read_text("\xEF\xBB\xBFOFF\r\n3\t1 0\r\n0 0 0\r\n1\t0 0\r\n0 1 0\r\n3 0 1 2\r\n");
  expect_same(mesh.positions, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "positions");
  expect_same(mesh.indices, {0, 1, 2}, "indices");
}

TEST(OffRead, HeaderCommentsAreKeptOthersSkipped) {
  const Mesh mesh = read_text(
      "# made by\nOFF # keyword\n#second\n3 1 0 # counts\n#  third\n\n0 0 0 # v0\n# dropped\n1 0 0\n0 1 0\n"
      "# in faces\n3 0 1 2 # f\n# at the end\n");
  expect_same(mesh.comments, {"made by", "keyword", "second", "counts", " third"}, "comments");
  expect_same(mesh.positions, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "positions");
}

TEST(OffRead, FaceColoursOfEveryKind) {
  const Mesh mesh = read_text(
      "OFF\n4 4 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
      "3 0 1 2 255 0 0\n"
      "3 0 2 3 0 255 0 128\n"
      "3 1 2 3\n"
      "3 0 1 3 7\n");
  ASSERT_EQ(mesh.face_properties.size(), 5u);
  // A face without r g b is opaque white; one without a colormap index has -1.
  expect_property(mesh.face_properties[0], "red", ScalarType::UInt8, {255, 0, 255, 255});
  expect_property(mesh.face_properties[1], "green", ScalarType::UInt8, {0, 255, 255, 255});
  expect_property(mesh.face_properties[2], "blue", ScalarType::UInt8, {0, 0, 255, 255});
  expect_property(mesh.face_properties[3], "alpha", ScalarType::UInt8, {255, 128, 255, 255});
  expect_property(mesh.face_properties[4], "color_index", ScalarType::Int32, {-1, -1, -1, 7});

  const Mesh real = read_text(std::string("OFF\n3 2 0\n") + three_vertices + "3 0 1 2 1 0 0\n3 2 1 0 0.5 0.5 0.5\n");
  ASSERT_EQ(real.face_properties.size(), 3u);
  expect_property(real.face_properties[0], "red", ScalarType::Float32, {1, 0.5});
}

TEST(OffRead, ExplicitlyEmptyMeshIsValid) {
  const Mesh mesh = read_text("OFF\n0 0 0\n");
  EXPECT_EQ(mesh.vertex_count(), 0u);
  EXPECT_EQ(mesh.face_count(), 0u);
}

TEST(OffRead, VerticesWithoutFaces) {
  const Mesh mesh = read_text(std::string("OFF\n3 0 0\n") + three_vertices);
  EXPECT_EQ(mesh.vertex_count(), 3u);
  EXPECT_EQ(mesh.face_count(), 0u);
}

TEST(OffReal, BunnyFirstVertexAndLastFace) {
  NK_REQUIRE_DATA("meshes/bunny00.off");
  const Mesh mesh = read_mesh(test::shared_data("meshes/bunny00.off"));
  EXPECT_EQ(mesh.vertex_count(), 37706u);
  EXPECT_EQ(mesh.face_count(), 75408u);
  EXPECT_TRUE(mesh.face_offsets.empty());
  expect_same(std::vector<Vec3>{mesh.positions.front()}, {{-0.167662f, -0.411917f, -0.0732205f}}, "first vertex");
  expect_same(std::vector<std::uint32_t>(mesh.indices.end() - 3, mesh.indices.end()), {37478, 37477, 5564},
              "last face");
}

TEST(OffReal, PolygonMeshCounts) {
  NK_REQUIRE_DATA("meshes/polygon_mesh.off");
  const Mesh mesh = read_mesh(test::shared_data("meshes/polygon_mesh.off"));
  EXPECT_EQ(mesh.vertex_count(), 16344u);
  EXPECT_EQ(mesh.face_count(), 32245u);
  expect_same(std::vector<Vec3>{mesh.positions.front()}, {{-251.5732f, -132.4941f, 38.05895f}}, "first vertex");
}

// ---- writing

TEST(OffWrite, ExactTextWithEveryAttribute) {
  Mesh mesh;
  mesh.comments = {"hand made"};
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  mesh.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  mesh.indices = {0, 1, 2, 3, 0, 2, 3};
  mesh.face_offsets = {0, 4, 7};
  mesh.vertex_properties = {{"red", ScalarType::UInt8, false, ScalarType::UInt8, {255, 0, 0, 10}, {}},
                            {"green", ScalarType::UInt8, false, ScalarType::UInt8, {0, 255, 0, 20}, {}},
                            {"blue", ScalarType::UInt8, false, ScalarType::UInt8, {0, 0, 255, 30}, {}},
                            {"alpha", ScalarType::UInt8, false, ScalarType::UInt8, {255, 255, 255, 40}, {}}};
  mesh.face_properties = {{"red", ScalarType::Float32, false, ScalarType::UInt8, {1, 0.5}, {}},
                          {"green", ScalarType::Float32, false, ScalarType::UInt8, {0, 0.25}, {}},
                          {"blue", ScalarType::Float32, false, ScalarType::UInt8, {0, 1}, {}}};
  expect_same(
      lines_of(written_off(mesh)),
      {"STCNOFF", "# hand made", "4 2 0", "0 0 0 0 0 1 255 0 0 255 0 0", "1 0 0 0 0 1 0 255 0 255 1 0",
       "1 1 0 0 0 1 0 0 255 255 1 1", "0 1 0 0 0 1 10 20 30 40 0 1", "4 0 1 2 3 1.0 0.0 0.0", "3 0 2 3 0.5 0.25 1.0"},
      "lines");
}

TEST(OffWrite, PlainMeshAndPerCornerAttributesLeftOut) {
  Mesh mesh;
  mesh.positions = {{0.1f, -2, 1e-7f}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {2, 1, 0};
  mesh.normals = {{0, 0, 1}};
  mesh.normal_indices = {0, 0, 0};  // per corner: OFF cannot hold it
  expect_same(lines_of(written_off(mesh)), {"OFF", "3 1 0", "0.1 -2 1e-07", "1 0 0", "0 1 0", "3 2 1 0"}, "lines");

  mesh.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  mesh.normal_indices.clear();
  expect_same(lines_of(written_off(mesh)),
              {"NOFF", "3 1 0", "0.1 -2 1e-07 0 0 1", "1 0 0 0 0 1", "0 1 0 0 0 1", "3 2 1 0"}, "lines");
}

TEST(OffWrite, EmptyMesh) { expect_same(lines_of(written_off(Mesh{})), {"OFF", "0 0 0"}, "lines"); }

// ---- round trips

void expect_round_trip(const Mesh& first) {
  const std::string text = written_off(first);
  const Mesh second = read_off(text, "second.off");
  expect_same_mesh(second, first);
  EXPECT_EQ(written_off(second), text);
}

TEST(OffRoundTrip, HandWrittenFilesWithEveryFeature) {
  const char* files[] = {
      "# a\n#b\nSTCNOFF\n3 2 0\n0.1 0.2 0.3 0 0 1 255 0 0 10 0.5 0.5\n1 0 0 0 1 0 0 255 0 0.25 1\n"
      "0 1 0 1 0 0 0 0 255 0 1\n3 0 1 2 1 0 0\n3 2 1 0\n",
      "COFF\n3 1 0\n0 0 0 1 0 0\n1 0 0 0.5 1 0 0.25\n0 1 0 0 0 1\n3 0 1 2 0.5 0.5 0.5 0.5\n",
      "OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n-1 0.5 0\n3 0 1 2 7\n4 0 1 2 3\n5 0 1 2 3 4 3\n",
      "OFF\n0 0 0\n",
  };
  for (const char* text : files) {
    SCOPED_TRACE(text);
    expect_round_trip(read_text(text));
  }
}

TEST(OffRoundTrip, EveryRealOff) {
  for (const char* relative : real_offs) {
    SCOPED_TRACE(relative);
    NK_REQUIRE_DATA(relative);
    expect_round_trip(read_mesh(test::shared_data(relative)));
  }
}

TEST(OffRoundTrip, AnObjThroughOffKeepsPositionsFacesAndColours) {
  const Mesh obj = read_obj("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 0.5\nv 1 1 1\nf 1 2 3 4\n", "colours.obj");
  const Mesh off = read_off(written_off(obj), "colours.off");
  expect_same(off.positions, obj.positions, "positions");
  expect_same(off.indices, obj.indices, "indices");
  expect_same(off.face_offsets, obj.face_offsets, "face_offsets");
  expect_same_properties(off.vertex_properties, obj.vertex_properties, "vertex colours");
}

// ---- atomic writes

TEST(OffWriteFiles, FailedWriteLeavesAnExistingFileUntouched) {
  const std::filesystem::path folder = test::temp_dir("off-keep-existing");
  const std::filesystem::path target = folder / "mesh.off";
  std::ofstream(target) << "original contents\n";
  Mesh bad;
  bad.positions = {{0, 0, 0}};
  bad.indices = {0, 0, 7};
  std::string message;
  try {
    write_mesh(target, bad);
  } catch (const Error& error) {
    message = error.what();
  }
  EXPECT_EQ(message, "cannot write OFF: vertex index 7 is out of range");
  EXPECT_EQ(file_text(target), "original contents\n");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), {}), 1) << "a temporary file was left behind";
}

TEST(OffWriteFiles, TargetThatIsADirectoryLeavesNothingBehind) {
  const std::filesystem::path folder = test::temp_dir("off-directory-target");
  const std::filesystem::path target = folder / "mesh.off";
  std::filesystem::create_directory(target);
  EXPECT_THROW(write_mesh(target, read_text(std::string("OFF\n3 1 0\n") + three_vertices + "3 0 1 2\n")), Error);
  EXPECT_TRUE(std::filesystem::is_directory(target));
  EXPECT_TRUE(std::filesystem::is_empty(target));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), {}), 1) << "a temporary file was left behind";
}

}  // namespace
}  // namespace nk

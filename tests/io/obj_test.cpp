// Tests of the OBJ reader and writer: exact parses of small hand-written files (every corner
// form, relative indices, polygons, colours, continuation lines, groups, objects, materials,
// smoothing groups, comments, kept statements), exact writer output, round trips of every
// real OBJ in ../shared/data, tinyobjloader as an independent oracle on the same files, and
// atomic writes. The error messages are in malformed_obj_off_test.cpp.
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tiny_obj_loader.h>

#include "normalkit/error.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Indices = std::vector<std::uint32_t>;
using Ids = std::vector<std::int32_t>;
using Strings = std::vector<std::string>;

const char* const real_objs[] = {"meshes/WusonOBJ.obj", "meshes/spider.obj", "meshes/concave_polygon.obj",
                                 "meshes/box.obj", "meshes/cube_usemtl.obj"};

Mesh read_text(std::string_view text) { return read_obj(text, "test.obj"); }

std::string file_text(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string written_obj(const Mesh& mesh) {
  const std::filesystem::path path = test::temp_dir("obj-write") / "mesh.obj";
  write_mesh(path, mesh);
  return file_text(path);
}

using nk::test::error_of;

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

void expect_same_properties(const std::vector<Property>& actual, const std::vector<Property>& expected,
                            const std::string& what) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  for (std::size_t p = 0; p < expected.size(); ++p) {
    EXPECT_EQ(expected[p].name, actual[p].name) << what;
    EXPECT_EQ(expected[p].type, actual[p].type) << what << " " << expected[p].name;
    EXPECT_EQ(expected[p].is_list, actual[p].is_list) << what;
    expect_same(actual[p].values, expected[p].values, what + " " + expected[p].name);
    expect_same(actual[p].list_offsets, expected[p].list_offsets, what + " list offsets");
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
  EXPECT_EQ(expected.extra_elements.size(), actual.extra_elements.size());
  expect_same(actual.face_smoothing_groups, expected.face_smoothing_groups, "face_smoothing_groups");
  expect_same(actual.face_materials, expected.face_materials, "face_materials");
  expect_same(actual.face_groups, expected.face_groups, "face_groups");
  expect_same(actual.material_names, expected.material_names, "material_names");
  expect_same(actual.group_names, expected.group_names, "group_names");
  expect_same(actual.group_is_object, expected.group_is_object, "group_is_object");
  expect_same(actual.material_libraries, expected.material_libraries, "material_libraries");
  expect_same(actual.comments, expected.comments, "comments");
  expect_same(actual.obj_info, expected.obj_info, "obj_info");
  expect_same(actual.obj_extra_statements, expected.obj_extra_statements, "obj_extra_statements");
  EXPECT_EQ(expected.source_encoding, actual.source_encoding);
}

constexpr const char* triangle_data =
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 0 1 0\n"
    "vt 0 0\n"
    "vt 1 0\n"
    "vt 0 1\n"
    "vn 0 0 1\n"
    "vn 0 0 -1\n";

// ---- reading

TEST(ObjRead, PositionsTexcoordsNormals) {
  const Mesh mesh = read_text(std::string(triangle_data) + "f 1 2 3\n");
  expect_same(mesh.positions, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "positions");
  expect_same(mesh.texcoords, {{0, 0}, {1, 0}, {0, 1}}, "texcoords");
  expect_same(mesh.normals, {{0, 0, 1}, {0, 0, -1}}, "normals");
  expect_same(mesh.indices, {0, 1, 2}, "indices");
  EXPECT_TRUE(mesh.face_offsets.empty());
  EXPECT_TRUE(mesh.texcoord_indices.empty());
  EXPECT_TRUE(mesh.normal_indices.empty());
  EXPECT_TRUE(mesh.face_groups.empty());
  EXPECT_TRUE(mesh.face_materials.empty());
  EXPECT_TRUE(mesh.face_smoothing_groups.empty());
  EXPECT_TRUE(mesh.vertex_properties.empty());
  EXPECT_TRUE(mesh.comments.empty());
}

TEST(ObjRead, EveryCornerForm) {
  const Mesh texcoords = read_text(std::string(triangle_data) + "f 3/1 1/2 2/3\n");
  expect_same(texcoords.indices, {2, 0, 1}, "v/t indices");
  expect_same(texcoords.texcoord_indices, {0, 1, 2}, "v/t texcoord_indices");
  EXPECT_TRUE(texcoords.normal_indices.empty());

  const Mesh normals = read_text(std::string(triangle_data) + "f 1//2 2//1 3//2\n");
  expect_same(normals.indices, {0, 1, 2}, "v//n indices");
  expect_same(normals.normal_indices, {1, 0, 1}, "v//n normal_indices");
  EXPECT_TRUE(normals.texcoord_indices.empty());

  const Mesh both = read_text(std::string(triangle_data) + "f 1/3/1 2/2/2 3/1/1\n");
  expect_same(both.texcoord_indices, {2, 1, 0}, "v/t/n texcoord_indices");
  expect_same(both.normal_indices, {0, 1, 0}, "v/t/n normal_indices");
}

TEST(ObjRead, NegativeIndicesCountBackFromTheLatest) {
  const Mesh mesh = read_text(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\n"
      "f -3/-1 -2/-1 -1/-1\n"
      "v 1 1 0\nvt 0.25 0.75\n"
      "f -1/-2 -3/-1 -2/-2\n");
  expect_same(mesh.indices, {0, 1, 2, 3, 1, 2}, "indices");
  expect_same(mesh.texcoord_indices, {0, 0, 0, 0, 1, 0}, "texcoord_indices");
}

TEST(ObjRead, PolygonsFillFaceOffsetsOnlyWhenNeeded) {
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\n";
  const Mesh mixed = read_text(vertices + "f 1 2 3\nf 1 2 3 4\nf 1 2 3 4 5\n");
  expect_same(mixed.face_offsets, {0, 3, 7, 12}, "face_offsets");
  expect_same(mixed.indices, {0, 1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 4}, "indices");
  EXPECT_EQ(mixed.face_count(), 3u);

  const Mesh quad_first = read_text(vertices + "f 4 3 2 1\nf 1 2 3\nf 5 1 4\n");
  expect_same(quad_first.face_offsets, {0, 4, 7, 10}, "face_offsets");

  const Mesh triangles = read_text(vertices + "f 1 2 3\nf 1 3 4\n");
  EXPECT_TRUE(triangles.face_offsets.empty());
  EXPECT_EQ(triangles.face_count(), 2u);
}

TEST(ObjRead, VertexColoursBecomeFloatProperties) {
  const Mesh mesh = read_text("v 0 0 0\nv 1 0 0 1 0.5 0.25\nv 0 1 0\nf 1 2 3\n");
  ASSERT_EQ(mesh.vertex_properties.size(), 3u);
  const char* names[] = {"red", "green", "blue"};
  const std::vector<double> values[] = {{1, 1, 1}, {1, 0.5, 1}, {1, 0.25, 1}};
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(mesh.vertex_properties[c].name, names[c]);
    EXPECT_EQ(mesh.vertex_properties[c].type, ScalarType::Float32);
    EXPECT_FALSE(mesh.vertex_properties[c].is_list);
    expect_same(mesh.vertex_properties[c].values, values[c], names[c]);
  }
}

TEST(ObjRead, WeightAndThirdTexcoordAreDropped) {
  const Mesh mesh = read_text("v 1 2 3 0.5\nv 4 5 6\nv 7 8 9 1\nvt 0.5\nvt 0.1 0.2 0.3\nf 1 2 3\n");
  expect_same(mesh.positions, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}}, "positions");
  EXPECT_TRUE(mesh.vertex_properties.empty());
  expect_same(mesh.texcoords, {{0.5f, 0}, {0.1f, 0.2f}}, "texcoords");
}

TEST(ObjRead, NumbersAreCorrectlyRoundedFloats) {
  const Mesh mesh = read_text("v +1 -2.5e1 .5\nv 0.1 1e-50 3.4028234e38\nv 1.17549435e-38 1e-45 -0\n");
  expect_same(mesh.positions, {{1, -25, 0.5f}, {0.1f, 0, 3.4028234e38f}, {1.17549435e-38f, 1e-45f, -0.0f}},
              "positions");
  EXPECT_TRUE(std::signbit(mesh.positions[2].z));
}

TEST(ObjRead, ContinuationLinesCrlfAndTabs) {
  const Mesh mesh = read_text("v\t0 0 0\r\nv 1 \\\r\n  0 0\r\nv 0\t1 0\r\nf 1 2 \\\n3\r\n\tf\t3 2 1 \r\n");
  expect_same(mesh.positions, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "positions");
  expect_same(mesh.indices, {0, 1, 2, 2, 1, 0}, "indices");
  // Lines keep their physical numbers after a continuation: the bad v is on line 7.
  EXPECT_EQ(error_of([] { read_text("v 0 0 0\nv 1 \\\n 0 0\nv 0 1 0\nf 1 2 \\\n3\nv 1 1\n"); }),
            "test.obj:7: v needs x y z, optionally followed by w or by a colour r g b; found 2 numbers");
}

TEST(ObjRead, ByteOrderMarkAndTrailingCommentsAreSkipped) {
  const Mesh mesh = read_text("\xEF\xBB\xBFv 0 0 0 # origin\nv 1 0 0\nv 0 1 0\nf 1 2 3 # the face\n");
  EXPECT_EQ(mesh.positions.size(), 3u);
  expect_same(mesh.indices, {0, 1, 2}, "indices");
}

constexpr const char* organised_obj =
    "mtllib a.mtl\n"
    "mtllib b c.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
    "f 1 2 3\n"
    "g left\n"
    "usemtl red\n"
    "s 1\n"
    "f 1 2 3\n"
    "o thing\n"
    "f 2 4 3\n"
    "usemtl blue\n"
    "s off\n"
    "f 1 2 4\n"
    "g left\n"
    "usemtl red\n"
    "s 7\n"
    "f 1 3 4\n"
    "g\n"
    "usemtl\n"
    "g  never used \n"
    "usemtl never_used\n"
    "g\n"
    "usemtl\n"
    "f 1 2 3\n";

TEST(ObjRead, GroupsObjectsMaterialsSmoothingGroups) {
  const Mesh mesh = read_text(organised_obj);
  expect_same(mesh.face_groups, {-1, 0, 1, 1, 0, -1}, "face_groups");
  expect_same(mesh.group_names, {"left", "thing"}, "group_names");
  expect_same(mesh.group_is_object, {0, 1}, "group_is_object");
  expect_same(mesh.face_materials, {-1, 0, 0, 1, 0, -1}, "face_materials");
  expect_same(mesh.material_names, {"red", "blue"}, "material_names");
  expect_same(mesh.face_smoothing_groups, {0, 1, 1, 0, 7, 7}, "face_smoothing_groups");
  expect_same(mesh.material_libraries, {"a.mtl", "b c.mtl"}, "material_libraries");
}

// Exporters write `s on` (and mixed case); Blender's importer takes anything but off and 0 as
// smooth. On is group 1, and writes back as `s 1` (and off, in any case, as `s off`).
TEST(ObjRead, SmoothingOnIsGroupOneInAnyCaseAndWritesBackAsOne) {
  const std::string triangles = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const Mesh mesh =
      read_text(triangles + "s on\nf 1 2 3\ns OFF\nf 1 3 2\ns On\nf 2 1 3\ns 4\nf 3 2 1\ns Off\nf 1 2 3\n");
  expect_same(mesh.face_smoothing_groups, {1, 0, 1, 4, 0}, "face_smoothing_groups");
  const std::string written = written_obj(mesh);
  std::vector<std::string> statements;
  for (std::size_t at = written.find("\ns "); at != std::string::npos; at = written.find("\ns ", at + 1))
    statements.push_back(written.substr(at + 1, written.find('\n', at + 1) - at - 1));
  expect_same(statements, {"s 1", "s off", "s 1", "s 4", "s off"}, "written s statements");
  expect_same(read_text(written).face_smoothing_groups, mesh.face_smoothing_groups, "round trip");
  EXPECT_EQ(error_of([&] { read_text(triangles + "s onn\nf 1 2 3\n"); }),
            "test.obj:4: s needs a smoothing group number, 'off' or 'on'; found 'onn'");
}

TEST(ObjRead, GroupsFromGOnlyLeaveGroupIsObjectEmpty) {
  const Mesh mesh = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\ng one\nf 1 2 3\ng two words\nf 3 2 1\n");
  expect_same(mesh.face_groups, {0, 1}, "face_groups");
  expect_same(mesh.group_names, {"one", "two words"}, "group_names");
  EXPECT_TRUE(mesh.group_is_object.empty());
  EXPECT_TRUE(mesh.face_smoothing_groups.empty());
  EXPECT_TRUE(mesh.face_materials.empty());
}

TEST(ObjRead, OnlyHeaderCommentsAreKept) {
  const Mesh mesh = read_text("# first\n#second\n#\n\n#  indented\nv 0 0 0\n# later: dropped\nv 1 0 0\nv 0 1 0\n");
  expect_same(mesh.comments, {"first", "second", "", " indented"}, "comments");
}

TEST(ObjRead, UnmodelledStatementsAreKeptWithAbsoluteLineAndPointIndices) {
  const Mesh mesh = read_text(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 1\n"
      "l 1 -1\n"
      "l 1/1 2/-1\n"
      "p -3 2\n"
      "vp 0.5 0.5\n"
      "curv 0.0 1.0 1 2\n"
      "  cstype   bspline  \n"
      "fo 1 2 3\n");
  expect_same(mesh.obj_extra_statements,
              {"l 1 3", "l 1/1 2/2", "p 1 2", "vp 0.5 0.5", "curv 0.0 1.0 1 2", "cstype   bspline"},
              "obj_extra_statements");
  expect_same(mesh.indices, {0, 1, 2}, "fo is a face");
}

TEST(ObjRead, FacesWithoutTexcoordsOrNormalsPointAtOneFiller) {
  const Mesh normals = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2 4 3\n");
  expect_same(normals.normals, {{0, 0, 1}, {0, 0, 0}}, "normals");
  expect_same(normals.normal_indices, {0, 0, 0, 1, 1, 1}, "normal_indices");

  const Mesh texcoords = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.5 0.5\nf 1 2 3\nf 2/1 4/1 3/1\n");
  expect_same(texcoords.texcoords, {{0.5f, 0.5f}, {0, 0}}, "texcoords");
  expect_same(texcoords.texcoord_indices, {1, 1, 1, 0, 0, 0}, "texcoord_indices");
}

TEST(ObjRead, PerVertexReferencesBecomePerVertexAttributes) {
  const std::string data = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\n";
  const Mesh per_vertex = read_text(data + "f 1//1 2//2 3//3\n");
  EXPECT_TRUE(per_vertex.normal_indices.empty());
  EXPECT_TRUE(per_vertex.has_per_vertex_normals());
  const Mesh per_corner = read_text(data + "f 1//2 2//1 3//3\n");
  expect_same(per_corner.normal_indices, {1, 0, 2}, "normal_indices");
  EXPECT_FALSE(per_corner.has_per_vertex_normals());
}

TEST(ObjRead, APointCloudHasNoFaces) {
  const Mesh mesh = read_text("v 0 0 0\nvn 0 0 1\nv 1 0 0\nvn 1 0 0\n");
  EXPECT_EQ(mesh.vertex_count(), 2u);
  EXPECT_EQ(mesh.face_count(), 0u);
  EXPECT_TRUE(mesh.has_per_vertex_normals());
}

// ---- real files, exact facts checked by hand

TEST(ObjReal, BoxQuadsCommentsObjectAndMaterial) {
  NK_REQUIRE_DATA("meshes/box.obj");
  const Mesh mesh = read_mesh(test::shared_data("meshes/box.obj"));
  EXPECT_EQ(mesh.vertex_count(), 8u);
  expect_same(mesh.face_offsets, {0, 4, 8, 12, 16, 20, 24}, "face_offsets");
  expect_same(mesh.indices, {3, 2, 1, 0, 1, 5, 4, 0, 2, 6, 5, 1, 7, 6, 2, 3, 4, 7, 3, 0, 5, 6, 7, 4}, "indices");
  expect_same(mesh.comments,
              {"\t                Vertices: 8", "\t                  Points: 0", "\t                   Lines: 0",
               "\t                   Faces: 6", "\t               Materials: 1"},
              "comments");
  expect_same(mesh.group_names, {"1"}, "group_names");
  expect_same(mesh.group_is_object, {1}, "group_is_object");
  expect_same(mesh.face_groups, {0, 0, 0, 0, 0, 0}, "face_groups");
  expect_same(mesh.material_names, {"Default"}, "material_names");
  expect_same(mesh.face_materials, {0, 0, 0, 0, 0, 0}, "face_materials");
}

TEST(ObjReal, CubeUsemtlMaterialsInOrderOfFirstUse) {
  NK_REQUIRE_DATA("meshes/cube_usemtl.obj");
  const Mesh mesh = read_mesh(test::shared_data("meshes/cube_usemtl.obj"));
  expect_same(mesh.material_libraries, {"cube_usemtl.mtl"}, "material_libraries");
  expect_same(mesh.material_names, {"mtl3", "mtl", "mtl2"}, "material_names");
  expect_same(mesh.face_materials, {0, 0, 1, 1, 1, 2, 2, 2, 2, 1, 1, 1}, "face_materials");
  expect_same(mesh.group_names, {"cube"}, "group_names");
  EXPECT_EQ(mesh.normals.size(), 6u);
  Indices normal_indices;  // every face of the file uses one vn for its three corners
  for (const std::uint32_t normal : {1, 1, 5, 5, 2, 2, 4, 4, 3, 3, 0, 0})
    normal_indices.insert(normal_indices.end(), 3, normal);
  expect_same(mesh.normal_indices, normal_indices, "normal_indices");
}

TEST(ObjReal, ConcavePolygonIsOneFaceOf66Corners) {
  NK_REQUIRE_DATA("meshes/concave_polygon.obj");
  const Mesh mesh = read_mesh(test::shared_data("meshes/concave_polygon.obj"));
  expect_same(mesh.face_offsets, {0, 66}, "face_offsets");
  EXPECT_EQ(mesh.indices.front(), 26u);
  EXPECT_EQ(mesh.indices.back(), 30u);
  EXPECT_EQ(mesh.comments.size(), 6u);
  EXPECT_EQ(mesh.comments[3], "\tLightWave3D OBJ Export v2.3");
  expect_same(mesh.group_names, {"default"}, "group_names");  // the later g wins over o
  expect_same(mesh.face_smoothing_groups, {1}, "face_smoothing_groups");
}

TEST(ObjReal, SpiderGroupsAndSmoothingGroups) {
  NK_REQUIRE_DATA("meshes/spider.obj");
  const Mesh mesh = read_mesh(test::shared_data("meshes/spider.obj"));
  EXPECT_EQ(mesh.face_count(), 1368u);
  EXPECT_EQ(mesh.group_names.size(), 19u);
  EXPECT_EQ(mesh.group_names.front(), "HLeib01");
  EXPECT_EQ(mesh.group_names.back(), "Duplicate05");
  expect_same(mesh.material_names, {"HLeibTex", "Skin", "BeinTex", "Augentex"},
              "material_names");  // Brusttex of the .mtl is unused
  EXPECT_EQ(mesh.face_smoothing_groups.size(), 1368u);
  EXPECT_EQ(mesh.face_smoothing_groups[0], 1u);
  expect_same(mesh.comments, {"Wavefront OBJ exported by MilkShape 3D"}, "comments");
}

// ---- writing

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);) lines.push_back(line);
  return lines;
}

TEST(ObjWrite, ExactText) {
  Mesh mesh;
  mesh.comments = {"made by hand", ""};
  mesh.material_libraries = {"scene.mtl"};
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0.5f}};
  mesh.texcoords = {{0, 0}, {1, 0.25f}};
  mesh.normals = {{0, 0, 1}};
  mesh.indices = {0, 1, 2, 1, 3, 2, 0};
  mesh.face_offsets = {0, 3, 7};
  mesh.texcoord_indices = {0, 1, 0, 1, 1, 0, 0};
  mesh.normal_indices = {0, 0, 0, 0, 0, 0, 0};
  mesh.face_groups = {0, 1};
  mesh.group_names = {"base", "lid"};
  mesh.group_is_object = {0, 1};
  mesh.face_materials = {-1, 0};
  mesh.material_names = {"steel"};
  mesh.face_smoothing_groups = {0, 3};
  mesh.obj_extra_statements = {"l 1 4"};
  expect_same(lines_of(written_obj(mesh)),
              {"# made by hand", "#", "mtllib scene.mtl", "v 0 0 0", "v 1 0 0", "v 0 1 0", "v 1 1 0.5", "vt 0 0",
               "vt 1 0.25", "vn 0 0 1", "g base", "s off", "f 1/1/1 2/2/1 3/1/1", "o lid", "usemtl steel", "s 3",
               "f 2/2/1 4/2/1 3/1/1 1/1/1", "l 1 4"},
              "lines");
}

TEST(ObjWrite, PerVertexAttributesAreReferencedByVertexIndex) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.normals = {{0, 0, 1}, {0, 0.6f, 0.8f}, {-0.0f, 0, 1}};
  mesh.texcoords = {{0, 0}, {1, 0}, {0, 1}};
  mesh.indices = {0, 1, 2};
  mesh.vertex_properties = {{"red", ScalarType::UInt8, false, ScalarType::UInt8, {255, 0, 51}, {}},
                            {"green", ScalarType::UInt8, false, ScalarType::UInt8, {0, 255, 51}, {}},
                            {"blue", ScalarType::UInt8, false, ScalarType::UInt8, {0, 0, 51}, {}},
                            {"quality", ScalarType::Float32, false, ScalarType::UInt8, {1, 2, 3}, {}}};
  expect_same(lines_of(written_obj(mesh)),
              {"v 0 0 0 1 0 0", "v 1 0 0 0 1 0", "v 0 1 0 0.2 0.2 0.2", "vt 0 0", "vt 1 0", "vt 0 1", "vn 0 0 1",
               "vn 0 0.6 0.8", "vn -0 0 1", "f 1/1/1 2/2/2 3/3/3"},
              "lines");
}

TEST(ObjWrite, PositionsOnly) {
  Mesh mesh;
  mesh.positions = {{0.1f, -2, 1e-7f}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {2, 1, 0};
  expect_same(lines_of(written_obj(mesh)), {"v 0.1 -2 1e-07", "v 1 0 0", "v 0 1 0", "f 3 2 1"}, "lines");
}

TEST(ObjWrite, RefusesAMeshWithOutOfRangeIndices) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 3};
  const std::filesystem::path path = test::temp_dir("obj-bad-write") / "bad.obj";
  EXPECT_EQ(error_of([&] { write_mesh(path, mesh); }),
            path.string() + ": cannot write OBJ: vertex index 3 is out of range");
  EXPECT_FALSE(std::filesystem::exists(path));
}

// ---- round trips

TEST(ObjRoundTrip, HandWrittenFileWithEveryFeature) {
  const Mesh first = read_text(std::string("# header\n") + organised_obj +
                               "v 0.5 0.5 0.5 0.25 0.5 0.75\nvt 0.125 0.5\nvn 0 0 1\nf 5/1/1 1/1/1 2/1/1 3/1/1\n"
                               "l 1 2\ncstype bezier\n");
  const std::string text = written_obj(first);
  const Mesh second = read_obj(text, "second.obj");
  expect_same_mesh(second, first);
  EXPECT_EQ(written_obj(second), text);
}

TEST(ObjRoundTrip, EveryRealObj) {
  for (const char* relative : real_objs) {
    SCOPED_TRACE(relative);
    NK_REQUIRE_DATA(relative);
    const Mesh first = read_mesh(test::shared_data(relative));
    const std::string text = written_obj(first);
    const Mesh second = read_obj(text, "second.obj");
    expect_same_mesh(second, first);
    EXPECT_EQ(written_obj(second), text);
  }
}

// ---- tinyobjloader as an independent oracle

struct OracleFace {
  std::vector<int> positions, texcoords, normals;
  int material = -1;
  unsigned smoothing_group = 0;
  std::string group;
};

// What our mesh says for texcoord / normal of corner `corner`, in tinyobjloader's terms (-1 = none).
int attribute_index(const Mesh& mesh, const Indices& stream, std::size_t value_count, std::size_t corner) {
  if (!stream.empty()) return int(stream[corner]);
  return value_count == mesh.vertex_count() && value_count > 0 ? int(mesh.indices[corner]) : -1;
}

void expect_matches_tinyobjloader(const Mesh& mesh, const tinyobj::ObjReader& reader) {
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  ASSERT_EQ(attrib.vertices.size(), 3 * mesh.positions.size());
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    ASSERT_EQ(attrib.vertices[3 * v], mesh.positions[v].x) << "vertex " << v;
    ASSERT_EQ(attrib.vertices[3 * v + 1], mesh.positions[v].y) << "vertex " << v;
    ASSERT_EQ(attrib.vertices[3 * v + 2], mesh.positions[v].z) << "vertex " << v;
  }
  ASSERT_EQ(attrib.texcoords.size(), 2 * mesh.texcoords.size());
  for (std::size_t t = 0; t < mesh.texcoords.size(); ++t) {
    ASSERT_EQ(attrib.texcoords[2 * t], mesh.texcoords[t].x) << "texcoord " << t;
    ASSERT_EQ(attrib.texcoords[2 * t + 1], mesh.texcoords[t].y) << "texcoord " << t;
  }
  ASSERT_EQ(attrib.normals.size(), 3 * mesh.normals.size());
  for (std::size_t n = 0; n < mesh.normals.size(); ++n) {
    ASSERT_EQ(attrib.normals[3 * n], mesh.normals[n].x) << "normal " << n;
    ASSERT_EQ(attrib.normals[3 * n + 1], mesh.normals[n].y) << "normal " << n;
    ASSERT_EQ(attrib.normals[3 * n + 2], mesh.normals[n].z) << "normal " << n;
  }
  const Property* red = nullptr;
  for (const Property& property : mesh.vertex_properties)
    if (property.name == "red") red = &property;
  if (red) {
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
      ASSERT_EQ(attrib.colors[3 * v], float(red->values[v])) << "red of vertex " << v;
  }

  // tinyobjloader splits faces into shapes at g and o; concatenated, they are in file order.
  std::vector<std::string> known_materials;
  for (const tinyobj::material_t& material : reader.GetMaterials()) known_materials.push_back(material.name);
  std::size_t face = 0, corner = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    std::size_t shape_corner = 0;
    for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face) {
      ASSERT_LT(face, mesh.face_count());
      const std::size_t size = shape.mesh.num_face_vertices[f];
      ASSERT_EQ(size, mesh.view().face_size(face)) << "face " << face;
      for (std::size_t c = 0; c < size; ++c, ++corner, ++shape_corner) {
        const tinyobj::index_t& index = shape.mesh.indices[shape_corner];
        ASSERT_EQ(index.vertex_index, int(mesh.indices[corner])) << "corner " << corner;
        ASSERT_EQ(index.texcoord_index, attribute_index(mesh, mesh.texcoord_indices, mesh.texcoords.size(), corner))
            << "corner " << corner;
        ASSERT_EQ(index.normal_index, attribute_index(mesh, mesh.normal_indices, mesh.normals.size(), corner))
            << "corner " << corner;
      }
      // Material ids differ in meaning (ours: order of use; tinyobjloader's: order in the .mtl,
      // -1 for names the .mtl lacks), so compare names.
      const int oracle_material = shape.mesh.material_ids[f];
      const std::string expected_material = oracle_material >= 0 ? known_materials[oracle_material] : "";
      std::string our_material = mesh.face_materials.empty() || mesh.face_materials[face] < 0
                                     ? ""
                                     : mesh.material_names[mesh.face_materials[face]];
      if (std::find(known_materials.begin(), known_materials.end(), our_material) == known_materials.end())
        our_material.clear();
      ASSERT_EQ(expected_material, our_material) << "material of face " << face;
      const unsigned our_smoothing = mesh.face_smoothing_groups.empty() ? 0 : mesh.face_smoothing_groups[face];
      ASSERT_EQ(shape.mesh.smoothing_group_ids[f], our_smoothing) << "smoothing group of face " << face;
      const std::string our_group =
          mesh.face_groups.empty() || mesh.face_groups[face] < 0 ? "" : mesh.group_names[mesh.face_groups[face]];
      ASSERT_EQ(shape.name, our_group) << "group of face " << face;
    }
  }
  EXPECT_EQ(face, mesh.face_count());
}

tinyobj::ObjReaderConfig oracle_config() {
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  config.vertex_color = true;
  return config;
}

TEST(ObjOracle, EveryRealObjMatchesTinyobjloader) {
  for (const char* relative : real_objs) {
    SCOPED_TRACE(relative);
    NK_REQUIRE_DATA(relative);
    const std::filesystem::path path = test::shared_data(relative);
    tinyobj::ObjReader reader;
    ASSERT_TRUE(reader.ParseFromFile(path.string(), oracle_config())) << reader.Error();
    expect_matches_tinyobjloader(read_mesh(path), reader);
  }
}

TEST(ObjOracle, HandWrittenFileMatchesTinyobjloader) {
  // Relative indices, colours with a default, polygons, groups, objects, materials, smoothing.
  const std::string text =
      "v 0 0 0 1 0 0\nv 1 0 0\nv 1 1 0 0.5 0.25 0.125\nv 0 1 0 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
      "g first\nusemtl m1\ns 2\nf 1/1/1 2/2/1 3/3/1 4/3/1\n"
      "o second\nusemtl m2\ns off\nf -4/-3/-1 -2/-1/-1 -1/-2/-1\n"
      "v 2 2 2\nf -1/1/1 -3/2/1 -4/3/1\n";
  tinyobj::ObjReader reader;
  ASSERT_TRUE(reader.ParseFromString(text, "newmtl m1\nnewmtl m2\n", oracle_config())) << reader.Error();
  expect_matches_tinyobjloader(read_text(text), reader);
}

// ---- atomic writes

TEST(ObjWriteFiles, TargetThatIsADirectoryLeavesNothingBehind) {
  const std::filesystem::path folder = test::temp_dir("obj-directory-target");
  const std::filesystem::path target = folder / "mesh.obj";
  std::filesystem::create_directory(target);
  const Mesh mesh = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_THROW(write_mesh(target, mesh), Error);
  EXPECT_TRUE(std::filesystem::is_directory(target));
  EXPECT_TRUE(std::filesystem::is_empty(target));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), {}), 1) << "a temporary file was left behind";
}

TEST(ObjWriteFiles, UnwritableFolderGivesAnErrorAndNoFile) {
  const Mesh mesh = read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::filesystem::path missing_folder = test::temp_dir("obj-missing") / "no" / "such" / "mesh.obj";
  EXPECT_THROW(write_mesh(missing_folder, mesh), Error);
  EXPECT_FALSE(std::filesystem::exists(missing_folder.parent_path()));
  // /proc refuses new files even to root, where permission bits do not.
  EXPECT_THROW(write_mesh("/proc/normalkit-test-mesh.obj", mesh), Error);
  EXPECT_FALSE(std::filesystem::exists("/proc/normalkit-test-mesh.obj"));
  if (::geteuid() != 0) {
    const std::filesystem::path folder = test::temp_dir("obj-read-only");
    std::filesystem::permissions(folder, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
    EXPECT_THROW(write_mesh(folder / "mesh.obj", mesh), Error);
    std::filesystem::permissions(folder, std::filesystem::perms::owner_all);
    EXPECT_TRUE(std::filesystem::is_empty(folder));
  }
}

TEST(ObjWriteFiles, FailedWriteLeavesAnExistingFileUntouched) {
  const std::filesystem::path folder = test::temp_dir("obj-keep-existing");
  const std::filesystem::path target = folder / "mesh.obj";
  std::ofstream(target) << "original contents\n";
  Mesh bad;
  bad.positions = {{0, 0, 0}};
  bad.indices = {0, 0, 7};
  EXPECT_THROW(write_mesh(target, bad), Error);
  EXPECT_EQ(file_text(target), "original contents\n");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), {}), 1) << "a temporary file was left behind";
}

}  // namespace
}  // namespace nk

// Tests of nk::split_vertices: the cube flat (24 vertices) and smooth (8, unchanged), exact
// numbering, merging of identical tuples (+0 and -0 too), per-corner texcoords, every vertex
// attribute carried, the many-copies path of a wide fan, a random mesh against a std::map
// oracle, and the errors.
#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <tuple>

#include <gtest/gtest.h>

#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/split.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Indices = std::vector<std::uint32_t>;

using nk::test::error_of;

// Unit cube as 6 quads, counter-clockwise seen from outside.
Mesh cube_quads() {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  mesh.indices = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  mesh.face_offsets = {0, 4, 8, 12, 16, 20, 24};
  return mesh;
}

// Corner normals = the face normal of each corner's face (flat shading).
std::vector<Vec3> flat_corner_normals(const Mesh& mesh) {
  const std::vector<Vec3> faces = face_normals(mesh.view());
  std::vector<Vec3> corners(mesh.indices.size());
  const MeshView view = mesh.view();
  for (std::size_t f = 0; f < view.face_count(); ++f)
    for (std::size_t c = view.face_begin(f); c < view.face_end(f); ++c) corners[c] = faces[f];
  return corners;
}

// Corner normals = the vertex normal of each corner's vertex (smooth shading).
std::vector<Vec3> smooth_corner_normals(const Mesh& mesh) {
  const std::vector<Vec3> vertices = vertex_normals(mesh.view());
  std::vector<Vec3> corners;
  for (const std::uint32_t v : mesh.indices) corners.push_back(vertices[v]);
  return corners;
}

// The rules of split.hpp, the slow and obvious way: a std::map from (vertex, tuple bits) to
// new vertex, with new vertices ordered by old vertex and then by first corner.
std::uint32_t bits(float value) { return value == 0.0f ? 0u : std::bit_cast<std::uint32_t>(value); }
using TupleKey = std::tuple<std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t>;

Indices expected_indices(const Mesh& mesh, const std::vector<Vec3>& normals, const std::vector<Vec2>& corner_uv = {}) {
  std::vector<std::vector<TupleKey>> tuples_of_vertex(mesh.vertex_count());
  std::vector<TupleKey> key_of_corner;
  for (std::size_t c = 0; c < mesh.indices.size(); ++c) {
    const Vec3& n = normals[c];
    const Vec2 uv = corner_uv.empty() ? Vec2{} : corner_uv[c];
    const TupleKey key{mesh.indices[c], bits(n.x), bits(n.y), bits(n.z), bits(uv.x), bits(uv.y)};
    key_of_corner.push_back(key);
    auto& seen = tuples_of_vertex[mesh.indices[c]];
    if (std::find(seen.begin(), seen.end(), key) == seen.end()) seen.push_back(key);
  }
  std::map<TupleKey, std::uint32_t> number;
  std::uint32_t next = 0;
  for (const auto& seen : tuples_of_vertex) {
    if (seen.empty()) ++next;  // an unused vertex keeps one copy
    for (const TupleKey& key : seen) number[key] = next++;
  }
  Indices indices;
  for (const TupleKey& key : key_of_corner) indices.push_back(number.at(key));
  return indices;
}

// Everything a split must satisfy, whatever the input.
void expect_consistent(const Mesh& input, const std::vector<Vec3>& corner_normals, const VertexSplit& split) {
  ASSERT_EQ(split.indices.size(), input.indices.size());
  ASSERT_EQ(split.source_corner.size(), split.new_to_old.size());
  EXPECT_EQ(split.input_vertices, input.vertex_count());
  EXPECT_TRUE(std::is_sorted(split.new_to_old.begin(), split.new_to_old.end()));
  for (std::size_t c = 0; c < input.indices.size(); ++c) {
    const std::uint32_t n = split.indices[c];
    ASSERT_LT(n, split.new_to_old.size());
    EXPECT_EQ(split.new_to_old[n], input.indices[c]) << "corner " << c;
    EXPECT_LE(split.source_corner[n], c) << "corner " << c;
    const Vec3 a = corner_normals[c], b = corner_normals[split.source_corner[n]];
    EXPECT_TRUE(a.x == b.x && a.y == b.y && a.z == b.z) << "corner " << c;
  }
}

TEST(SplitVertices, FlatCubeHas24Vertices) {
  const Mesh cube = cube_quads();
  const std::vector<Vec3> normals = flat_corner_normals(cube);
  const VertexSplit split = split_vertices(cube.view(), normals);
  EXPECT_EQ(split.new_to_old.size(), 24u);
  EXPECT_EQ(split.added_vertices(), 16u);
  // Each cube vertex has three faces; its copies come in order of the faces that use it.
  EXPECT_EQ(split.new_to_old, (Indices{0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5, 6, 6, 6, 7, 7, 7}));
  // Face 0 (0 3 2 1) is the first face of vertices 0..3: their copy 0.
  // Face 2 (0 1 5 4): second face of 0 and 1, first of 5, second of 4 (after face 1).
  EXPECT_EQ(split.indices,
            (Indices{0, 9, 6, 3, 12, 15, 18, 21, 1, 4, 16, 13, 5, 7, 19, 17, 8, 10, 22, 20, 11, 2, 14, 23}));
  EXPECT_EQ(split.indices, expected_indices(cube, normals));
  expect_consistent(cube, normals, split);
}

TEST(SplitVertices, SmoothCubeIsUnchanged) {
  const Mesh cube = cube_quads();
  const std::vector<Vec3> normals = smooth_corner_normals(cube);
  const VertexSplit split = split_vertices(cube.view(), normals);
  EXPECT_EQ(split.indices, cube.indices);
  EXPECT_EQ(split.new_to_old, (Indices{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(split.source_corner, (Indices{0, 3, 2, 1, 4, 5, 6, 7}));
  EXPECT_EQ(split.added_vertices(), 0u);

  const SplitMesh result = split_vertices(cube, normals);
  EXPECT_EQ(result.mesh.positions, cube.positions);
  EXPECT_EQ(result.mesh.indices, cube.indices);
  EXPECT_EQ(result.mesh.face_offsets, cube.face_offsets);
  EXPECT_EQ(result.mesh.normals, vertex_normals(cube.view()));
}

TEST(SplitVertices, FlatTriangleCubeMeshHas24VerticesWithFaceNormals) {
  // The cube as 12 triangles: two triangles of a side share its normal, so still 24.
  Mesh cube = cube_quads();
  Mesh triangles;
  triangles.positions = cube.positions;
  for (std::size_t f = 0; f < 6; ++f) {
    const std::uint32_t* q = cube.indices.data() + 4 * f;
    triangles.indices.insert(triangles.indices.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  }
  const std::vector<Vec3> normals = flat_corner_normals(triangles);
  const SplitMesh result = split_vertices(triangles, normals);
  ASSERT_EQ(result.mesh.vertex_count(), 24u);
  ASSERT_EQ(result.mesh.normals.size(), 24u);
  EXPECT_TRUE(result.mesh.normal_indices.empty());
  for (std::size_t c = 0; c < triangles.indices.size(); ++c) {
    EXPECT_EQ(result.mesh.normals[result.mesh.indices[c]], normals[c]) << c;
    EXPECT_EQ(result.mesh.positions[result.mesh.indices[c]], triangles.positions[triangles.indices[c]]) << c;
  }
  // Faces keep their corner order: the rotation of each triangle is the input's.
  for (std::size_t c = 0; c < triangles.indices.size(); ++c)
    EXPECT_EQ(result.new_to_old[result.mesh.indices[c]], triangles.indices[c]);
}

TEST(SplitVertices, IdenticalTuplesMergeAndPlusMinusZeroAreEqual) {
  // Four triangles around vertex 0; corner normals chosen by hand.
  Mesh fan;
  fan.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  fan.indices = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1};
  const Vec3 up{0, 0, 1}, up_negative_zero{-0.0f, 0.0f, 1}, tilted{0, std::nextafter(0.0f, 1.0f), 1};
  std::vector<Vec3> normals(12, up);
  normals[3] = up_negative_zero;  // vertex 0, face 1: equal to `up`
  normals[6] = tilted;            // vertex 0, face 2: one ulp away: a copy of its own
  normals[9] = up;                // vertex 0, face 3: merges with face 0
  const VertexSplit split = split_vertices(fan.view(), normals);
  EXPECT_EQ(split.new_to_old, (Indices{0, 0, 1, 2, 3, 4}));
  EXPECT_EQ(split.indices, (Indices{0, 2, 3, 0, 3, 4, 1, 4, 5, 0, 5, 2}));
  EXPECT_EQ(split.source_corner, (Indices{0, 6, 1, 2, 5, 8}));
  expect_consistent(fan, normals, split);
}

TEST(SplitVertices, PerCornerTexcoordsSplitAtSeams) {
  // Two triangles sharing edge 1-2, smooth normals, but the texcoords of vertex 2 differ
  // between the faces (a seam); vertex 1 has equal values under two different indices.
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  mesh.indices = {0, 1, 2, 2, 1, 3};
  mesh.texcoords = {{0, 0}, {1, 0}, {0, 1}, {0.5f, 0.5f}, {1, 1}, {1, 0}};
  mesh.texcoord_indices = {0, 1, 2, 3, 5, 4};
  const std::vector<Vec3> normals(6, Vec3{0, 0, 1});
  const VertexSplit split = split_vertices(mesh.view(), normals, {mesh.texcoords, mesh.texcoord_indices});
  EXPECT_EQ(split.new_to_old, (Indices{0, 1, 2, 2, 3}));
  EXPECT_EQ(split.indices, (Indices{0, 1, 2, 3, 1, 4}));

  const SplitMesh result = split_vertices(mesh, normals);
  EXPECT_TRUE(result.mesh.texcoord_indices.empty());
  EXPECT_EQ(result.mesh.texcoords, (std::vector<Vec2>{{0, 0}, {1, 0}, {0, 1}, {0.5f, 0.5f}, {1, 1}}));
  EXPECT_EQ(result.mesh.positions, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 1, 0}, {1, 1, 0}}));
  // Without texcoords taking part, only normals decide: no split.
  EXPECT_EQ(split_vertices(mesh.view(), normals).new_to_old.size(), 4u);
}

TEST(SplitVertices, CarriesEveryVertexAttributeAndKeepsFaceData) {
  Mesh cube = cube_quads();
  cube.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0.5f}, {1, 0.5f}, {0.5f, 1}, {0.5f, 0}};
  Property red{
      .name = "red", .type = ScalarType::UInt8, .values = {10, 20, 30, 40, 50, 60, 70, 80}, .list_offsets = {}};
  Property tags{.name = "tags",
                .type = ScalarType::Int32,
                .is_list = true,
                .values = {1, 2, 3, 4, 5, 6},
                .list_offsets = {0, 0, 1, 1, 3, 3, 3, 5, 6}};  // vertex 1: {1}, 3: {2, 3}, 6: {4, 5}, 7: {6}
  cube.vertex_properties = {red, tags};
  cube.face_properties = {Property{.name = "quality", .values = {1, 2, 3, 4, 5, 6}, .list_offsets = {}}};
  cube.face_smoothing_groups = {1, 1, 2, 2, 0, 3};
  cube.face_materials = {0, 0, 0, 0, 0, -1};
  cube.material_names = {"steel"};
  cube.comments = {"made by hand"};
  cube.normals = std::vector<Vec3>(8, Vec3{1, 0, 0});  // replaced
  const std::vector<Vec3> normals = flat_corner_normals(cube);

  const SplitMesh result = split_vertices(cube, normals);
  const Mesh& out = result.mesh;
  ASSERT_EQ(out.vertex_count(), 24u);
  ASSERT_EQ(out.texcoords.size(), 24u);
  ASSERT_EQ(out.vertex_properties.size(), 2u);
  const Property& out_red = out.vertex_properties[0];
  const Property& out_tags = out.vertex_properties[1];
  EXPECT_EQ(out_red.name, "red");
  EXPECT_EQ(out_red.type, ScalarType::UInt8);
  ASSERT_EQ(out_red.values.size(), 24u);
  ASSERT_EQ(out_tags.list_offsets.size(), 25u);
  for (std::size_t n = 0; n < 24; ++n) {
    const std::uint32_t old = result.new_to_old[n];
    EXPECT_EQ(out.positions[n], cube.positions[old]);
    EXPECT_EQ(out.texcoords[n], cube.texcoords[old]);
    EXPECT_EQ(out_red.values[n], red.values[old]);
    const std::vector<double> expected(tags.values.begin() + tags.list_offsets[old],
                                       tags.values.begin() + tags.list_offsets[old + 1]);
    const std::vector<double> actual(out_tags.values.begin() + out_tags.list_offsets[n],
                                     out_tags.values.begin() + out_tags.list_offsets[n + 1]);
    EXPECT_EQ(actual, expected) << "new vertex " << n;
  }
  EXPECT_EQ(out_tags.values, (std::vector<double>{1, 1, 1, 2, 3, 2, 3, 2, 3, 4, 5, 4, 5, 4, 5, 6, 6, 6}));
  EXPECT_EQ(out.face_offsets, cube.face_offsets);
  EXPECT_EQ(out.face_properties[0].values, cube.face_properties[0].values);
  EXPECT_EQ(out.face_smoothing_groups, cube.face_smoothing_groups);
  EXPECT_EQ(out.face_materials, cube.face_materials);
  EXPECT_EQ(out.material_names, cube.material_names);
  EXPECT_EQ(out.comments, cube.comments);
  for (std::size_t c = 0; c < cube.indices.size(); ++c) EXPECT_EQ(out.normals[out.indices[c]], normals[c]);
}

TEST(SplitVertices, UnusedVerticesAreKeptWithZeroNormal) {
  Mesh mesh;
  mesh.positions = {{9, 9, 9}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {8, 8, 8}};
  mesh.indices = {1, 2, 3};
  const std::vector<Vec3> normals(3, Vec3{0, 0, 1});
  const SplitMesh result = split_vertices(mesh, normals);
  EXPECT_EQ(result.new_to_old, (Indices{0, 1, 2, 3, 4}));
  EXPECT_EQ(result.mesh.indices, mesh.indices);
  EXPECT_EQ(result.mesh.normals, (std::vector<Vec3>{{0, 0, 0}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 0}}));
  const VertexSplit split = split_vertices(mesh.view(), normals);
  EXPECT_EQ(split.source_corner, (Indices{VertexSplit::no_corner, 0, 1, 2, VertexSplit::no_corner}));
}

TEST(SplitVertices, WideFanUsesManyCopiesOfOneVertex) {
  // 200 triangles around vertex 0 with 50 distinct labels as normals: vertex 0 needs 50 copies
  // (beyond the short per-vertex list, into the hash table); each inner rim vertex needs 2.
  constexpr std::uint32_t rim = 201, labels = 50;
  Mesh fan;
  fan.positions.push_back({0, 0, 0});
  for (std::uint32_t i = 0; i < rim; ++i)
    fan.positions.push_back({std::cos(0.03f * float(i)), std::sin(0.03f * float(i)), 0});
  std::vector<Vec3> normals;
  for (std::uint32_t t = 0; t + 1 < rim; ++t) {
    fan.indices.insert(fan.indices.end(), {0, t + 1, t + 2});
    for (int k = 0; k < 3; ++k) normals.push_back({float(t % labels), 0, 1});
  }
  const VertexSplit split = split_vertices(fan.view(), normals);
  EXPECT_EQ(split.new_to_old.size(), std::size_t(labels + 1 + 1 + 2 * (rim - 2)));
  EXPECT_EQ(split.indices, expected_indices(fan, normals));
  expect_consistent(fan, normals, split);
}

TEST(SplitVertices, RandomMeshMatchesTheObviousImplementation) {
  // Icosphere corners with normals and texcoords drawn from small sets, so that both merges
  // and splits are frequent.
  Mesh mesh = icosphere(3);
  std::mt19937 random(7);
  std::vector<Vec3> normals;
  std::vector<Vec2> corner_uv;
  for (std::size_t c = 0; c < mesh.indices.size(); ++c) {
    normals.push_back({float(random() % 3), random() % 2 ? 0.0f : -0.0f, 1});
    corner_uv.push_back({float(random() % 2), 0});
  }
  mesh.texcoords = corner_uv;
  mesh.texcoord_indices.resize(mesh.indices.size());
  for (std::uint32_t c = 0; c < mesh.indices.size(); ++c) mesh.texcoord_indices[c] = c;
  const VertexSplit split = split_vertices(mesh.view(), normals, {mesh.texcoords, mesh.texcoord_indices});
  EXPECT_EQ(split.indices, expected_indices(mesh, normals, corner_uv));
  expect_consistent(mesh, normals, split);
  EXPECT_GT(split.added_vertices(), mesh.vertex_count());  // the case is not trivial
}

TEST(SplitVertices, ShuffledVerticesGiveTheSamePartition) {
  // Renumbering the input renumbers the output, nothing else: the number of copies per
  // position is the same.
  const Mesh mesh = icosphere(2);
  const Mesh shuffled = shuffle_vertices(mesh, 3);
  const VertexSplit a = split_vertices(mesh.view(), flat_corner_normals(mesh));
  const VertexSplit b = split_vertices(shuffled.view(), flat_corner_normals(shuffled));
  ASSERT_EQ(a.new_to_old.size(), b.new_to_old.size());
  EXPECT_EQ(a.new_to_old.size(), mesh.indices.size());  // flat icosphere: every corner its own vertex
}

TEST(SplitVertices, Errors) {
  const Mesh cube = cube_quads();
  const std::vector<Vec3> normals = flat_corner_normals(cube);
  EXPECT_EQ(error_of([&] { split_vertices(cube.view(), std::span(normals).first(23)); }),
            "split_vertices: 23 corner normals, but the mesh has 24 corners");
  const std::vector<Vec2> uv(4);
  std::vector<std::uint32_t> uv_indices(24, 0);
  uv_indices[17] = 4;
  EXPECT_EQ(error_of([&] {
              split_vertices(cube.view(), normals, {uv, uv_indices});
            }),
            "split_vertices: texcoord index of corner 17 is 4, but there are 4 texcoords");
  EXPECT_EQ(error_of([&] {
              split_vertices(cube.view(), normals, {uv, std::span(uv_indices).first(3)});
            }),
            "split_vertices: 3 texcoord indices, but the mesh has 24 corners");
  Mesh bad = cube;
  bad.vertex_properties = {Property{.name = "red", .values = {1, 2, 3}, .list_offsets = {}}};
  EXPECT_EQ(error_of([&] { split_vertices(bad, normals); }),
            "split_vertices: vertex property 'red' does not hold one value per vertex (8 vertices)");
  bad = cube;
  bad.texcoords.resize(5);
  EXPECT_EQ(error_of([&] { split_vertices(bad, normals); }),
            "split_vertices: 5 texcoords without texcoord indices, but 8 vertices");
  bad = cube;
  bad.indices[5] = 8;
  EXPECT_NE(error_of([&] { split_vertices(bad.view(), normals); }), "(no error)");
}

}  // namespace
}  // namespace nk

// --- renumber_vertices and first_use_order ----------------------------------------------------

namespace nk {
namespace {

TEST(RenumberVertices, FirstUseOrderFollowsTheCornersThenKeepsUnusedVertices) {
  // Vertex 4 is used by no face; vertex 3 is first used by the second face.
  const std::vector<Vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {5, 5, 5}};
  const std::vector<std::uint32_t> indices = {2, 0, 1, 1, 3, 2};
  EXPECT_EQ(first_use_order(MeshView{positions, indices, {}}), (std::vector<std::uint32_t>{2, 0, 1, 3, 4}));
}

TEST(RenumberVertices, EveryVertexAttributeMovesWithItsVertexAndFacesStay) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  mesh.indices = {3, 1, 2, 0, 2, 1};
  mesh.normals = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0, 0, -1}};
  mesh.texcoords = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  Property quality{.name = "quality", .values = {10, 11, 12, 13}};
  Property list{.name = "ring", .is_list = true, .values = {7, 8, 9}, .list_offsets = {0, 0, 1, 1, 3}};
  mesh.vertex_properties = {quality, list};
  mesh.face_properties = {Property{.name = "id", .values = {100, 101}}};
  const std::vector<std::uint32_t> new_to_old = first_use_order(mesh.view());
  ASSERT_EQ(new_to_old, (std::vector<std::uint32_t>{3, 1, 2, 0}));

  const Mesh out = renumber_vertices(mesh, new_to_old);
  EXPECT_EQ(out.indices, (std::vector<std::uint32_t>{0, 1, 2, 3, 2, 1}));
  for (std::size_t n = 0; n < 4; ++n) {
    const std::uint32_t old_vertex = new_to_old[n];
    EXPECT_EQ(out.positions[n], mesh.positions[old_vertex]);
    EXPECT_EQ(out.normals[n], mesh.normals[old_vertex]);
    EXPECT_EQ(out.texcoords[n], mesh.texcoords[old_vertex]);
    EXPECT_EQ(out.vertex_properties[0].values[n], 10 + old_vertex);
  }
  // Lists: old vertex 3 held {8, 9}, old 1 held {7}, old 2 and 0 none.
  EXPECT_EQ(out.vertex_properties[1].values, (std::vector<double>{8, 9, 7}));
  EXPECT_EQ(out.vertex_properties[1].list_offsets, (std::vector<std::uint32_t>{0, 2, 3, 3, 3}));
  EXPECT_EQ(out.face_properties[0].values, mesh.face_properties[0].values);
  // Geometry is unchanged up to the numbering: the same normals come out, bitwise, per vertex.
  const std::vector<Vec3> before = vertex_normals(mesh.view()), after = vertex_normals(out.view());
  for (std::size_t n = 0; n < 4; ++n) EXPECT_EQ(after[n], before[new_to_old[n]]);
}

TEST(RenumberVertices, ReferencesOutsideTheFacesFollowTheirVertices) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {6, 6, 6}};
  mesh.indices = {2, 1, 0, 1, 2, 4};
  mesh.obj_extra_statements = {"l 1 4", "p 5", "l 3/1 2/2"};  // OBJ numbers from 1
  ExtraElement edges{.name = "edge", .count = 2};
  edges.properties = {Property{.name = "vertex1", .type = ScalarType::Int32, .values = {0, 3}},
                      Property{.name = "vertex2", .type = ScalarType::Int32, .values = {3, 4}}};
  mesh.extra_elements = {edges};
  const std::vector<std::uint32_t> new_to_old = first_use_order(mesh.view());
  ASSERT_EQ(new_to_old, (std::vector<std::uint32_t>{2, 1, 0, 4, 3}));
  const Mesh out = renumber_vertices(mesh, new_to_old);
  // Old 0 -> 2, 3 -> 4, 4 -> 3, 2 -> 0, 1 -> 1: each reference still names the same position.
  EXPECT_EQ(out.obj_extra_statements, (std::vector<std::string>{"l 3 5", "p 4", "l 1/1 2/2"}));
  EXPECT_EQ(out.extra_elements[0].properties[0].values, (std::vector<double>{2, 4}));
  EXPECT_EQ(out.extra_elements[0].properties[1].values, (std::vector<double>{4, 3}));
  EXPECT_EQ(out.positions[2], mesh.positions[0]);
  EXPECT_EQ(out.positions[4], mesh.positions[3]);
}

TEST(RenumberVertices, ShuffledSphereComesBackToTheSameNormalsBitwise) {
  const Mesh sphere = icosphere(4);
  const Mesh shuffled = shuffle_vertices(sphere, 7);
  const std::vector<std::uint32_t> order = first_use_order(shuffled.view());
  const Mesh reordered = renumber_vertices(shuffled, order);
  const std::vector<Vec3> original = vertex_normals(shuffled.view()), renumbered = vertex_normals(reordered.view());
  for (std::size_t n = 0; n < order.size(); ++n) ASSERT_EQ(renumbered[n], original[order[n]]) << n;
  // First use order: scanning the corners meets 0, 1, 2, ... in sequence.
  std::uint32_t next = 0;
  for (const std::uint32_t v : reordered.indices) {
    ASSERT_LE(v, next);
    if (v == next) ++next;
  }
}

TEST(RenumberVertices, ErrorsNameTheEntry) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2};
  EXPECT_EQ(error_of([&] {
              (void)renumber_vertices(mesh, std::vector<std::uint32_t>{0, 1});
            }),
            "renumber_vertices: the order has 2 entries, but the mesh has 3 vertices");
  EXPECT_EQ(error_of([&] {
              (void)renumber_vertices(mesh, std::vector<std::uint32_t>{0, 3, 1});
            }),
            "renumber_vertices: entry 1 of the order is 3, out of range");
  EXPECT_EQ(error_of([&] {
              (void)renumber_vertices(mesh, std::vector<std::uint32_t>{0, 1, 0});
            }),
            "renumber_vertices: entry 2 of the order is 0, which an earlier entry already names");
  mesh.normals = {{0, 0, 1}};
  EXPECT_EQ(error_of([&] {
              (void)renumber_vertices(mesh, std::vector<std::uint32_t>{0, 1, 2});
            }),
            "renumber_vertices: 1 normals without normal indices, but 3 vertices");
}

}  // namespace
}  // namespace nk

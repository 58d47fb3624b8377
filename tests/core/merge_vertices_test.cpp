// Tests of nk::merge_identical_vertices: a triangle-soup cube merged to 24 vertices (corner
// normals) and to 8 (smooth), with exact numbering and faces in their order; UV seams and
// differing properties kept apart; list properties compared whole; tuples wider than one
// meshoptimizer call; per-corner streams untouched; OBJ l/p and PLY edges renumbered; errors.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/split.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Indices = std::vector<std::uint32_t>;
using nk::test::error_of;

const std::array<Vec3, 8> cube_corners = {
    {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};
// The cube's 12 triangles, two per side, counter-clockwise from outside: (a b c), (a c d).
const Indices cube_triangles = {0, 3, 2, 0, 2, 1, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};

// The cube as a soup: 36 vertices, corner c is vertex c.
Mesh soup_cube() {
  Mesh mesh;
  for (std::size_t c = 0; c < cube_triangles.size(); ++c) {
    mesh.positions.push_back(cube_corners[cube_triangles[c]]);
    mesh.indices.push_back(std::uint32_t(c));
  }
  return mesh;
}

TEST(MergeIdenticalVertices, SoupCubeWithCornerNormalsMergesTo24VerticesInFirstOccurrenceOrder) {
  Mesh soup = soup_cube();
  CornerOptions options;
  options.sharp.crease_angle_degrees = 30.0f;
  options.weld = true;
  const std::vector<Vec3> normals = corner_normals(soup.view(), options);
  Mesh split = split_vertices(soup, normals).mesh;
  ASSERT_EQ(split.vertex_count(), 36u);  // one corner per vertex: nothing to split
  std::vector<std::uint32_t> new_to_old;
  const Mesh merged = merge_identical_vertices(split, &new_to_old);
  ASSERT_EQ(merged.vertex_count(), 24u);
  // Side k's triangles (a b c), (a c d) are soup vertices 6k..6k+5: a and c come back.
  Indices expected_indices, expected_new_to_old;
  for (std::uint32_t k = 0; k < 6; ++k) {
    for (const std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) expected_indices.push_back(4 * k + i);
    for (const std::uint32_t i : {0u, 1u, 2u, 5u}) expected_new_to_old.push_back(6 * k + i);
  }
  EXPECT_EQ(merged.indices, expected_indices);
  EXPECT_EQ(new_to_old, expected_new_to_old);
  EXPECT_TRUE(merged.face_offsets.empty());
  const std::array<Vec3, 6> side_normal = {{{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}}};
  ASSERT_EQ(merged.normals.size(), 24u);
  for (std::size_t c = 0; c < merged.indices.size(); ++c) {
    EXPECT_EQ(merged.positions[merged.indices[c]], soup.positions[c]) << c;
    EXPECT_EQ(merged.normals[merged.indices[c]], side_normal[c / 6]) << c;
  }
}

TEST(MergeIdenticalVertices, SmoothSoupCubeMergesTo8Vertices) {
  Mesh soup = soup_cube();
  NormalOptions options;
  options.weld = true;
  soup.normals = vertex_normals(soup.view(), options);
  std::vector<std::uint32_t> new_to_old;
  const Mesh merged = merge_identical_vertices(soup, &new_to_old);
  ASSERT_EQ(merged.vertex_count(), 8u);
  // First occurrences of cube corners 0, 3, 2, 1, 4, 5, 6, 7 in the soup.
  EXPECT_EQ(new_to_old, (Indices{0, 1, 2, 5, 6, 7, 8, 11}));
  const std::array<std::uint32_t, 8> new_of_corner = {0, 3, 2, 1, 4, 5, 6, 7};
  for (std::size_t c = 0; c < merged.indices.size(); ++c)
    EXPECT_EQ(merged.indices[c], new_of_corner[cube_triangles[c]]) << c;
  for (std::size_t n = 0; n < 8; ++n) {
    EXPECT_EQ(merged.positions[n], soup.positions[new_to_old[n]]);
    EXPECT_EQ(merged.normals[n], soup.normals[new_to_old[n]]);
  }
}

Property scalar_property(const std::string& name, std::vector<double> values, ScalarType type = ScalarType::Float32) {
  Property property;
  property.name = name;
  property.type = type;
  property.values = std::move(values);
  return property;
}

// Two triangles over one edge, as a soup of 6 vertices with per-vertex texcoords.
Mesh two_triangle_soup() {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2, 3, 4, 5};
  mesh.normals.assign(6, Vec3{0, 0, 1});
  mesh.texcoords = {{0, 0}, {1, 0}, {0, 1}, {1, 0}, {1, 1}, {0, 1}};
  return mesh;
}

TEST(MergeIdenticalVertices, UvSeamDuplicatesStayApartAndEqualTexcoordsMerge) {
  Mesh mesh = two_triangle_soup();
  mesh.texcoords[5] = {0.5f, 1};  // vertex 5 is at vertex 2's position, across a UV seam
  const Mesh merged = merge_identical_vertices(mesh);
  EXPECT_EQ(merged.vertex_count(), 5u);
  EXPECT_EQ(merged.indices, (Indices{0, 1, 2, 1, 3, 4}));
  EXPECT_EQ(merged.texcoords, (std::vector<Vec2>{{0, 0}, {1, 0}, {0, 1}, {1, 1}, {0.5f, 1}}));
}

TEST(MergeIdenticalVertices, PlusAndMinusZeroAreEqualButOtherBitsDiffer) {
  Mesh mesh = two_triangle_soup();
  mesh.positions[3] = {1, -0.0f, 0};
  mesh.normals[5] = {0, 0, std::nextafter(1.0f, 0.0f)};
  const Mesh merged = merge_identical_vertices(mesh);
  EXPECT_EQ(merged.indices, (Indices{0, 1, 2, 1, 3, 4}));
  EXPECT_EQ(std::signbit(merged.positions[1].y), false);  // the first occurrence's value
}

TEST(MergeIdenticalVertices, ScalarPropertiesAreComparedAndCarried) {
  Mesh mesh = two_triangle_soup();
  mesh.vertex_properties.push_back(scalar_property("quality", {1, 2, 3, 2, 5, 4}));
  mesh.vertex_properties.push_back(scalar_property("red", {9, 9, 9, 9, 9, 9}, ScalarType::UInt8));
  const Mesh merged = merge_identical_vertices(mesh);
  EXPECT_EQ(merged.indices, (Indices{0, 1, 2, 1, 3, 4}));  // vertex 5's quality (4) differs from vertex 2's (3)
  EXPECT_EQ(merged.vertex_properties[0].values, (std::vector<double>{1, 2, 3, 5, 4}));
  EXPECT_EQ(merged.vertex_properties[1].values, (std::vector<double>{9, 9, 9, 9, 9}));
}

TEST(MergeIdenticalVertices, ListPropertiesCompareTheirWholeLists) {
  Mesh mesh = two_triangle_soup();
  Property list = scalar_property("ids", {}, ScalarType::Int32);
  list.is_list = true;
  // Vertices 1 and 3 both hold {7, 8}; vertex 2 holds {4}, vertex 5 holds {4, 0}.
  list.values = {1, 7, 8, 4, 7, 8, 6, 4, 0};
  list.list_offsets = {0, 1, 3, 4, 6, 7, 9};
  mesh.vertex_properties.push_back(list);
  const Mesh merged = merge_identical_vertices(mesh);
  EXPECT_EQ(merged.indices, (Indices{0, 1, 2, 1, 3, 4}));
  EXPECT_EQ(merged.vertex_properties[0].values, (std::vector<double>{1, 7, 8, 4, 6, 4, 0}));
  EXPECT_EQ(merged.vertex_properties[0].list_offsets, (Indices{0, 1, 3, 4, 5, 7}));
  // Equal lists at vertex 5 too: it merges with vertex 2.
  mesh.vertex_properties[0].values = {1, 7, 8, 4, 7, 8, 6, 4};
  mesh.vertex_properties[0].list_offsets = {0, 1, 3, 4, 6, 7, 8};
  EXPECT_EQ(merge_identical_vertices(mesh).indices, (Indices{0, 1, 2, 1, 3, 2}));
}

TEST(MergeIdenticalVertices, TuplesWiderThanOneMeshoptimizerCallAreComparedWhole) {
  // 600 properties: 4800 + 32 bytes per vertex, more than 16 streams of 256 bytes.
  Mesh mesh = two_triangle_soup();
  for (int p = 0; p < 600; ++p)
    mesh.vertex_properties.push_back(scalar_property(std::to_string(p), {1, 2, 3, 2, 5, 3}));
  EXPECT_EQ(merge_identical_vertices(mesh).indices, (Indices{0, 1, 2, 1, 3, 2}));
  mesh.vertex_properties.back().values[5] = 4;  // the last byte window alone tells 5 from 2
  const Mesh merged = merge_identical_vertices(mesh);
  EXPECT_EQ(merged.indices, (Indices{0, 1, 2, 1, 3, 4}));
  EXPECT_EQ(merged.vertex_properties.back().values, (std::vector<double>{1, 2, 3, 5, 4}));
  mesh.vertex_properties.front().values[3] = 7;  // and the first tells 3 from 1
  EXPECT_EQ(merge_identical_vertices(mesh).indices, (Indices{0, 1, 2, 3, 4, 5}));
}

TEST(MergeIdenticalVertices, PerCornerStreamsAndPolygonsAreKeptAsTheyAre) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  mesh.indices = {0, 1, 2, 3, 4, 5, 6};
  mesh.face_offsets = {0, 4, 7};
  mesh.normals = {{0, 0, 1}, {0, 0, -1}};
  mesh.normal_indices = {0, 0, 0, 0, 1, 1, 1};
  mesh.texcoords = {{0, 0}, {1, 1}};
  mesh.texcoord_indices = {0, 1, 0, 1, 1, 0, 1};
  mesh.face_smoothing_groups = {1, 2};
  const Mesh merged = merge_identical_vertices(mesh);
  EXPECT_EQ(merged.indices, (Indices{0, 1, 2, 3, 0, 3, 4}));
  EXPECT_EQ(merged.face_offsets, mesh.face_offsets);
  EXPECT_EQ(merged.normals, mesh.normals);
  EXPECT_EQ(merged.normal_indices, mesh.normal_indices);
  EXPECT_EQ(merged.texcoords, mesh.texcoords);
  EXPECT_EQ(merged.texcoord_indices, mesh.texcoord_indices);
  EXPECT_EQ(merged.face_smoothing_groups, mesh.face_smoothing_groups);
}

TEST(MergeIdenticalVertices, ObjLinesAndPointsAndPlyEdgesFollowTheirVertices) {
  Mesh mesh = two_triangle_soup();
  mesh.obj_extra_statements = {"l 4 5 6", "l 6/2 1/1", "p 6", "vp 6 6", "lod 6"};
  ExtraElement edges;
  edges.name = "edge";
  edges.count = 2;
  edges.properties.push_back(scalar_property("vertex1", {3, 5}, ScalarType::Int32));
  edges.properties.push_back(scalar_property("vertex2", {4, 9}, ScalarType::Int32));
  edges.properties.push_back(scalar_property("red", {5, 5}, ScalarType::UInt8));
  mesh.extra_elements.push_back(edges);
  const Mesh merged = merge_identical_vertices(mesh);  // vertex 3 -> 1, 4 -> 3, 5 -> 2 (0-based)
  EXPECT_EQ(merged.obj_extra_statements, (std::vector<std::string>{"l 2 4 3", "l 3/2 1/1", "p 3", "vp 6 6", "lod 6"}));
  const auto& properties = merged.extra_elements[0].properties;
  EXPECT_EQ(properties[0].values, (std::vector<double>{1, 2}));
  EXPECT_EQ(properties[1].values, (std::vector<double>{3, 9}));  // 9 names no vertex: left alone
  EXPECT_EQ(properties[2].values, (std::vector<double>{5, 5}));
}

TEST(MergeIdenticalVertices, UnusedVerticesMergeLikeAnyOtherAndAnEmptyMeshStaysEmpty) {
  Mesh mesh = two_triangle_soup();
  mesh.positions.push_back({0, 0, 0});
  mesh.normals.push_back({0, 0, 1});
  mesh.texcoords.push_back({0, 0});
  std::vector<std::uint32_t> new_to_old;
  EXPECT_EQ(merge_identical_vertices(mesh, &new_to_old).vertex_count(), 4u);
  EXPECT_EQ(new_to_old, (Indices{0, 1, 2, 4}));
  EXPECT_EQ(merge_identical_vertices(Mesh{}, &new_to_old).vertex_count(), 0u);
  EXPECT_TRUE(new_to_old.empty());
}

TEST(MergeIdenticalVertices, AttributesOfTheWrongSizeAreErrors) {
  Mesh mesh = two_triangle_soup();
  mesh.normals.pop_back();
  EXPECT_EQ(error_of([&] { merge_identical_vertices(mesh); }),
            "merge_identical_vertices: 5 normals without indices, but 6 vertices");
  mesh = two_triangle_soup();
  mesh.vertex_properties.push_back(scalar_property("quality", {1, 2}));
  EXPECT_EQ(error_of([&] { merge_identical_vertices(mesh); }),
            "merge_identical_vertices: vertex property 'quality' does not hold one value per vertex (6 vertices)");
  mesh = two_triangle_soup();
  mesh.indices[4] = 6;
  EXPECT_NE(error_of([&] { merge_identical_vertices(mesh); }), "");
}

}  // namespace
}  // namespace nk

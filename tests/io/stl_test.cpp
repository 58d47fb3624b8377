// Tests of the STL reader and writer: exact parses of hand-built binary and ascii files,
// encoding detection (binary headers that start with "solid"), welding on and off and with a
// tolerance, the attribute word and header text, the writer's exact bytes (facet normals from
// the positions, fan triangulation), and round trips of every real STL in ../shared/data.
// Error messages are in malformed_ply_stl_test.cpp.
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/weld.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Indices = std::vector<std::uint32_t>;

struct Triangle {
  Vec3 normal, a, b, c;
  std::uint16_t attribute = 0;
};

// A binary STL from its parts (the test machine is little endian, as STL is).
std::string binary_stl(std::string header, const std::vector<Triangle>& triangles) {
  header.resize(80, '\0');
  std::string bytes = header;
  const auto count = static_cast<std::uint32_t>(triangles.size());
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  for (const Triangle& t : triangles) {
    for (const Vec3* v : {&t.normal, &t.a, &t.b, &t.c}) bytes.append(reinterpret_cast<const char*>(v), 12);
    bytes.append(reinterpret_cast<const char*>(&t.attribute), 2);
  }
  return bytes;
}

std::string file_text(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string written(const Mesh& mesh, bool ascii) {
  const std::filesystem::path path = test::temp_dir("stl-write") / "mesh.stl";
  write_mesh(path, mesh, {.stl_ascii = ascii});
  return file_text(path);
}

using nk::test::error_of;

// Two triangles sharing the edge (1,0,0)-(0,1,0), the second with attribute 7.
const std::vector<Triangle> two_triangles = {
    {{0, 0, 1}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0},
    {{0, 0, 1}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, 7},
};

const char* const two_triangles_ascii = R"(solid  two triangles  
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 0 0
      vertex 0 1 0
    endloop
  endfacet
  facet normal 0 0 1
    outer loop
      vertex 1 0 0
      vertex 1 1 0
      vertex 0 1 0
    endloop
  endfacet
endsolid two triangles
)";

TEST(StlRead, BinaryExactlyWelded) {
  const Mesh mesh = read_stl(binary_stl("made by hand", two_triangles), "two.stl");
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}));
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 1, 3, 2}));
  EXPECT_TRUE(mesh.face_offsets.empty());
  EXPECT_TRUE(mesh.normals.empty());  // facet normals are not kept
  ASSERT_EQ(mesh.face_properties.size(), 1u);
  EXPECT_EQ(mesh.face_properties[0].name, "attribute");
  EXPECT_EQ(mesh.face_properties[0].type, ScalarType::UInt16);
  EXPECT_EQ(mesh.face_properties[0].values, (std::vector<double>{0, 7}));
  EXPECT_EQ(mesh.comments, (std::vector<std::string>{"made by hand"}));
  EXPECT_EQ(mesh.source_encoding, "binary_little_endian");
}

TEST(StlRead, BinaryWithoutWelding) {
  const Mesh mesh = read_stl(binary_stl("", two_triangles), "two.stl", {.weld_stl = false});
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(mesh.comments.empty());
}

TEST(StlRead, NoAttributePropertyWhenAllAttributesAreZero) {
  std::vector<Triangle> triangles = two_triangles;
  triangles[1].attribute = 0;
  EXPECT_TRUE(read_stl(binary_stl("", triangles), "two.stl").face_properties.empty());
}

TEST(StlRead, BinaryHeaderStartingWithSolidIsStillBinary) {
  const Mesh mesh = read_stl(binary_stl("solid exported by a CAD tool", two_triangles), "cad.stl");
  EXPECT_EQ(mesh.source_encoding, "binary_little_endian");
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 1, 3, 2}));
  EXPECT_EQ(mesh.comments, (std::vector<std::string>{"solid exported by a CAD tool"}));
}

TEST(StlRead, EmptyBinary) {
  const Mesh mesh = read_stl(binary_stl("nothing", {}), "empty.stl");
  EXPECT_TRUE(mesh.positions.empty());
  EXPECT_TRUE(mesh.indices.empty());
}

TEST(StlRead, AsciiExactly) {
  const Mesh mesh = read_stl(two_triangles_ascii, "two.stl");
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}));
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 1, 3, 2}));
  EXPECT_TRUE(mesh.face_properties.empty());
  EXPECT_EQ(mesh.comments, (std::vector<std::string>{"two triangles"}));
  EXPECT_EQ(mesh.source_encoding, "ascii");
  const Mesh soup = read_stl(two_triangles_ascii, "two.stl", {.weld_stl = false});
  EXPECT_EQ(soup.positions.size(), 6u);
}

TEST(StlRead, AsciiKeywordsInAnyCaseAndSeveralSolids) {
  const Mesh mesh = read_stl(
      "SOLID a\nFACET NORMAL 0 0 0 OUTER LOOP VERTEX 0 0 0 VERTEX 1 0 0 VERTEX 0 1 0 ENDLOOP ENDFACET\n"
      "ENDSOLID a\nsolid b\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\n"
      "vertex 0 0 1\nendloop\nendfacet\nendsolid\n",
      "two-solids.stl");
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}));
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(mesh.comments, (std::vector<std::string>{"a", "b"}));
}

TEST(StlRead, ToleranceWeld) {
  // The second triangle's corners are 1e-6 away from the first's; the box diagonal is sqrt(2).
  const std::vector<Triangle> near = {
      {{0, 0, 1}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0},
      {{0, 0, 1}, {1.000001f, 0, 0}, {1, 1, 0}, {0, 1.000001f, 0}, 0},
  };
  EXPECT_EQ(read_stl(binary_stl("", near), "near.stl").positions.size(), 6u);
  const Mesh welded = read_stl(binary_stl("", near), "near.stl", {.stl_weld_tolerance = 1e-5});
  EXPECT_EQ(welded.positions, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}));
  EXPECT_EQ(welded.indices, (Indices{0, 1, 2, 1, 3, 2}));
  EXPECT_EQ(error_of([&] { read_stl(binary_stl("", near), "near.stl", {.stl_weld_tolerance = -1}); }),
            "weld: tolerance must be finite and >= 0, got -1.000000");
}

TEST(StlRead, BinaryWeldedInPlaceIsTheSoupWelded) {
  // read_stl welds a binary file where it lies (weld_position_records over the mapped records);
  // the unwelded soup welded afterwards must give the same mesh.
  const Mesh sphere = icosphere(3);
  std::vector<Triangle> triangles;
  for (std::size_t f = 0; f < sphere.face_count(); ++f)
    triangles.push_back({{0, 0, 0},
                         sphere.positions[sphere.indices[3 * f]],
                         sphere.positions[sphere.indices[3 * f + 1]],
                         sphere.positions[sphere.indices[3 * f + 2]],
                         std::uint16_t(f % 3)});
  const std::string bytes = binary_stl("sphere", triangles);
  for (const double tolerance : {0.0, 1e-3}) {
    SCOPED_TRACE(tolerance);
    const Mesh in_place = read_stl(bytes, "sphere.stl", {.stl_weld_tolerance = tolerance});
    Mesh soup = read_stl(bytes, "sphere.stl", {.weld_stl = false});
    apply_weld(weld_vertices(soup.positions, {.tolerance = tolerance}), soup);
    EXPECT_EQ(in_place.positions, soup.positions);
    EXPECT_EQ(in_place.indices, soup.indices);
    ASSERT_EQ(in_place.face_properties.size(), 1u);
    EXPECT_EQ(in_place.face_properties[0].values, soup.face_properties[0].values);
    EXPECT_EQ(in_place.comments, soup.comments);
  }
  EXPECT_EQ(read_stl(bytes, "sphere.stl").positions.size(), sphere.positions.size());
}

// ---- writing ------------------------------------------------------------------------------

TEST(StlWrite, BinaryBytesExactly) {
  Mesh mesh;
  // A right triangle in the plane z = 1 seen from +z, a degenerate one, and a quad in x = 0.
  mesh.positions = {{0, 0, 1}, {2, 0, 1}, {0, 2, 1}, {0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}};
  mesh.indices = {0, 1, 2, 0, 0, 1, 3, 4, 5, 6};
  mesh.face_offsets = {0, 3, 6, 10};
  mesh.face_properties = {{.name = "attribute",
                           .type = ScalarType::UInt16,
                           .is_list = false,
                           .list_count_type = ScalarType::UInt8,
                           .values = {1, 2, 3},
                           .list_offsets = {}}};
  mesh.comments = {"header text"};
  const std::string expected =
      binary_stl("header text", {
                                    {{0, 0, 1}, {0, 0, 1}, {2, 0, 1}, {0, 2, 1}, 1},
                                    {{0, 0, 0}, {0, 0, 1}, {0, 0, 1}, {2, 0, 1}, 2},
                                    {{1, 0, 0}, {0, 0, 0}, {0, 1, 0}, {0, 1, 1}, 3},  // quad 3 4 5 6 as 3 4 5 and 3 5 6
                                    {{1, 0, 0}, {0, 0, 0}, {0, 1, 1}, {0, 0, 1}, 3},
                                });
  EXPECT_EQ(written(mesh, false), expected);
}

TEST(StlWrite, AsciiTextExactly) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {0.5f, 0, 0}, {0, 0.25f, 0}};
  mesh.indices = {0, 2, 1};
  EXPECT_EQ(written(mesh, true),
            "solid\nfacet normal 0 0 -1\n  outer loop\n    vertex 0 0 0\n    vertex 0 0.25 0\n    vertex 0.5 0 0\n"
            "  endloop\nendfacet\nendsolid\n");
  mesh.comments = {"named\nthing"};
  EXPECT_EQ(written(mesh, true).substr(0, 18), "solid named thing\n");
}

TEST(StlWrite, RoundTripOfTheHandBuiltFile) {
  const Mesh mesh = read_stl(binary_stl("made by hand", two_triangles), "two.stl");
  for (const bool ascii : {false, true}) {
    const Mesh back = read_stl(written(mesh, ascii), "back.stl");
    EXPECT_EQ(back.positions, mesh.positions);
    EXPECT_EQ(back.indices, mesh.indices);
    EXPECT_EQ(back.comments, mesh.comments);
    if (!ascii) {
      EXPECT_EQ(back.face_properties[0].values, mesh.face_properties[0].values);
    }
  }
}

TEST(StlWrite, RejectsBadMeshesWithoutLeavingAFile) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 5};
  const std::filesystem::path folder = test::temp_dir("stl-bad");
  EXPECT_EQ(error_of([&] { write_mesh(folder / "bad.stl", mesh); }),
            "write_stl: index of corner 2 is 5, but there are 3 vertices");
  mesh.indices = {0, 1, 2};
  mesh.face_properties = {{.name = "attribute",
                           .type = ScalarType::Int32,
                           .is_list = false,
                           .list_count_type = ScalarType::UInt8,
                           .values = {70000},
                           .list_offsets = {}}};
  EXPECT_EQ(error_of([&] { write_mesh(folder / "bad.stl", mesh); }),
            "write_stl: attribute of face 0 is 70000, which does not fit 16 bits");
  EXPECT_TRUE(std::filesystem::is_empty(folder));
}

// ---- real files ---------------------------------------------------------------------------

const char* const real_stls[] = {"meshes/pig.stl", "meshes/Spider_ascii.stl", "meshes/Spider_binary.stl",
                                 "meshes/sphereWithHole.stl"};

TEST(StlRealFiles, RoundTripInBothEncodings) {
  for (const char* relative : real_stls) {
    if (!std::filesystem::exists(test::shared_data(relative)))
      GTEST_SKIP() << "shared test data not found: " << relative;
    SCOPED_TRACE(relative);
    const Mesh mesh = read_mesh(test::shared_data(relative));
    for (const bool ascii : {false, true}) {
      const Mesh back = read_stl(written(mesh, ascii), "back.stl");
      EXPECT_EQ(back.positions, mesh.positions);
      EXPECT_EQ(back.indices, mesh.indices);
      EXPECT_EQ(back.comments, mesh.comments);
      EXPECT_EQ(back.face_properties.size(), mesh.face_properties.size());
      EXPECT_EQ(back.source_encoding, ascii ? "ascii" : "binary_little_endian");
    }
    // Without welding the soup comes back corner for corner.
    const Mesh soup = read_mesh(test::shared_data(relative), {.weld_stl = false});
    EXPECT_EQ(soup.positions.size(), 3 * mesh.face_count());
    for (std::size_t c = 0; c < soup.positions.size(); ++c)
      ASSERT_EQ(soup.positions[c], mesh.positions[mesh.indices[c]]);
  }
}

TEST(StlRealFiles, WhatTheFilesHold) {
  NK_REQUIRE_DATA("meshes/pig.stl");
  const Mesh pig = read_mesh(test::shared_data("meshes/pig.stl"));
  EXPECT_EQ(pig.face_count(), 16848u);
  EXPECT_EQ(pig.positions.size(), 8642u);
  EXPECT_TRUE(pig.comments.empty());  // a header of spaces
  NK_REQUIRE_DATA("meshes/sphereWithHole.stl");
  const Mesh sphere = read_mesh(test::shared_data("meshes/sphereWithHole.stl"));
  EXPECT_EQ(sphere.face_count(), 285u);
  EXPECT_EQ(sphere.positions.size(), 146u);
  EXPECT_EQ(sphere.comments, (std::vector<std::string>{"tinysphere_withhole"}));
  EXPECT_EQ(sphere.positions[1], (Vec3{1.5f, 1.11177f, 0.05111f}));
}

// The same soup stored by its exporter as binary floats and as six-digit decimals: equal up to
// the decimal rounding (5e-7) plus half a float step.
TEST(StlRealFiles, SpiderAsciiAndBinaryAreTheSameMesh) {
  NK_REQUIRE_DATA("meshes/Spider_ascii.stl");
  NK_REQUIRE_DATA("meshes/Spider_binary.stl");
  const Mesh ascii = read_mesh(test::shared_data("meshes/Spider_ascii.stl"));
  const Mesh binary = read_mesh(test::shared_data("meshes/Spider_binary.stl"));
  EXPECT_EQ(ascii.face_count(), 1368u);
  EXPECT_EQ(ascii.positions.size(), 722u);
  ASSERT_EQ(ascii.positions.size(), binary.positions.size());
  EXPECT_EQ(ascii.indices, binary.indices);
  for (std::size_t v = 0; v < ascii.positions.size(); ++v) {
    EXPECT_NEAR(ascii.positions[v].x, binary.positions[v].x, 5.5e-7) << v;
    EXPECT_NEAR(ascii.positions[v].y, binary.positions[v].y, 5.5e-7) << v;
    EXPECT_NEAR(ascii.positions[v].z, binary.positions[v].z, 5.5e-7) << v;
  }
  EXPECT_EQ(ascii.comments, (std::vector<std::string>{"NoName_1"}));
  EXPECT_EQ(binary.comments, (std::vector<std::string>{"Generated by Caligari's trueSpace"}));
}

}  // namespace
}  // namespace nk

// Tests of the PLY reader and writer: exact parses of hand-written files in all three encodings
// (binary bytes built here), every scalar type under both spellings, lists of any count and
// item type, texcoord name variants, the binary fast paths against the general reader, the
// writer's exact output and order rule, and round trips of every real PLY in ../shared/data,
// field by field. Error messages are in malformed_ply_stl_test.cpp.
#include <algorithm>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Values = std::vector<double>;
using Indices = std::vector<std::uint32_t>;

// ---- building files -------------------------------------------------------------------

// Binary body bytes in either byte order (the test machine is little endian, as CI is).
struct Bytes {
  std::string data;
  bool big_endian = false;

  template <typename T>
  Bytes& put(T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if (big_endian) std::reverse(raw, raw + sizeof(T));
    data.append(raw, sizeof(T));
    return *this;
  }
  template <typename... T>
  Bytes& all(T... values) {
    (put(values), ...);
    return *this;
  }
};

std::string file_text(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

using nk::test::error_of;

std::string written(const Mesh& mesh, PlyEncoding encoding = PlyEncoding::SameAsInput) {
  const std::filesystem::path path = test::temp_dir("ply-write") / "mesh.ply";
  write_mesh(path, mesh, {.ply_encoding = encoding});
  return file_text(path);
}

Mesh reread(const Mesh& mesh, PlyEncoding encoding) { return read_ply(written(mesh, encoding), "again.ply"); }

// ---- comparing meshes field by field, floats bit for bit --------------------------------

void expect_same_property(const Property& a, const Property& b, const std::string& where) {
  EXPECT_EQ(a.name, b.name) << where;
  EXPECT_EQ(a.type, b.type) << where << " " << a.name;
  EXPECT_EQ(a.is_list, b.is_list) << where << " " << a.name;
  if (a.is_list) {
    EXPECT_EQ(a.list_count_type, b.list_count_type) << where << " " << a.name;
  }
  EXPECT_EQ(a.values, b.values) << where << " " << a.name;
  EXPECT_EQ(a.list_offsets, b.list_offsets) << where << " " << a.name;
}

void expect_same_properties(const std::vector<Property>& a, const std::vector<Property>& b, const std::string& where) {
  ASSERT_EQ(a.size(), b.size()) << where;
  for (std::size_t i = 0; i < a.size(); ++i) expect_same_property(a[i], b[i], where);
}

void expect_same_mesh(const Mesh& a, const Mesh& b, bool same_encoding = true) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.face_offsets, b.face_offsets);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.normal_indices, b.normal_indices);
  EXPECT_EQ(a.texcoords, b.texcoords);
  EXPECT_EQ(a.texcoord_indices, b.texcoord_indices);
  expect_same_properties(a.vertex_properties, b.vertex_properties, "vertex");
  expect_same_properties(a.face_properties, b.face_properties, "face");
  ASSERT_EQ(a.extra_elements.size(), b.extra_elements.size());
  for (std::size_t e = 0; e < a.extra_elements.size(); ++e) {
    EXPECT_EQ(a.extra_elements[e].name, b.extra_elements[e].name);
    EXPECT_EQ(a.extra_elements[e].count, b.extra_elements[e].count);
    expect_same_properties(a.extra_elements[e].properties, b.extra_elements[e].properties, a.extra_elements[e].name);
  }
  EXPECT_EQ(a.comments, b.comments);
  EXPECT_EQ(a.obj_info, b.obj_info);
  expect_same_properties(a.ply_vertex_layout, b.ply_vertex_layout, "vertex layout");
  expect_same_properties(a.ply_face_layout, b.ply_face_layout, "face layout");
  EXPECT_EQ(a.ply_element_order, b.ply_element_order);
  if (same_encoding) {
    EXPECT_EQ(a.source_encoding, b.source_encoding);
  }
}

// ---- one mesh, three encodings -----------------------------------------------------------

// Four vertices with positions, a colour channel between position and normal, normals, s t and
// a double; a triangle and a quad with an int and a texcoord list; one extra element.
const char* const sample_header_body = R"(comment made by hand
obj_info a test
element vertex 4
property float x
property float y
property float z
property uchar red
property float nx
property float ny
property float nz
property float s
property float t
property double quality
element face 2
property list uchar int vertex_indices
property int flags
property list uchar float texcoord
element edge 1
property int vertex1
property int vertex2
end_header
)";

std::string sample_ascii() {
  return std::string("ply\nformat ascii 1.0\n") + sample_header_body +
         "0 0 0 255 0 0 1 0 0 0.5\n"
         "1 0 0 128 0 0 1 1 0 -1.25\n"
         "1 1 0 0 0 0 1 1 1 3.141592653589793\n"
         "0 1 0 7 0 0 1 0 1 0\n"
         "3 0 1 2 5 6 0 0 1 0 1 1\n"
         "4 0 1 2 3 -7 0\n"
         "0 2\n";
}

std::string sample_binary(bool big_endian) {
  Bytes body{.data = {}, .big_endian = big_endian};
  const float xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::uint8_t red[4] = {255, 128, 0, 7};
  const float st[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const double quality[4] = {0.5, -1.25, 3.141592653589793, 0};
  for (int v = 0; v < 4; ++v)
    body.all(xyz[v][0], xyz[v][1], xyz[v][2], red[v], 0.0f, 0.0f, 1.0f, st[v][0], st[v][1], quality[v]);
  body.all(std::uint8_t(3), 0, 1, 2, 5, std::uint8_t(6), 0.0f, 0.0f, 1.0f, 0.0f, 1.0f, 1.0f);
  body.all(std::uint8_t(4), 0, 1, 2, 3, -7, std::uint8_t(0));
  body.all(0, 2);
  return std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") + " 1.0\n" +
         sample_header_body + body.data;
}

Property scalar(const char* name, ScalarType type, Values values) {
  Property property;
  property.name = name;
  property.type = type;
  property.values = std::move(values);
  return property;
}

Property declaration(const char* name, ScalarType type) { return scalar(name, type, {}); }

Property list_declaration(const char* name, ScalarType count_type, ScalarType type) {
  Property property = declaration(name, type);
  property.is_list = true;
  property.list_count_type = count_type;
  return property;
}

Mesh expected_sample() {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  mesh.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  mesh.indices = {0, 1, 2, 0, 1, 2, 3};
  mesh.face_offsets = {0, 3, 7};
  mesh.vertex_properties = {scalar("red", ScalarType::UInt8, {255, 128, 0, 7}),
                            scalar("quality", ScalarType::Float64, {0.5, -1.25, 3.141592653589793, 0})};
  Property texcoord = list_declaration("texcoord", ScalarType::UInt8, ScalarType::Float32);
  texcoord.values = {0, 0, 1, 0, 1, 1};
  texcoord.list_offsets = {0, 6, 6};
  mesh.face_properties = {scalar("flags", ScalarType::Int32, {5, -7}), texcoord};
  mesh.extra_elements = {
      {"edge", 1, {scalar("vertex1", ScalarType::Int32, {0}), scalar("vertex2", ScalarType::Int32, {2})}}};
  mesh.comments = {"made by hand"};
  mesh.obj_info = {"a test"};
  mesh.ply_vertex_layout = {declaration("x", ScalarType::Float32),  declaration("y", ScalarType::Float32),
                            declaration("z", ScalarType::Float32),  declaration("red", ScalarType::UInt8),
                            declaration("nx", ScalarType::Float32), declaration("ny", ScalarType::Float32),
                            declaration("nz", ScalarType::Float32), declaration("s", ScalarType::Float32),
                            declaration("t", ScalarType::Float32),  declaration("quality", ScalarType::Float64)};
  mesh.ply_face_layout = {list_declaration("vertex_indices", ScalarType::UInt8, ScalarType::Int32),
                          declaration("flags", ScalarType::Int32),
                          list_declaration("texcoord", ScalarType::UInt8, ScalarType::Float32)};
  mesh.ply_element_order = {"vertex", "face", "edge"};
  return mesh;
}

TEST(PlyRead, AsciiSampleExactly) {
  Mesh expected = expected_sample();
  expected.source_encoding = "ascii";
  expect_same_mesh(read_ply(sample_ascii(), "sample.ply"), expected);
}

TEST(PlyRead, BinaryLittleEndianSampleExactly) {
  Mesh expected = expected_sample();
  expected.source_encoding = "binary_little_endian";
  expect_same_mesh(read_ply(sample_binary(false), "sample.ply"), expected);
}

TEST(PlyRead, BinaryBigEndianSampleExactly) {
  Mesh expected = expected_sample();
  expected.source_encoding = "binary_big_endian";
  expect_same_mesh(read_ply(sample_binary(true), "sample.ply"), expected);
}

TEST(PlyRead, TheThreeEncodingsReadIdentically) {
  const Mesh ascii = read_ply(sample_ascii(), "a.ply");
  expect_same_mesh(ascii, read_ply(sample_binary(false), "b.ply"), false);
  expect_same_mesh(ascii, read_ply(sample_binary(true), "c.ply"), false);
}

TEST(PlyRead, CarriageReturnLineEndingsAndBlankHeaderLines) {
  std::string text = sample_ascii();
  std::string crlf;
  for (const char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  crlf.insert(crlf.find("element vertex"), "\r\n");
  Mesh expected = expected_sample();
  expected.source_encoding = "ascii";
  expect_same_mesh(read_ply(crlf, "crlf.ply"), expected);
}

// ---- scalar types -------------------------------------------------------------------------

struct TypeCase {
  const char* classic;
  const char* sized;
  ScalarType type;
  double lowest, highest;
};
const TypeCase type_cases[] = {
    {"char", "int8", ScalarType::Int8, -128, 127},
    {"uchar", "uint8", ScalarType::UInt8, 0, 255},
    {"short", "int16", ScalarType::Int16, -32768, 32767},
    {"ushort", "uint16", ScalarType::UInt16, 0, 65535},
    {"int", "int32", ScalarType::Int32, -2147483648.0, 2147483647.0},
    {"uint", "uint32", ScalarType::UInt32, 0, 4294967295.0},
    {"float", "float32", ScalarType::Float32, double(-std::numeric_limits<float>::max()),
     double(std::numeric_limits<float>::max())},
    {"double", "float64", ScalarType::Float64, -std::numeric_limits<double>::max(),
     std::numeric_limits<double>::denorm_min()},
};

template <typename T>
void put_as(Bytes& bytes, double value) {
  bytes.put(static_cast<T>(value));
}

void put_typed(Bytes& bytes, ScalarType type, double value) {
  switch (type) {
    case ScalarType::Int8: put_as<std::int8_t>(bytes, value); break;
    case ScalarType::UInt8: put_as<std::uint8_t>(bytes, value); break;
    case ScalarType::Int16: put_as<std::int16_t>(bytes, value); break;
    case ScalarType::UInt16: put_as<std::uint16_t>(bytes, value); break;
    case ScalarType::Int32: put_as<std::int32_t>(bytes, value); break;
    case ScalarType::UInt32: put_as<std::uint32_t>(bytes, value); break;
    case ScalarType::Float32: put_as<float>(bytes, value); break;
    case ScalarType::Float64: put_as<double>(bytes, value); break;
  }
}

// Every type under both spellings, as a scalar and as list items (with every integer type as the
// count), with its extreme values, in all three encodings.
TEST(PlyRead, EveryScalarTypeUnderBothSpellings) {
  for (const TypeCase& type : type_cases) {
    for (const char* spelling : {type.classic, type.sized}) {
      for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
        std::string header = std::string("ply\nformat ") + format +
                             " 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n";
        header += std::string("property ") + spelling + " value\n";
        header += std::string("property list ") +
                  (type.type == ScalarType::Float32 || type.type == ScalarType::Float64 ? "uint" : spelling) + " " +
                  spelling + " items\nend_header\n";
        const ScalarType count_type =
            (type.type == ScalarType::Float32 || type.type == ScalarType::Float64) ? ScalarType::UInt32 : type.type;
        std::string body;
        if (std::string(format) == "ascii") {
          body = fmt::format("1 2 3 {} 2 {} {}\n4 5 6 {} 0\n", type.lowest, type.highest, type.lowest, type.highest);
        } else {
          Bytes bytes{.data = {}, .big_endian = std::string(format) == "binary_big_endian"};
          bytes.all(1.0f, 2.0f, 3.0f);
          put_typed(bytes, type.type, type.lowest);
          put_typed(bytes, count_type, 2);
          put_typed(bytes, type.type, type.highest);
          put_typed(bytes, type.type, type.lowest);
          bytes.all(4.0f, 5.0f, 6.0f);
          put_typed(bytes, type.type, type.highest);
          put_typed(bytes, count_type, 0);
          body = bytes.data;
        }
        const std::string where = std::string(spelling) + " " + format;
        const Mesh mesh = read_ply(header + body, "types.ply");
        ASSERT_EQ(mesh.vertex_properties.size(), 2u) << where;
        const Property& value = mesh.vertex_properties[0];
        EXPECT_EQ(value.type, type.type) << where;
        EXPECT_EQ(value.values, (Values{type.lowest, type.highest})) << where;
        const Property& items = mesh.vertex_properties[1];
        EXPECT_TRUE(items.is_list) << where;
        EXPECT_EQ(items.type, type.type) << where;
        EXPECT_EQ(items.list_count_type, count_type) << where;
        EXPECT_EQ(items.values, (Values{type.highest, type.lowest})) << where;
        EXPECT_EQ(items.list_offsets, (Indices{0, 2, 2})) << where;
        EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{1, 2, 3}, {4, 5, 6}})) << where;
      }
    }
  }
}

TEST(PlyRead, DoublePositionsAreRoundedToFloatAndTheirTypeIsKept) {
  Bytes body;
  body.all(0.1, 0.2, 0.3, 1.0 / 3, 2.0, 1e-3);
  const Mesh mesh = read_ply(
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty double x\n"
      "property double y\nproperty double z\nend_header\n" +
          body.data,
      "double.ply");
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{0.1f, 0.2f, 0.3f}, {float(1.0 / 3), 2.0f, 1e-3f}}));
  ASSERT_EQ(mesh.ply_vertex_layout.size(), 3u);
  EXPECT_EQ(mesh.ply_vertex_layout[0].type, ScalarType::Float64);
  EXPECT_TRUE(mesh.indices.empty());
  EXPECT_EQ(mesh.ply_element_order, (std::vector<std::string>{"vertex"}));
  // ... and written back as double.
  const std::string text = written(mesh, PlyEncoding::Ascii);
  EXPECT_NE(text.find("property double x\nproperty double y\nproperty double z\n"), std::string::npos) << text;
}

TEST(PlyRead, IntegerPositionsBecomeFloats) {
  const Mesh mesh = read_ply(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty short x\nproperty int y\n"
      "property uchar z\nend_header\n-3 70000 200\n",
      "ints.ply");
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{-3, 70000, 200}}));
}

TEST(PlyRead, AsciiNumberSyntax) {
  const Mesh mesh = read_ply(
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nproperty int i\nend_header\n"
      "+1.5 -2e3 .25 +7\n\t1E-2   3.  -0 -0\n",
      "syntax.ply");
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{1.5f, -2000, 0.25f}, {0.01f, 3, -0.0f}}));
  EXPECT_EQ(mesh.vertex_properties[0].values, (Values{7, 0}));
  // Line breaks are not significant in the ascii body.
  const Mesh split = read_ply(
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1\n2 3 4\n5\n\n6\n",
      "split.ply");
  EXPECT_EQ(split.positions, (std::vector<Vec3>{{1, 2, 3}, {4, 5, 6}}));
}

// ---- names ---------------------------------------------------------------------------------

TEST(PlyRead, TexcoordNameVariants) {
  for (const auto& [u, v] : {std::pair{"s", "t"}, std::pair{"u", "v"}, std::pair{"texture_u", "texture_v"},
                             std::pair{"texture_s", "texture_t"}}) {
    const std::string text = fmt::format(
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
        "property float {}\nproperty float {}\nend_header\n1 2 3 0.25 0.75\n",
        u, v);
    const Mesh mesh = read_ply(text, "uv.ply");
    EXPECT_EQ(mesh.texcoords, (std::vector<Vec2>{{0.25f, 0.75f}})) << u;
    EXPECT_TRUE(mesh.vertex_properties.empty()) << u;
    // Written back with the same names.
    EXPECT_NE(written(mesh).find(fmt::format("property float {}\nproperty float {}\n", u, v)), std::string::npos) << u;
  }
}

TEST(PlyRead, IncompleteNormalsAndTexcoordsStayProperties) {
  const Mesh mesh = read_ply(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nproperty float nx\nproperty float ny\nproperty float u\n"
      "property float t\nend_header\n1 2 3 4 5 6 7\n",
      "partial.ply");
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_TRUE(mesh.texcoords.empty());
  ASSERT_EQ(mesh.vertex_properties.size(), 4u);
  EXPECT_EQ(mesh.vertex_properties[0].name, "nx");
  EXPECT_EQ(mesh.vertex_properties[3].name, "t");
  EXPECT_EQ(mesh.vertex_properties[3].values, (Values{7}));
}

TEST(PlyRead, VertexIndexSpellingAndUnknownElements) {
  const Mesh mesh = read_ply(
      "ply\nformat ascii 1.0\nelement material 2\nproperty uchar ambient_red\n"
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list ushort uint vertex_index\nelement empty_thing 1000\n"
      "end_header\n10\n20\n0 0 0\n1 0 0\n0 1 0\n3 2 1 0\n",
      "order.ply");
  EXPECT_EQ(mesh.indices, (Indices{2, 1, 0}));
  EXPECT_TRUE(mesh.face_offsets.empty());
  ASSERT_EQ(mesh.extra_elements.size(), 2u);
  EXPECT_EQ(mesh.extra_elements[0].name, "material");
  EXPECT_EQ(mesh.extra_elements[0].properties[0].values, (Values{10, 20}));
  EXPECT_EQ(mesh.extra_elements[1].name, "empty_thing");
  EXPECT_EQ(mesh.extra_elements[1].count, 1000u);
  EXPECT_EQ(mesh.ply_element_order, (std::vector<std::string>{"material", "vertex", "face", "empty_thing"}));
  // The writer keeps the element order and the list's name and types.
  const std::string text = written(mesh);
  EXPECT_EQ(text.substr(0, text.find("end_header")),
            "ply\nformat ascii 1.0\nelement material 2\nproperty uchar ambient_red\nelement vertex 3\n"
            "property float x\nproperty float y\nproperty float z\nelement face 1\n"
            "property list ushort uint vertex_index\nelement empty_thing 1000\n");
  expect_same_mesh(read_ply(text, "again.ply"), mesh);
}

TEST(PlyRead, BareTextLinesInTheHeaderAreKeptAsComments) {
  const Mesh mesh = read_ply(
      "ply\nformat ascii 1.0\nCreated by some exporter\ncomment  two spaces\ncomment\n"
      "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
      "bare.ply");
  EXPECT_EQ(mesh.comments, (std::vector<std::string>{"Created by some exporter", " two spaces", ""}));
  const std::string text = written(mesh);
  EXPECT_NE(text.find("comment Created by some exporter\ncomment  two spaces\ncomment\n"), std::string::npos) << text;
}

// ---- binary fast paths agree with the general reader ---------------------------------------

// A binary file with (x y z) or (x y z + other scalars) and uchar-int triangles reads through the
// fast paths; the same data with one quad at the end, or a face property, goes through the
// general reader. Both must give the same arrays.
TEST(PlyRead, BinaryFastPathsMatchTheGeneralReader) {
  const Mesh sphere = icosphere(3);
  for (const bool big_endian : {false, true}) {
    for (const bool extra_vertex_property : {false, true}) {
      Bytes body{.data = {}, .big_endian = big_endian};
      for (std::size_t v = 0; v < sphere.positions.size(); ++v) {
        body.all(sphere.positions[v].x, sphere.positions[v].y, sphere.positions[v].z);
        if (extra_vertex_property) body.put(std::uint16_t(v));
      }
      Bytes faces = body;
      faces.data.clear();
      Bytes faces_with_flag = faces;
      for (std::size_t f = 0; f < sphere.face_count(); ++f) {
        faces.put(std::uint8_t(3));
        faces_with_flag.put(std::uint8_t(3));
        for (int k = 0; k < 3; ++k) {
          faces.put(std::int32_t(sphere.indices[3 * f + k]));
          faces_with_flag.put(std::int32_t(sphere.indices[3 * f + k]));
        }
        faces_with_flag.put(std::uint8_t(f % 7));
      }
      const std::string header = fmt::format(
          "ply\nformat {} 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n{}"
          "element face {}\nproperty list uchar int vertex_indices\n",
          big_endian ? "binary_big_endian" : "binary_little_endian", sphere.positions.size(),
          extra_vertex_property ? "property ushort id\n" : "", sphere.face_count());
      const Mesh fast = read_ply(header + "end_header\n" + body.data + faces.data, "fast.ply");
      const Mesh general =
          read_ply(header + "property uchar flag\nend_header\n" + body.data + faces_with_flag.data, "general.ply");
      EXPECT_EQ(fast.positions, sphere.positions);
      EXPECT_EQ(fast.indices, sphere.indices);
      EXPECT_TRUE(fast.face_offsets.empty());
      EXPECT_EQ(general.positions, sphere.positions);
      EXPECT_EQ(general.indices, sphere.indices);
      EXPECT_TRUE(general.face_offsets.empty());
      ASSERT_EQ(general.face_properties.size(), 1u);
      EXPECT_EQ(general.face_properties[0].values[8], 1);
      if (extra_vertex_property) {
        ASSERT_EQ(fast.vertex_properties.size(), 1u);
        EXPECT_EQ(fast.vertex_properties[0].values[41], 41);
      }
    }
  }
}

TEST(PlyRead, BinaryTrianglesThenAPolygonFallBackToOffsets) {
  Bytes body;
  body.all(0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f);
  body.all(std::uint8_t(3), 0u, 1u, 2u, std::uint8_t(4), 0u, 1u, 2u, 3u, std::uint8_t(3), 3u, 2u, 1u);
  const Mesh mesh = read_ply(
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement face 3\nproperty list uchar uint vertex_indices\n"
      "end_header\n" +
          body.data,
      "mixed.ply");
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 0, 1, 2, 3, 3, 2, 1}));
  EXPECT_EQ(mesh.face_offsets, (Indices{0, 3, 7, 10}));
}

TEST(PlyRead, ATrailingLineBreakAfterABinaryBodyIsAccepted) {
  Bytes body;
  body.all(1.f, 2.f, 3.f);
  const Mesh mesh = read_ply(
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nend_header\r\n" +
          body.data + "\r\n",
      "newline.ply");
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{1, 2, 3}}));
}

// ---- writing ------------------------------------------------------------------------------

TEST(PlyWrite, AsciiOutputExactly) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0.1f, 0}, {0, 0, -2.5f}};
  mesh.indices = {0, 1, 2, 0, 2, 3, 1};
  mesh.face_offsets = {0, 3, 7};
  mesh.comments = {"first", "two\nlines"};
  mesh.vertex_properties = {scalar("confidence", ScalarType::Float64, {0.1, 1, 2, 3})};
  mesh.face_properties = {scalar("part", ScalarType::Int16, {-1, 300})};
  EXPECT_EQ(written(mesh, PlyEncoding::Ascii),
            "ply\nformat ascii 1.0\ncomment first\ncomment two\ncomment lines\nelement vertex 4\n"
            "property float x\nproperty float y\nproperty float z\nproperty double confidence\n"
            "element face 2\nproperty list uchar int vertex_indices\nproperty short part\nend_header\n"
            "0 0 0 0.1\n1 0 0 1\n0 0.1 0 2\n0 0 -2.5 3\n3 0 1 2 -1\n4 0 2 3 1 300\n");
}

TEST(PlyWrite, BinaryOutputExactly) {
  Mesh mesh;
  mesh.positions = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  mesh.indices = {0, 1, 2};
  mesh.normals = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}};
  for (const bool big_endian : {false, true}) {
    Bytes body{.data = {}, .big_endian = big_endian};
    for (int v = 0; v < 3; ++v)
      body.all(mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z, mesh.normals[v].x, mesh.normals[v].y,
               mesh.normals[v].z);
    body.all(std::uint8_t(3), 0, 1, 2);
    EXPECT_EQ(written(mesh, big_endian ? PlyEncoding::BinaryBigEndian : PlyEncoding::BinaryLittleEndian),
              std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\n"
                  "property float ny\nproperty float nz\nelement face 1\nproperty list uchar int vertex_indices\n"
                  "end_header\n" +
                  body.data);
  }
  // SameAsInput without a recorded encoding: binary little endian.
  EXPECT_NE(written(mesh).find("format binary_little_endian 1.0\n"), std::string::npos);
}

// Little endian on this machine takes write_binary_direct (src/io/ply.cpp): float columns of
// the mesh's own arrays and the index list copied as they are; big endian the general path.
// Both byte for byte, with texcoords and mixed face sizes, and the direct path declines a
// vertex element with a column of another source (a property) or of another type (double x).
TEST(PlyWrite, BinaryOutputOfTexcoordsPolygonsAndPropertiesExactly) {
  Mesh mesh;
  mesh.positions = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {-0.0f, 1e-30f, 3e30f}};
  mesh.indices = {0, 1, 2, 0, 2, 3, 1};
  mesh.face_offsets = {0, 3, 7};
  mesh.normals = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0.6f, 0.8f, 0}};
  mesh.texcoords = {{0.25f, 0.5f}, {1, 0}, {0, 1}, {0.125f, 0.75f}};
  const std::string faces_header = "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  auto face_bytes = [&](Bytes& body) { body.all(std::uint8_t(3), 0, 1, 2, std::uint8_t(4), 0, 2, 3, 1); };
  for (const bool big_endian : {false, true}) {
    const PlyEncoding encoding = big_endian ? PlyEncoding::BinaryBigEndian : PlyEncoding::BinaryLittleEndian;
    const std::string format = std::string("ply\nformat ") +
                               (big_endian ? "binary_big_endian" : "binary_little_endian") + " 1.0\nelement vertex 4\n";
    Bytes body{.data = {}, .big_endian = big_endian};
    for (int v = 0; v < 4; ++v)
      body.all(mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z, mesh.normals[v].x, mesh.normals[v].y,
               mesh.normals[v].z, mesh.texcoords[v].x, mesh.texcoords[v].y);
    face_bytes(body);
    EXPECT_EQ(written(mesh, encoding),
              format +
                  "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                  "property float nz\nproperty float s\nproperty float t\n" +
                  faces_header + body.data);

    Mesh with_property = mesh;
    with_property.normals.clear();
    with_property.texcoords.clear();
    with_property.vertex_properties.push_back(scalar("weight", ScalarType::Float32, {0.5, 1, 2, 4}));
    Bytes property_body{.data = {}, .big_endian = big_endian};
    for (int v = 0; v < 4; ++v)
      property_body.all(mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z, float(0.5 * (1 << v)));
    face_bytes(property_body);
    EXPECT_EQ(written(with_property, encoding),
              format + "property float x\nproperty float y\nproperty float z\nproperty float weight\n" + faces_header +
                  property_body.data);
  }
  // Double positions, as read: written back as double by the general path.
  const Mesh doubles = read_ply(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\n"
      "end_header\n1 2 3\n",
      "doubles.ply");
  Bytes double_body;
  double_body.all(1.0, 2.0, 3.0);
  EXPECT_EQ(written(doubles, PlyEncoding::BinaryLittleEndian),
            "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
            "property double z\nend_header\n" +
                double_body.data);
}

TEST(PlyWrite, KeepsTheInputEncodingUnlessToldOtherwise) {
  for (const auto& [text, encoding] :
       {std::pair{sample_ascii(), "ascii"}, std::pair{sample_binary(false), "binary_little_endian"},
        std::pair{sample_binary(true), "binary_big_endian"}}) {
    const Mesh mesh = read_ply(text, "sample.ply");
    EXPECT_NE(written(mesh).find(std::string("format ") + encoding + " 1.0\n"), std::string::npos);
    EXPECT_NE(written(mesh, PlyEncoding::Ascii).find("format ascii 1.0\n"), std::string::npos);
  }
}

TEST(PlyWrite, SampleRoundTripsInEveryEncoding) {
  const Mesh mesh = read_ply(sample_ascii(), "sample.ply");
  for (const PlyEncoding encoding :
       {PlyEncoding::SameAsInput, PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian})
    expect_same_mesh(reread(mesh, encoding), mesh, encoding == PlyEncoding::SameAsInput);
  // The header comes back exactly as it was read.
  const std::string text = written(mesh);
  EXPECT_EQ(text, sample_ascii());
}

// The order rule: new normals go right after z, new texcoords after them, new properties at the
// end; recorded columns keep their place and type.
TEST(PlyWrite, NewAttributesGoWhereTheOrderRuleSays) {
  Mesh mesh = read_ply(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar red\nproperty double x\n"
      "property double y\nproperty double z\nproperty int id\nend_header\n9 1 2 3 4\n",
      "rule.ply");
  mesh.normals = {{0, 0, 1}};
  mesh.texcoords = {{0.5f, 0.5f}};
  mesh.vertex_properties.push_back(scalar("weight", ScalarType::Float32, {0.25}));
  const std::string text = written(mesh);
  EXPECT_EQ(text,
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar red\nproperty double x\nproperty double y\n"
            "property double z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float s\n"
            "property float t\nproperty int id\nproperty float weight\nend_header\n9 1 2 3 0 0 1 0.5 0.5 4 0.25\n");
  // Dropping the normals again drops their columns.
  Mesh without = read_ply(text, "again.ply");
  without.normals.clear();
  EXPECT_EQ(written(without).find("nx"), std::string::npos);
}

TEST(PlyWrite, WidensTheIndexListWhenNeeded) {
  Mesh mesh;
  for (int i = 0; i < 300; ++i) mesh.positions.push_back({float(std::cos(i * 0.02)), float(std::sin(i * 0.02)), 0});
  for (std::uint32_t i = 0; i < 300; ++i) mesh.indices.push_back(i);
  mesh.face_offsets = {0, 300};
  const std::string text = written(mesh, PlyEncoding::BinaryLittleEndian);
  EXPECT_NE(text.find("property list ushort int vertex_indices\n"), std::string::npos);
  const Mesh back = read_ply(text, "wide.ply");
  EXPECT_EQ(back.indices, mesh.indices);
  EXPECT_EQ(back.face_offsets, mesh.face_offsets);
}

TEST(PlyWrite, PerCornerNormalsMustBeSplitFirst) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2};
  mesh.normals = {{0, 0, 1}};
  mesh.normal_indices = {0, 0, 0};
  const std::filesystem::path folder = test::temp_dir("ply-corner-normals");
  EXPECT_EQ(error_of([&] { write_mesh(folder / "out.ply", mesh); }),
            "write_ply: the mesh has per-corner normals (normal_indices), but PLY stores one normal per vertex: "
            "split vertices first (nk::split_vertices) so that each vertex has one normal");
  EXPECT_TRUE(std::filesystem::is_empty(folder));  // no partial or temporary file left
}

TEST(PlyWrite, AFailedWriteLeavesTheOldFileAlone) {
  const std::filesystem::path folder = test::temp_dir("ply-atomic");
  const std::filesystem::path path = folder / "mesh.ply";
  { std::ofstream(path) << "old contents"; }
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2};
  mesh.vertex_properties = {scalar("red", ScalarType::UInt8, {0, 256, 1})};
  EXPECT_EQ(error_of([&] { write_mesh(path, mesh); }),
            "write_ply: vertex property 'red': value 256 does not fit uchar");
  EXPECT_EQ(file_text(path), "old contents");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), std::filesystem::directory_iterator()), 1);
}

TEST(PlyWrite, RejectsWhatPlyCannotHold) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2};
  Mesh per_corner_uv = mesh;
  per_corner_uv.texcoords = {{0, 0}};
  per_corner_uv.texcoord_indices = {0, 0, 0};
  EXPECT_EQ(error_of([&] { written(per_corner_uv); }),
            "write_ply: the mesh has per-corner texcoords (texcoord_indices), but PLY stores one texcoord per vertex: "
            "split vertices first (nk::split_vertices) so that each vertex has one texcoord");
  Mesh bad_index = mesh;
  bad_index.indices[2] = 3;
  EXPECT_EQ(error_of([&] { written(bad_index); }), "write_ply: index of corner 2 is 3, but there are 3 vertices");
  Mesh clash = mesh;
  clash.vertex_properties = {scalar("x", ScalarType::Float32, {0, 0, 0})};
  EXPECT_EQ(error_of([&] { written(clash); }), "write_ply: element vertex would have two properties named 'x'");
  Mesh spaced = mesh;
  spaced.vertex_properties = {scalar("my value", ScalarType::Float32, {0, 0, 0})};
  EXPECT_EQ(error_of([&] { written(spaced); }), "write_ply: property name 'my value' is not a single printable word");
  Mesh short_property = mesh;
  short_property.face_properties = {scalar("part", ScalarType::Int32, {1, 2})};
  EXPECT_EQ(error_of([&] { written(short_property); }),
            "write_ply: face property 'part' has 2 values, but element face has 1");
}

// ---- real files ---------------------------------------------------------------------------

const char* const real_plys[] = {"meshes/Wuson.ply",       "meshes/cube_binary.ply", "meshes/cube_uv.ply",
                                 "meshes/float-color.ply", "points/hippo1.ply",      "points/ball.ply"};

TEST(PlyRealFiles, RoundTripInEveryEncodingPreservesEverything) {
  for (const char* relative : real_plys) {
    if (!std::filesystem::exists(test::shared_data(relative)))
      GTEST_SKIP() << "shared test data not found: " << relative;
    SCOPED_TRACE(relative);
    const Mesh mesh = read_mesh(test::shared_data(relative));
    for (const PlyEncoding encoding :
         {PlyEncoding::SameAsInput, PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian, PlyEncoding::BinaryBigEndian})
      expect_same_mesh(reread(mesh, encoding), mesh, encoding == PlyEncoding::SameAsInput);
  }
}

TEST(PlyRealFiles, WhatTheFilesHold) {
  NK_REQUIRE_DATA("meshes/Wuson.ply");
  const Mesh wuson = read_mesh(test::shared_data("meshes/Wuson.ply"));
  EXPECT_EQ(wuson.positions.size(), 11184u);
  EXPECT_EQ(wuson.face_count(), 3732u);
  EXPECT_EQ(wuson.normals.size(), 11184u);
  EXPECT_EQ(wuson.texcoords.size(), 11184u);
  EXPECT_EQ(wuson.comments, (std::vector<std::string>{"Created by Blender3D 247 - www.blender.org, source file: "}));
  EXPECT_EQ(wuson.positions[0], (Vec3{0.163313f, 0.540615f, -0.268688f}));
  EXPECT_EQ(wuson.texcoords[0], (Vec2{0.681180f, 0.275678f}));
  EXPECT_EQ((Indices(wuson.indices.end() - 3, wuson.indices.end())), (Indices{11181, 11182, 11183}));

  NK_REQUIRE_DATA("meshes/cube_binary.ply");
  const Mesh cube = read_mesh(test::shared_data("meshes/cube_binary.ply"));
  EXPECT_EQ(cube.positions.size(), 8u);
  EXPECT_EQ(cube.indices.size(), 36u);
  EXPECT_TRUE(cube.face_offsets.empty());
  EXPECT_EQ(cube.source_encoding, "binary_little_endian");
  EXPECT_EQ(cube.comments, (std::vector<std::string>{"VCGLIB generated"}));

  NK_REQUIRE_DATA("meshes/cube_uv.ply");
  const Mesh cube_uv = read_mesh(test::shared_data("meshes/cube_uv.ply"));
  EXPECT_EQ(cube_uv.face_offsets, (Indices{0, 4, 8, 12, 16, 20, 24}));
  EXPECT_EQ((Indices(cube_uv.indices.end() - 4, cube_uv.indices.end())), (Indices{20, 21, 22, 23}));

  NK_REQUIRE_DATA("meshes/float-color.ply");
  const Mesh colour = read_mesh(test::shared_data("meshes/float-color.ply"));
  ASSERT_EQ(colour.vertex_properties.size(), 4u);
  EXPECT_EQ(colour.vertex_properties[2].name, "blue");
  EXPECT_EQ(colour.vertex_properties[2].type, ScalarType::Float32);
  EXPECT_EQ(colour.vertex_properties[2].values, (Values{1, 1, 1}));
  EXPECT_EQ(colour.positions[2], (Vec3{200, 200, 0}));

  NK_REQUIRE_DATA("points/hippo1.ply");
  const Mesh hippo = read_mesh(test::shared_data("points/hippo1.ply"));
  EXPECT_EQ(hippo.positions.size(), 6104u);
  EXPECT_EQ(hippo.normals.size(), 6104u);
  EXPECT_EQ(hippo.ply_vertex_layout[0].type, ScalarType::Float64);
  EXPECT_TRUE(hippo.indices.empty());
}

}  // namespace
}  // namespace nk

// Every error the PLY and STL readers report, with its exact message and place: "FILE:LINE:
// what" in headers and text bodies, "FILE: byte N: what" in binary bodies. Each input is the
// smallest file that reaches the error; binary offsets are computed from the bytes built here.
#include <algorithm>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "normalkit/error.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using nk::test::error_of;

std::string ply_error(const std::string& bytes) {
  return error_of([&] { read_ply(bytes, "bad.ply"); });
}
std::string stl_error(const std::string& bytes) {
  return error_of([&] { read_stl(bytes, "bad.stl"); });
}

template <typename... T>
std::string little_endian(T... values) {
  std::string bytes;
  auto put = [&](auto value) { bytes.append(reinterpret_cast<const char*>(&value), sizeof value); };
  (put(values), ...);
  return bytes;
}

const std::string xyz = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
const std::string ascii_xyz = "ply\nformat ascii 1.0\n" + xyz;  // lines 1-6
const std::string binary_xyz = "ply\nformat binary_little_endian 1.0\n" + xyz;
const std::string three_vertices = "0 0 0\n1 0 0\n0 1 0\n";
const std::string three_binary_vertices = little_endian(0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f);

// ---- PLY header ---------------------------------------------------------------------------

TEST(PlyErrors, EmptyFile) {
  EXPECT_EQ(ply_error(""), "bad.ply:1: empty file (a PLY file starts with 'ply')");
  NK_REQUIRE_DATA("malformed/empty.ply");
  const std::filesystem::path path = test::shared_data("malformed/empty.ply");
  EXPECT_EQ(error_of([&] { read_mesh(path); }), path.string() + ":1: empty file (a PLY file starts with 'ply')");
}

TEST(PlyErrors, HeaderLines) {
  EXPECT_EQ(ply_error("plx\n"), "bad.ply:1: not a PLY file: the first line is 'plx', expected 'ply'");
  EXPECT_EQ(ply_error(std::string("\x01\x02ply\n", 6)),
            "bad.ply:1: not a PLY file: the first line is '??ply', expected 'ply'");
  EXPECT_EQ(ply_error("ply\nformat binary 1.0\n"),
            "bad.ply:2: unknown format 'binary' (expected ascii, binary_little_endian or binary_big_endian)");
  EXPECT_EQ(ply_error("ply\nformat ascii 2.0\n"), "bad.ply:2: unsupported PLY version '2.0' (expected 1.0)");
  EXPECT_EQ(ply_error("ply\nformat ascii\n"),
            "bad.ply:2: expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nformat ascii 1.0\n"), "bad.ply:3: second format line");
  EXPECT_EQ(ply_error("ply\nelement vertex 0\nformat ascii 1.0\n"),
            "bad.ply:3: the format line must come before the first element");
  EXPECT_EQ(ply_error("ply\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n"),
            "bad.ply:6: no format line before end_header");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nproperty float x\n"), "bad.ply:3: property before any element");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\n"),
            "bad.ply:4: unknown property type 'flot'");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float\n"),
            "bad.ply:4: expected 'property <type> <name>'");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\n"),
            "bad.ply:4: list count type 'float' is not an integer type");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar vertex_indices\n"),
            "bad.ply:4: expected 'property list <count type> <item type> <name>'");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex -1\n"),
            "bad.ply:3: element count '-1' is not a non-negative integer");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex 3x\n"),
            "bad.ply:3: element count '3x' is not a non-negative integer");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex\n"), "bad.ply:3: expected 'element <name> <count>'");
  EXPECT_EQ(ply_error(ascii_xyz + "property uchar x\n"), "bad.ply:7: element 'vertex' declares property 'x' twice");
  EXPECT_EQ(ply_error(ascii_xyz + "element vertex 1\n"), "bad.ply:7: second element 'vertex'");
  EXPECT_EQ(ply_error(ascii_xyz + "end_header now\n"), "bad.ply:7: unexpected words after end_header");
  EXPECT_EQ(ply_error(ascii_xyz + "comment no end\n"), "bad.ply:7: the header has no end_header line");
}

TEST(PlyErrors, HeaderMeaning) {
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement point 1\nproperty float x\nend_header\n1\n"),
            "bad.ply:5: the header declares no 'vertex' element");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float z\nend_header\n1 2\n"),
            "bad.ply:3: element 'vertex' has no property 'y'");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\n"
                      "property float z\nend_header\n1 1 2 3\n"),
            "bad.ply:4: vertex property 'x' must not be a list");
  EXPECT_EQ(ply_error(ascii_xyz + "element face 1\nproperty list uchar float vertex_indices\nend_header\n" +
                      three_vertices + "3 0 1 2\n"),
            "bad.ply:8: face property 'vertex_indices' must be a list of an integer type");
  EXPECT_EQ(ply_error(ascii_xyz + "element face 1\nproperty int flags\nend_header\n" + three_vertices + "3\n"),
            "bad.ply:7: element 'face' has no vertex_indices list");
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex 18446744073709551615\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n"),
            "bad.ply:3: more vertices than 32-bit indices can number");
}

// ---- PLY counts against the file size ------------------------------------------------------

TEST(PlyErrors, DeclaredCountsMustFitTheFile) {
  EXPECT_EQ(ply_error("ply\nformat ascii 1.0\nelement vertex 1000000\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n0 0 0\n"),
            "bad.ply:3: element 'vertex' declares 1000000 entries, but the 6 bytes after the header cannot hold them");
  EXPECT_EQ(ply_error(binary_xyz + "element face 1000\nproperty list uchar int vertex_indices\nend_header\n" +
                      three_binary_vertices),
            "bad.ply:7: element 'face' declares 1000 entries, but the 36 bytes after the header cannot hold them");
  EXPECT_EQ(ply_error(binary_xyz + "element junk 18446744073709551615\nproperty uchar value\nend_header\n" +
                      three_binary_vertices),
            "bad.ply:7: element 'junk' declares 18446744073709551615 entries, but the 36 bytes after the header cannot "
            "hold them");
  EXPECT_EQ(ply_error(binary_xyz + "end_header\n" + three_binary_vertices.substr(0, 35)),
            "bad.ply:3: element 'vertex' declares 3 entries, but the 35 bytes after the header cannot hold them");
}

TEST(PlyErrors, ListCounts) {
  const std::string binary_face = binary_xyz + "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::size_t face_start = binary_face.size() + 36;
  EXPECT_EQ(
      ply_error(binary_face + three_binary_vertices + little_endian(std::uint8_t(255), 0, 1, 2)),
      fmt::format(
          "bad.ply: byte {}: face 0: list 'vertex_indices' has count 255, more than the rest of the file can hold",
          face_start));
  const std::string signed_count = binary_xyz + "element face 1\nproperty list char int vertex_indices\nend_header\n";
  EXPECT_EQ(
      ply_error(signed_count + three_binary_vertices + little_endian(std::int8_t(-1), 0, 1, 2)),
      fmt::format("bad.ply: byte {}: face 0: list 'vertex_indices' has a negative count -1", signed_count.size() + 36));
  const std::string ascii_face = ascii_xyz + "element face 1\nproperty list char int vertex_indices\nend_header\n";
  EXPECT_EQ(ply_error(ascii_face + three_vertices + "-3 0 1 2\n"),
            "bad.ply:13: face 0: list 'vertex_indices' has a negative count -3");
  const std::string ascii_wide = ascii_xyz + "element face 1\nproperty list uint int vertex_indices\nend_header\n";
  EXPECT_EQ(ply_error(ascii_wide + three_vertices + "99999 0 1 2\n"),
            "bad.ply:13: face 0: list 'vertex_indices' has count 99999, more than the rest of the file can hold");
}

// ---- PLY bodies ----------------------------------------------------------------------------

TEST(PlyErrors, AsciiValues) {
  const std::string header = ascii_xyz + "property uchar red\nproperty int id\nend_header\n";  // body from line 10
  EXPECT_EQ(ply_error(header + "0 0 0 1 1\n0 abc 0 1 1\n0 0 0 1 1\n"),
            "bad.ply:11: vertex 1, property 'y': 'abc' is not a number");
  EXPECT_EQ(ply_error(header + "0 0 0 1 1\n0 0 0 1 1\n0 0 0 300 1\n"),
            "bad.ply:12: vertex 2, property 'red': 300 is out of range for uchar");
  EXPECT_EQ(ply_error(header + "0 0 0 1 1.5\n0 0 0 1 1\n0 0 0 1 1\n"),
            "bad.ply:10: vertex 0, property 'id': '1.5' is not an integer");
  EXPECT_EQ(ply_error(header + "0 0 0 1 1\n0 0 0 -1 1\n0 0 0 1 1\n"),
            "bad.ply:11: vertex 1, property 'red': -1 is out of range for uchar");
  EXPECT_EQ(ply_error(header + "0 0 0 1 99999999999\n0 0 0 1 1\n0 0 0 1 1\n"),
            "bad.ply:10: vertex 0, property 'id': 99999999999 is out of range for int");
  EXPECT_EQ(ply_error(header + "1e39 0 0 1 1\n0 0 0 1 1\n0 0 0 1 1\n"),
            "bad.ply:10: vertex 0, property 'x': '1e39' is out of range for float");
  EXPECT_EQ(ply_error(header + "0 0 0 1 1\nnan 0 0 1 1\n0 0 0 1 1\n"), "bad.ply:11: vertex 1: x is not finite (nan)");
  EXPECT_EQ(ply_error(header + "0 0 0 1 1\n0 0 0 1 1\n0 0 -inf 1 1\n"), "bad.ply:12: vertex 2: z is not finite (-inf)");
}

TEST(PlyErrors, AsciiStructure) {
  const std::string header = ascii_xyz + "end_header\n";  // body from line 8
  EXPECT_EQ(ply_error(header + "0.000 0.000 0.000\n1.000 0.000 0.000\n0.000 1.000"),
            "bad.ply:10: file ends inside vertex 2 of 3");
  EXPECT_EQ(ply_error(header + three_vertices + "junk\n"),
            "bad.ply:11: unexpected data after the last element: 'junk'");
  EXPECT_EQ(ply_error(header + three_vertices + "\n\n  \t\n"), "(no error)");  // trailing whitespace is fine
  const std::string faces =
      ascii_xyz + "element face 2\nproperty list uchar int vertex_indices\nend_header\n";  // body from line 10
  EXPECT_EQ(ply_error(faces + three_vertices + "3 0 1 2\n3 2 1 3\n"),
            "bad.ply:14: index 2 of face 1 is 3, but there are 3 vertices");
  EXPECT_EQ(ply_error(faces + three_vertices + "3 0 1 -1\n3 2 1 0\n"),
            "bad.ply:13: index 2 of face 0 is -1, but there are 3 vertices");
  EXPECT_EQ(ply_error(faces + three_vertices + "3 0 1 2\n2 0 1\n"),
            "bad.ply:14: face 1 has 2 corners; a face needs at least 3");
}

TEST(PlyErrors, BinaryBodies) {
  // Face indices out of range: the fast path declines, the general reader names the place.
  const std::string faces = binary_xyz + "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  const std::size_t first_face = faces.size() + 36;
  EXPECT_EQ(
      ply_error(faces + three_binary_vertices + little_endian(std::uint8_t(3), 0, 1, 2, std::uint8_t(3), 2, 1, 9001)),
      fmt::format("bad.ply: byte {}: index 2 of face 1 is 9001, but there are 3 vertices", first_face + 13 + 9));
  EXPECT_EQ(
      ply_error(faces + three_binary_vertices + little_endian(std::uint8_t(3), 0, -5, 2, std::uint8_t(3), 2, 1, 0)),
      fmt::format("bad.ply: byte {}: index 1 of face 0 is -5, but there are 3 vertices", first_face + 5));
  EXPECT_EQ(ply_error(faces + three_binary_vertices + little_endian(std::uint8_t(3), 0, 1, 2, std::uint8_t(1), 2)),
            fmt::format("bad.ply: byte {}: face 1 has 1 corners; a face needs at least 3", first_face + 13));
  // A value after a list missing at the end of the file.
  const std::string flagged =
      binary_xyz + "element face 2\nproperty list uchar int vertex_indices\nproperty int flag\nend_header\n";
  const std::string two_faces = little_endian(std::uint8_t(3), 0, 1, 2, 7, std::uint8_t(3), 2, 1, 0);
  EXPECT_EQ(ply_error(flagged + three_binary_vertices + two_faces),
            fmt::format("bad.ply: byte {}: file ends inside face 1 of 2", flagged.size() + 36 + 17 + 13));
  // Trailing bytes: whitespace is accepted, anything else is not.
  const std::string vertices_only = binary_xyz + "end_header\n";
  EXPECT_EQ(ply_error(vertices_only + three_binary_vertices + "\n"), "(no error)");
  EXPECT_EQ(
      ply_error(vertices_only + three_binary_vertices + "abcd"),
      fmt::format("bad.ply: byte {}: 4 bytes of unexpected data after the last element", vertices_only.size() + 36));
  // Non-finite coordinates, also found through the fast path.
  const float infinity = std::numeric_limits<float>::infinity();
  EXPECT_EQ(ply_error(vertices_only + little_endian(0.f, 0.f, 0.f, 1.f, infinity, 0.f, 0.f, 1.f, 0.f)),
            fmt::format("bad.ply: byte {}: vertex 1: y is not finite (inf)", vertices_only.size() + 16));
  const std::string doubles =
      "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
      "property double z\nend_header\n";
  std::string huge = little_endian(0.0, 1e300, 0.0);
  std::reverse(huge.begin() + 8, huge.begin() + 16);  // big endian
  EXPECT_EQ(ply_error(doubles + huge),
            fmt::format("bad.ply: byte {}: vertex 0: y is not finite (inf)", doubles.size() + 8));
}

// ---- STL ----------------------------------------------------------------------------------

std::string binary_stl(const std::string& header, std::uint32_t count, std::size_t records) {
  std::string bytes = header;
  bytes.resize(80, '\0');
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  for (std::size_t r = 0; r < records; ++r)
    bytes += little_endian(0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, std::uint16_t(0));
  return bytes;
}

TEST(StlErrors, EncodingAndSize) {
  EXPECT_EQ(stl_error(""), "bad.stl: empty file");
  EXPECT_EQ(stl_error("not an stl"),
            "bad.stl: not an STL file: 10 bytes are too few for a binary STL (84 at least) and the file does not start "
            "with 'solid'");
  EXPECT_EQ(stl_error(binary_stl("header", 2, 2).substr(0, 174)),
            "bad.stl: byte 80: binary STL declares 2 triangles, which take 184 bytes, but the file has 174 bytes");
  EXPECT_EQ(stl_error(binary_stl("header", 1, 1) + "x"),
            "bad.stl: byte 80: binary STL declares 1 triangles, which take 134 bytes, but the file has 135 bytes");
  // A binary header that starts with "solid" does not make a short binary file ascii.
  EXPECT_EQ(stl_error(binary_stl("solid but binary", 3, 2)),
            "bad.stl: byte 80: binary STL declares 3 triangles, which take 234 bytes, but the file has 184 bytes");
}

TEST(StlErrors, BinaryValues) {
  std::string bytes = binary_stl("", 2, 2);
  const float infinity = std::numeric_limits<float>::infinity();
  std::memcpy(&bytes[84 + 50 + 12 + 12 + 8], &infinity, 4);  // triangle 1, vertex 1, z
  EXPECT_EQ(stl_error(bytes), "bad.stl: byte 166: vertex 1 of triangle 1 is not finite (1, 0, inf)");
}

TEST(StlErrors, AsciiStructure) {
  const std::string facet_start = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n";  // lines 1-4
  EXPECT_EQ(stl_error("solid x\n"), "bad.stl:2: file ends before 'endsolid'");
  EXPECT_EQ(stl_error("solid x\nfoo\n"), "bad.stl:2: expected 'facet' or 'endsolid', found 'foo'");
  EXPECT_EQ(stl_error("solid x\nfacet norml 0 0 1\n"), "bad.stl:2: expected 'normal', found 'norml'");
  EXPECT_EQ(stl_error("solid x\nfacet normal 0 0 1\nouter\nvertex\n"), "bad.stl:4: expected 'loop', found 'vertex'");
  EXPECT_EQ(stl_error(facet_start + "vertx 1 0 0\n"), "bad.stl:5: expected 'vertex' or 'endloop', found 'vertx'");
  EXPECT_EQ(stl_error(facet_start + "vertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n"),
            "bad.stl:7: facet 0 has more than 3 vertices (STL facets are triangles)");
  EXPECT_EQ(stl_error(facet_start + "vertex 1 0 0\nendloop\n"), "bad.stl:6: facet 0 has 2 vertices; STL facets have 3");
  EXPECT_EQ(stl_error(facet_start + "vertex 1 0 0\nvertex 0 1 0\nendloop\n"),
            "bad.stl:8: file ends inside facet 0 (expected 'endfacet')");
  EXPECT_EQ(stl_error(facet_start + "vertex 1 0"), "bad.stl:5: file ends inside facet 0 (expected 'vertex z')");
  EXPECT_EQ(stl_error(facet_start + "vertex 1 0 zero\n"), "bad.stl:5: expected a number (vertex z), found 'zero'");
  EXPECT_EQ(stl_error(facet_start + "vertex 1 0 1e39\n"), "bad.stl:5: vertex z '1e39' is out of range for a float");
  EXPECT_EQ(stl_error(facet_start + "vertex 1 nan 0\n"), "bad.stl:5: vertex 1 of facet 0 is not finite (1, nan, 0)");
  EXPECT_EQ(stl_error("solid x\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet\n"
                      "endsolid x\ngarbage\n"),
            "bad.stl:4: unexpected data after 'endsolid': 'garbage'");
}

}  // namespace
}  // namespace nk

// Every documented error of the OBJ and OFF readers, with its exact message and line, and the
// malformed files of ../shared/data/malformed (inputs that once crashed other loaders).
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "normalkit/error.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using nk::test::error_of;

std::string obj_error(const std::string& text) {
  return error_of([&] { read_obj(text, "test.obj"); });
}
std::string off_error(const std::string& text) {
  return error_of([&] { read_off(text, "test.off"); });
}

const std::string triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";  // lines 1-3

// ---- OBJ

TEST(ObjErrors, Numbers) {
  EXPECT_EQ(obj_error(triangle + "v 1 x 3\n"), "test.obj:4: 'x' is not a number");
  EXPECT_EQ(obj_error(triangle + "v 1 2 3.0.0\n"), "test.obj:4: '3.0.0' is not a number");
  EXPECT_EQ(obj_error(triangle + "v 1 2 1e\n"), "test.obj:4: '1e' is not a number");
  EXPECT_EQ(obj_error(triangle + "v nan 0 0\n"), "test.obj:4: 'nan' is not a finite number");
  EXPECT_EQ(obj_error(triangle + "v 0 -inf 0\n"), "test.obj:4: '-inf' is not a finite number");
  EXPECT_EQ(obj_error(triangle + "v 0 0 1e39\n"), "test.obj:4: '1e39' is not a finite number");
  EXPECT_EQ(obj_error(triangle + "vn 0 0 NaN\n"), "test.obj:4: 'NaN' is not a finite number");
  EXPECT_EQ(obj_error(triangle + "vt 0.5 abc\n"), "test.obj:4: 'abc' is not a number");
}

TEST(ObjErrors, CoordinateCounts) {
  const std::string v_message = "v needs x y z, optionally followed by w or by a colour r g b; found ";
  EXPECT_EQ(obj_error("v 1 2\n"), "test.obj:1: " + v_message + "2 numbers");
  EXPECT_EQ(obj_error("v 1 2 3 4 5\n"), "test.obj:1: " + v_message + "5 numbers");
  EXPECT_EQ(obj_error("v 1 2 3 4 5 6 7 8\n"), "test.obj:1: " + v_message + "8 numbers");
  EXPECT_EQ(obj_error("v\n"), "test.obj:1: " + v_message + "0 numbers");
  EXPECT_EQ(obj_error(triangle + "vt\n"), "test.obj:4: vt needs u [v [w]] (1 to 3 numbers); found 0");
  EXPECT_EQ(obj_error(triangle + "vt 1 2 3 4\n"), "test.obj:4: vt needs u [v [w]] (1 to 3 numbers); found 4");
  EXPECT_EQ(obj_error(triangle + "vn 1 2\n"), "test.obj:4: vn needs x y z; found 2 numbers");
  EXPECT_EQ(obj_error(triangle + "vn 1 2 3 4\n"), "test.obj:4: vn needs x y z; found 4 numbers");
}

TEST(ObjErrors, FacesNeedThreeCorners) {
  EXPECT_EQ(obj_error(triangle + "f 1 2 3\nf 1 2\n"), "test.obj:5: face 1 has 2 corners; a face needs at least 3");
  EXPECT_EQ(obj_error(triangle + "f\n"), "test.obj:4: face 0 has 0 corners; a face needs at least 3");
  EXPECT_EQ(obj_error(triangle + "f # 1 2 3\n"), "test.obj:4: face 0 has 0 corners; a face needs at least 3");
}

TEST(ObjErrors, IndexZeroAndOutOfRange) {
  EXPECT_EQ(
      obj_error(triangle + "f 1 2 3\nf 1 0 2\n"),
      "test.obj:5: face 1, corner 1: vertex index 0 is invalid: OBJ indices start at 1 (negative ones count back)");
  EXPECT_EQ(obj_error(triangle + "f 1 2 4\n"),
            "test.obj:4: face 0, corner 2: vertex index 4 is out of range: 3 vertices are defined before this line");
  EXPECT_EQ(obj_error(triangle + "f -1 -2 -4\n"),
            "test.obj:4: face 0, corner 2: vertex index -4 is out of range: 3 vertices are defined before this line");
  EXPECT_EQ(obj_error(triangle + "f 1 2 99999999999999999999\n"),
            "test.obj:4: face 0, corner 2: vertex index 99999999999999999999 is out of range: 3 vertices are defined "
            "before this line");
  // Forward references are out of range too: vertex data must come before the faces using it.
  EXPECT_EQ(obj_error("v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n"),
            "test.obj:2: face 0, corner 1: vertex index 2 is out of range: 1 vertex is defined before this line");
  EXPECT_EQ(obj_error(triangle + "vt 0 0\nf 1/1 2/2 3/1\n"),
            "test.obj:5: face 0, corner 1: texture coordinate index 2 is out of range: 1 texture coordinate is defined "
            "before this line");
  EXPECT_EQ(
      obj_error(triangle + "vt 0 0\nf 1/1 2/0 3/1\n"),
      "test.obj:5: face 0, corner 1: texture coordinate index 0 is invalid: OBJ indices start at 1 (negative ones "
      "count back)");
  EXPECT_EQ(obj_error(triangle + "vn 0 0 1\nf 1//1 2//1 3//9\n"),
            "test.obj:5: face 0, corner 2: normal index 9 is out of range: 1 normal is defined before this line");
  EXPECT_EQ(obj_error(triangle + "f 1//1 2//1 3//1\n"),
            "test.obj:4: face 0, corner 0: normal index 1 is out of range: 0 normals are defined before this line");
  EXPECT_EQ(obj_error("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\n\r\nf 1 2 7\r\n"),
            "test.obj:5: face 0, corner 2: vertex index 7 is out of range: 3 vertices are defined before this line");
}

TEST(ObjErrors, FaceCornerSyntax) {
  const std::string expected = "' is not a face corner (expected v, v/t, v//n or v/t/n)";
  EXPECT_EQ(obj_error(triangle + "f 1 2 3x\n"), "test.obj:4: '3x" + expected);
  EXPECT_EQ(obj_error(triangle + "f 1/ 2 3\n"), "test.obj:4: '1/" + expected);
  EXPECT_EQ(obj_error(triangle + "f 1//2/ 2 3\n"), "test.obj:4: '1//2/" + expected);
  EXPECT_EQ(obj_error(triangle + "f 1/2/3/4 2 3\n"), "test.obj:4: '1/2/3/4" + expected);
  EXPECT_EQ(obj_error(triangle + "f a b c\n"), "test.obj:4: 'a" + expected);
  EXPECT_EQ(obj_error(triangle + "f 1 2 --3\n"), "test.obj:4: '--3" + expected);
  // Every corner of a face must name the same data.
  EXPECT_EQ(obj_error(triangle + "vt 0 0\nf 1/1 2 3\n"),
            "test.obj:5: face 0 mixes corner forms: corner 0 is '1/1' but corner 1 is '2'");
  EXPECT_EQ(obj_error(triangle + "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3//1\n"),
            "test.obj:6: face 0 mixes corner forms: corner 0 is '1/1/1' but corner 2 is '3//1'");
}

TEST(ObjErrors, OrganisationStatements) {
  EXPECT_EQ(obj_error(triangle + "s x\n"), "test.obj:4: s needs a smoothing group number, 'off' or 'on'; found 'x'");
  EXPECT_EQ(obj_error(triangle + "s\n"), "test.obj:4: s needs a smoothing group number, 'off' or 'on'; found ''");
  EXPECT_EQ(obj_error(triangle + "s -1\n"), "test.obj:4: s needs a smoothing group number, 'off' or 'on'; found '-1'");
  EXPECT_EQ(obj_error(triangle + "s 99999999999\n"),
            "test.obj:4: s needs a smoothing group number, 'off' or 'on'; found '99999999999'");
  EXPECT_EQ(obj_error(triangle + "s 1 2\n"), "test.obj:4: s takes one smoothing group");
  EXPECT_EQ(obj_error("mtllib\n" + triangle), "test.obj:1: mtllib needs a file name");
}

TEST(ObjErrors, KeptStatementsAreChecked) {
  EXPECT_EQ(obj_error(triangle + "l 1 5\n"),
            "test.obj:4: line element 0, corner 1: vertex index 5 is out of range: 3 vertices are defined before this "
            "line");
  EXPECT_EQ(obj_error(triangle + "p 1\np -4\n"),
            "test.obj:5: point element 1, corner 0: vertex index -4 is out of range: 3 vertices are defined before "
            "this line");
  EXPECT_EQ(obj_error(triangle + "l 1/1 2/1\n"),
            "test.obj:4: line element 0, corner 0: texture coordinate index 1 is out of range: 0 texture coordinates "
            "are defined before this line");
  EXPECT_EQ(obj_error(triangle + "l 1 x\n"), "test.obj:4: 'x' is not a vertex reference of l");
  EXPECT_EQ(obj_error(triangle + "p 1/1\n"), "test.obj:4: '1/1' is not a vertex reference of p");
  EXPECT_EQ(obj_error(triangle + "l\n"), "test.obj:4: l needs at least one vertex");
  EXPECT_EQ(obj_error(triangle + "\x01\x02\xff junk\n"),
            "test.obj:4: '?"
            "?"
            "?' is not an OBJ statement");
  EXPECT_EQ(obj_error(triangle + "v-1 0 0\n"), "test.obj:4: 'v-1' is not an OBJ statement");
}

TEST(ObjErrors, EmptyFilesAndFilesWithoutVertices) {
  EXPECT_EQ(obj_error(""), "test.obj:1: the file is empty");
  EXPECT_EQ(obj_error(" \n\t\r\n"), "test.obj:1: the file is empty");
  EXPECT_EQ(obj_error("# only a comment\nmtllib a.mtl\n\n"),
            "test.obj:3: the file holds no vertices (no 'v' statement)");
  EXPECT_EQ(obj_error("vn 0 0 1\n"), "test.obj:1: the file holds no vertices (no 'v' statement)");
}

TEST(ObjErrors, ErrorsNameTheFirstLineOfAContinuedStatement) {
  EXPECT_EQ(obj_error(triangle + "f 1 \\\n 2 \\\n 9\n"),
            "test.obj:4: face 0, corner 2: vertex index 9 is out of range: 3 vertices are defined before this line");
  EXPECT_EQ(
      obj_error(triangle + "f 1 \\\n 2 \\\n 3\nf 1 2 0\n"),
      "test.obj:7: face 1, corner 2: vertex index 0 is invalid: OBJ indices start at 1 (negative ones count back)");
}

TEST(ObjMalformedFiles, OutOfRangeIndexNamesItsLine) {
  NK_REQUIRE_DATA("malformed/malformed.obj");
  const std::string path = test::shared_data("malformed/malformed.obj").string();
  EXPECT_EQ(error_of([&] { read_mesh(path); }),
            path + ":23: face 0, corner 1: vertex index 12 is out of range: 8 vertices are defined before this line");
}

TEST(ObjMalformedFiles, FaceWithoutCorners) {
  NK_REQUIRE_DATA("malformed/malformed2.obj");
  const std::string path = test::shared_data("malformed/malformed2.obj").string();
  EXPECT_EQ(error_of([&] { read_mesh(path); }), path + ":23: face 0 has 0 corners; a face needs at least 3");
}

TEST(ObjMalformedFiles, EmptyFile) {
  NK_REQUIRE_DATA("malformed/empty.obj");
  const std::string path = test::shared_data("malformed/empty.obj").string();
  EXPECT_EQ(error_of([&] { read_mesh(path); }), path + ":1: the file is empty");
}

// ---- OFF

// Numbers padded so the header's counts pass the file-size bound and the error under test shows.
const std::string off_vertices = "0.0000 0.0000 0.0000\n1.0000 0.0000 0.0000\n0.0000 1.0000 0.0000\n";  // lines 3-5

TEST(OffErrors, Header) {
  EXPECT_EQ(off_error(""), "test.off:1: the file is empty; an OFF file starts with the keyword OFF");
  EXPECT_EQ(off_error("# nothing\n\n"), "test.off:2: the file has no OFF header, only comments and blank lines");
  EXPECT_EQ(off_error("ply\nformat ascii 1.0\n"),
            "test.off:1: not an OFF file: expected the keyword [ST][C][N][n]OFF, found 'ply'");
  EXPECT_EQ(off_error("XOFF\n3 1 0\n"), "test.off:1: not an OFF file: unknown prefix in the keyword 'XOFF'");
  EXPECT_EQ(off_error("OFFX\n3 1 0\n"), "test.off:1: the vertex count 'X' is not a non-negative integer");
  EXPECT_EQ(off_error("4OFF\n3 1 0\n"), "test.off:1: 4OFF (four-dimensional vertices) is not supported");
  EXPECT_EQ(off_error("nOFF\n2\n3 1 0\n"),
            "test.off:2: nOFF with dimension 2 is not supported; normalkit reads 3D vertices");
  EXPECT_EQ(off_error("OFF\n"), "test.off:1: the file ends before the vertex count");
  EXPECT_EQ(off_error("OFF\n3\n"), "test.off:2: the file ends before the face count");
  EXPECT_EQ(off_error("OFF\n-3 1 0\n"), "test.off:2: the vertex count '-3' is not a non-negative integer");
  EXPECT_EQ(off_error("OFF\n3 1.5 0\n"), "test.off:2: the face count '1.5' is not a non-negative integer");
  EXPECT_EQ(off_error("OFF\n3 1 x\n"), "test.off:2: the edge count 'x' is not a non-negative integer");
  EXPECT_EQ(off_error("OFF\n3 1 0 9\n"), "test.off:2: unexpected '9' after the element counts");
}

TEST(OffErrors, CountsBeyondWhatTheFileCanHold) {
  EXPECT_EQ(off_error("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
            "test.off:2: the header declares 3 vertices and 2 faces, but the 26 bytes after it cannot hold them");
  EXPECT_EQ(off_error("OFF\n99999999999999999999999 1 0\n"),
            "test.off:2: the vertex count '99999999999999999999999' is not a non-negative integer");
  EXPECT_EQ(off_error("OFF\n18446744073709551615 18446744073709551615 0\n0 0 0\n"),
            "test.off:2: the header declares 18446744073709551615 vertices and 18446744073709551615 faces, but the 6 "
            "bytes after it cannot hold them");
}

TEST(OffErrors, TruncatedFiles) {
  EXPECT_EQ(off_error("OFF\n3 1 0\n0.000000 0.000000 0.000000\n1.000000 0 0\n"),
            "test.off:4: the file ends after 2 of the 3 vertices declared on line 2");
  EXPECT_EQ(off_error("OFF\n3 2 0\n" + off_vertices + "3 0 1 2\n"),
            "test.off:6: the file ends after 1 of the 2 faces declared on line 2");
}

TEST(OffErrors, VertexLines) {
  EXPECT_EQ(off_error("OFF\n3 1 0\n0.0000 0.0000\n1 0 0\n0 1 0\n3 0 1 2\n"),
            "test.off:3: vertex 0 has 2 numbers; expected x y z");
  EXPECT_EQ(off_error("OFF\n3 1 0\n0 0 0\n1 0 0 0\n0 1 0\n3 0 1 2\n"),
            "test.off:4: vertex 1 has 4 numbers; expected x y z");
  EXPECT_EQ(off_error("COFF\n3 1 0\n0 0 0 1 1\n1 0 0 1 1 1\n0 1 0 1 1 1\n3 0 1 2\n"),
            "test.off:3: vertex 0 has 5 numbers; expected x y z r g b [a]");
  EXPECT_EQ(off_error("COFF\n3 1 0\n0 0 0 1 1 1 1 1\n1 0 0 1 1 1\n0 1 0 1 1 1\n3 0 1 2\n"),
            "test.off:3: vertex 0 has 8 numbers; expected x y z r g b [a]");
  EXPECT_EQ(off_error("NOFF\n3 1 0\n0 0 0 0 0\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n"),
            "test.off:3: vertex 0 has 5 numbers; expected x y z nx ny nz");
  EXPECT_EQ(off_error("STCNOFF\n3 1 0\n0 0 0 0 0 1 1 1 1 0\n1 0 0 0 0 1 1 1 1 0 0\n0 1 0 0 0 1 1 1 1 0 0\n3 0 1 2\n"),
            "test.off:3: vertex 0 has 10 numbers; expected x y z nx ny nz r g b [a] s t");
  EXPECT_EQ(off_error("OFF\n3 1 0\n0.0000 0.0000 abc\n1 0 0\n0 1 0\n3 0 1 2\n"), "test.off:3: 'abc' is not a number");
  EXPECT_EQ(off_error("OFF\n3 1 0\n0.0000 0.0000 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
            "test.off:4: 'nan' is not a finite number");
  EXPECT_EQ(off_error("OFF\n3 1 0\n0.0000 0.0000 0\n1 0 0\n0 1 1e39\n3 0 1 2\n"),
            "test.off:5: '1e39' is not a finite number");
  EXPECT_EQ(off_error("COFF\n3 1 0\n0 0 0 1 inf 1\n1 0 0 1 1 1\n0 1 0 1 1 1\n3 0 1 2\n"),
            "test.off:3: 'inf' is not a finite number");
}

TEST(OffErrors, FaceLines) {
  const std::string header = "OFF\n3 1 0\n" + off_vertices;  // the face is on line 6
  EXPECT_EQ(off_error(header + "2 0 1\n"), "test.off:6: face 0 has 2 corners; a face needs at least 3");
  EXPECT_EQ(off_error(header + "3 0 1 3\n"),
            "test.off:6: face 0, corner 2: vertex index 3 is out of range: there are 3 vertices");
  EXPECT_EQ(off_error(header + "3 0 -1 2\n"), "test.off:6: face 0, corner 1: '-1' is not a vertex index");
  EXPECT_EQ(off_error(header + "3 0 1.0 2\n"), "test.off:6: face 0, corner 1: '1.0' is not a vertex index");
  EXPECT_EQ(off_error(header + "4 0 1 2\n"),
            "test.off:6: face 0 declares 4 corners but lists 3 numbers after the count");
  EXPECT_EQ(off_error(header + "99999999999 0 1 2\n"),
            "test.off:6: face 0 declares 99999999999 corners but lists 3 numbers after the count");
  EXPECT_EQ(off_error(header + "x 0 1 2\n"), "test.off:6: face 0: the corner count 'x' is not a non-negative integer");
  EXPECT_EQ(
      off_error(header + "3 0 1 2 1 1\n"),
      "test.off:6: face 0 has 2 numbers after its corners; a face colour is 1 (colormap index), 3 or 4 (r g b [a])");
  EXPECT_EQ(
      off_error(header + "3 0 1 2 1 1 1 1 1\n"),
      "test.off:6: face 0 has 5 numbers after its corners; a face colour is 1 (colormap index), 3 or 4 (r g b [a])");
  EXPECT_EQ(off_error(header + "3 0 1 2 -5\n"),
            "test.off:6: face 0: the colormap index '-5' is not a non-negative integer");
  EXPECT_EQ(off_error(header + "3 0 1 2 1 nan 0\n"), "test.off:6: 'nan' is not a finite number");
  EXPECT_EQ(off_error(header + "3 0 1 2\n0 0 0\n"),
            "test.off:7: unexpected data: the header declares 3 vertices and 1 faces");
}

TEST(OffMalformedFiles, HeaderDeclaringFarMoreThanTheFileHolds) {
  NK_REQUIRE_DATA("malformed/OutOfMemory.off");
  const std::string path = test::shared_data("malformed/OutOfMemory.off").string();
  EXPECT_EQ(
      error_of([&] { read_mesh(path); }),
      path + ":2: the header declares 353535235358 vertices and 6 faces, but the 288 bytes after it cannot hold them");
}

TEST(OffMalformedFiles, EmptyFile) {
  NK_REQUIRE_DATA("malformed/empty.off");
  const std::string path = test::shared_data("malformed/empty.off").string();
  EXPECT_EQ(error_of([&] { read_mesh(path); }),
            path + ":1: the file is empty; an OFF file starts with the keyword OFF");
}

}  // namespace
}  // namespace nk

// `normalkit normals` end to end for --weld's merge of identical vertices (OBJ and PLY soups),
// the flags of the library's remaining sharp features (--flat-faces, --smooth-non-manifold,
// face-influence with --face-strength) with each error path, --stats' input count, and main's
// messages for an unknown command and a bad --threads.
#include <array>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_run.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace {

using nk::test::CliRun;
using nk::test::cube_quads;
using nk::test::cube_vertices;
using nk::test::read_text;
using nk::test::run_cli;
using nk::test::write_text;
using ::testing::HasSubstr;

const std::array<nk::Vec3, 8> cube_corners = {
    {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};
// Two triangles (a b c), (a c d) per side, counter-clockwise from outside.
const std::array<std::uint32_t, 36> cube_triangles = {0, 3, 2, 0, 2, 1, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                                      1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};

// The cube as a triangle soup: 36 `v` lines, face k uses vertices 3k+1..3k+3.
nk::Mesh soup_cube() {
  nk::Mesh mesh;
  for (std::size_t c = 0; c < cube_triangles.size(); ++c) {
    mesh.positions.push_back(cube_corners[cube_triangles[c]]);
    mesh.indices.push_back(std::uint32_t(c));
  }
  return mesh;
}

std::string soup_cube_obj() {
  std::string text;
  for (const nk::Vec3& p : soup_cube().positions)
    text += "v " + std::to_string(int(p.x)) + " " + std::to_string(int(p.y)) + " " + std::to_string(int(p.z)) + "\n";
  for (int f = 0; f < 12; ++f)
    text += "f " + std::to_string(3 * f + 1) + " " + std::to_string(3 * f + 2) + " " + std::to_string(3 * f + 3) + "\n";
  return text;
}

class WeldFlagsCli : public nk::test::CliFilesTest {
 protected:
  WeldFlagsCli() : CliFilesTest("weld-flags-cli") {}
  std::size_t vertices_of(const std::string& name) const { return nk::read_mesh(path(name)).vertex_count(); }
};

// The normal of corner c of `mesh`, per vertex or per corner.
nk::Vec3 corner_normal(const nk::Mesh& mesh, std::size_t c) {
  return mesh.normal_indices.empty() ? mesh.normals[mesh.indices[c]] : mesh.normals[mesh.normal_indices[c]];
}

TEST_F(WeldFlagsCli, WeldMergesAnObjSoupCubeTo8VerticesSmoothAnd24WithCreases) {
  write_text(path("soup.obj"), soup_cube_obj() + "l 4 36\n");
  const CliRun smooth = normals("soup.obj", "smooth.obj", "--weld --stats");
  ASSERT_EQ(smooth.exit_code, 0) << smooth.out;
  EXPECT_THAT(smooth.out, HasSubstr("8 vertices, 12 faces"));
  EXPECT_THAT(smooth.out, HasSubstr("input vertices      36\n"));
  EXPECT_THAT(smooth.out, HasSubstr("vertices            8\n"));
  EXPECT_THAT(smooth.out, HasSubstr("merged vertices     28\n"));
  EXPECT_EQ(vertices_of("smooth.obj"), 8u);
  // Soup vertex 4 is the cube's corner 0 again (new vertex 1), soup vertex 36 its corner 7 (8).
  EXPECT_THAT(read_text(path("smooth.obj")), HasSubstr("\nl 1 8\n"));

  const CliRun sharp = normals("soup.obj", "sharp.obj", "--weld --crease 30 --stats");
  ASSERT_EQ(sharp.exit_code, 0) << sharp.out;
  EXPECT_THAT(sharp.out, HasSubstr("24 vertices, 12 faces"));
  EXPECT_THAT(sharp.out, HasSubstr("input vertices      36\n"));
  EXPECT_THAT(sharp.out, HasSubstr("unsplit vertices    36\n"));
  EXPECT_THAT(sharp.out, HasSubstr("added by split      0\n"));
  EXPECT_THAT(sharp.out, HasSubstr("merged vertices     12\n"));
  const nk::Mesh out = nk::read_mesh(path("sharp.obj"));
  ASSERT_EQ(out.vertex_count(), 24u);
  const nk::Mesh soup = soup_cube();
  const std::array<nk::Vec3, 6> side_normal = {{{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}}};
  ASSERT_EQ(out.indices.size(), 36u);
  for (std::size_t c = 0; c < 36; ++c) {  // faces and corners in their order, each with its side's normal
    EXPECT_EQ(out.positions[out.indices[c]], soup.positions[c]) << c;
    EXPECT_EQ(corner_normal(out, c), side_normal[c / 6]) << c;
  }
  EXPECT_THAT(read_text(path("sharp.obj")), HasSubstr("\nl 1 24\n"));

  // Without --weld nothing is merged: every soup triangle is its own piece.
  const CliRun unwelded = normals("soup.obj", "unwelded.obj", "--crease 30");
  ASSERT_EQ(unwelded.exit_code, 0) << unwelded.out;
  EXPECT_EQ(vertices_of("unwelded.obj"), 36u);
}

TEST_F(WeldFlagsCli, WeldMergesAPlySoupCube) {
  nk::write_mesh(path("soup.ply"), soup_cube());
  ASSERT_EQ(vertices_of("soup.ply"), 36u);
  ASSERT_EQ(normals("soup.ply", "smooth.ply", "--weld").exit_code, 0);
  EXPECT_EQ(vertices_of("smooth.ply"), 8u);
  ASSERT_EQ(normals("soup.ply", "sharp.ply", "--weld --crease 30").exit_code, 0);
  EXPECT_EQ(vertices_of("sharp.ply"), 24u);
  ASSERT_EQ(normals("soup.ply", "plain.ply", "").exit_code, 0);
  EXPECT_EQ(vertices_of("plain.ply"), 36u);
}

TEST_F(WeldFlagsCli, SplitMovesObjLinesToTheFirstCopyOfTheirVertices) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads + "l 7 8\n");
  ASSERT_EQ(normals("cube.obj", "out.obj", "--crease 30").exit_code, 0);
  // Each corner has three copies: vertex 6 (0-based) becomes 18..20, vertex 7 21..23.
  EXPECT_THAT(read_text(path("out.obj")), HasSubstr("\nl 19 22\n"));
}

TEST_F(WeldFlagsCli, FlatFacesSplitOnlyTheirCorners) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  write_text(path("flat.txt"), "# the bottom\n0\n\n0  # twice is once\n");
  const CliRun run = normals("cube.obj", "out.obj", "--flat-faces " + path("flat.txt") + " --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("12 vertices, 6 faces, angle-weighted corner normals"));
  EXPECT_THAT(run.out, HasSubstr("flat faces 4,"));
  const nk::Mesh out = nk::read_mesh(path("out.obj"));
  ASSERT_EQ(out.vertex_count(), 12u);
  for (std::size_t c = 0; c < 4; ++c) EXPECT_EQ(corner_normal(out, c), (nk::Vec3{0, 0, -1})) << c;
}

TEST_F(WeldFlagsCli, FlatFacesErrorsNameFileAndLine) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  write_text(path("bad.txt"), "1\n2 3\n");
  CliRun run = normals("cube.obj", "out.obj", "--flat-faces " + path("bad.txt"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr(path("bad.txt") + ":2: expected one face index (0-based), found '2 3'"));
  write_text(path("range.txt"), "5\n6\n");
  run = normals("cube.obj", "out.obj", "--flat-faces " + path("range.txt"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr(path("range.txt") + ":2: face 6 is out of range: the mesh has 6 faces"));
  run = normals("cube.obj", "out.obj", "--flat-faces " + path("missing.txt"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr(path("missing.txt") + ": cannot open the flat face list"));
}

TEST_F(WeldFlagsCli, SmoothNonManifoldKeepsAFinOfThreeTrianglesSmooth) {
  // Three triangles on the edge 1-2: by default it separates all three.
  write_text(path("fin.obj"), "v 0 0 0\nv 1 0 0\nv 0.5 1 0\nv 0.5 -1 -1\nv 0.5 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n");
  CliRun run = normals("fin.obj", "sharp.obj", "--crease 180 --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("non-manifold 1)"));
  EXPECT_EQ(vertices_of("sharp.obj"), 9u);
  run = normals("fin.obj", "smooth.obj", "--smooth-non-manifold --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("5 vertices, 3 faces, angle-weighted corner normals"));
  EXPECT_THAT(run.out, HasSubstr("non-manifold 1 kept smooth)"));
  EXPECT_EQ(vertices_of("smooth.obj"), 5u);
}

// A hinge: face 0 in the plane z = 0 (normal +z), face 1 hanging down from edge 0-1 (normal -y).
const char* hinge = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 -1\nf 1 2 3\nf 2 1 4\n";

TEST_F(WeldFlagsCli, FaceInfluenceTakesOnlyTheStrongestFacesAtAVertex) {
  write_text(path("hinge.obj"), hinge);
  write_text(path("strong1.txt"), "1 strong  # face 0 stays medium\n");
  CliRun run = normals("hinge.obj", "a.ply", "--weighted-normal face-influence --face-strength " + path("strong1.txt"));
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("weighted normals (face-area, weight 50, threshold 0.01, face influence)"));
  nk::Mesh out = nk::read_mesh(path("a.ply"));
  ASSERT_EQ(out.normals.size(), 4u);
  EXPECT_EQ(out.normals[0], (nk::Vec3{0, -1, 0}));
  EXPECT_EQ(out.normals[1], (nk::Vec3{0, -1, 0}));
  EXPECT_EQ(out.normals[2], (nk::Vec3{0, 0, 1}));
  write_text(path("weak1.txt"), "0 medium\n1 weak\n");
  run = normals("hinge.obj", "b.ply", "--weighted-normal face-influence --face-strength " + path("weak1.txt"));
  ASSERT_EQ(run.exit_code, 0) << run.out;
  out = nk::read_mesh(path("b.ply"));
  EXPECT_EQ(out.normals[0], (nk::Vec3{0, 0, 1}));
  EXPECT_EQ(out.normals[3], (nk::Vec3{0, -1, 0}));
  // Without face influence the two equal faces blend.
  run = normals("hinge.obj", "c.ply", "--weighted-normal mode=face-area");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  out = nk::read_mesh(path("c.ply"));
  EXPECT_NEAR(out.normals[0].y, -0.70710678f, 1e-6f);
  EXPECT_NEAR(out.normals[0].z, 0.70710678f, 1e-6f);
}

TEST_F(WeldFlagsCli, FaceInfluenceAndFaceStrengthErrors) {
  write_text(path("hinge.obj"), hinge);
  write_text(path("s.txt"), "0 strong\n");
  CliRun run = normals("hinge.obj", "out.ply", "--weighted-normal face-influence");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.out, HasSubstr("face-influence needs --face-strength FILE"));
  run = normals("hinge.obj", "out.ply", "--face-strength " + path("s.txt"));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.out, HasSubstr("--face-strength: needs --weighted-normal with face-influence"));
  run = normals("hinge.obj", "out.ply", "--weighted-normal keep-sharp --face-strength " + path("s.txt"));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.out, HasSubstr("needs --weighted-normal with face-influence"));

  const std::string influence = "--weighted-normal face-influence --face-strength ";
  write_text(path("word.txt"), "0 heavy\n");
  run = normals("hinge.obj", "out.ply", influence + path("word.txt"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr(path("word.txt") +
                                 ":1: expected a face index (0-based) and weak, medium or strong, found '0 heavy'"));
  write_text(path("twice.txt"), "1 weak\n# comment\n1 strong\n");
  run = normals("hinge.obj", "out.ply", influence + path("twice.txt"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr(path("twice.txt") + ":3: face 1 is listed twice (first on line 1)"));
  write_text(path("range.txt"), "0 weak\n2 strong\n");
  run = normals("hinge.obj", "out.ply", influence + path("range.txt"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr(path("range.txt") + ":2: face 2 is out of range: the mesh has 2 faces"));
}

TEST(MainCli, AnUnknownCommandIsNamedAndExits1) {
  const CliRun run = run_cli("frob in.obj");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.out, "error: unknown command 'frob' (the commands are normals, info; see normalkit --help)\n");
}

TEST(MainCli, ThreadsMustBeAPositiveInteger) {
  for (const char* value : {"0", "-2", "two", "1.5"}) {
    const CliRun run = run_cli(std::string("normals in.obj -o out.obj --threads ") + value);
    EXPECT_EQ(run.exit_code, 1) << value;
    EXPECT_THAT(run.out, HasSubstr("--threads: must be a positive integer, not '" + std::string(value) + "'")) << value;
  }
}

}  // namespace

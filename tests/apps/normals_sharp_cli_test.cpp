// `normalkit normals` with sharp features and repairs, end to end: --crease, --smoothing-groups,
// --sharp-edges, --weighted-normal write split vertices; --orient repairs winding; --weld with
// --weld-tolerance welds first; and each bad input or bad flag gives its exit code and message.
#include <array>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_run.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/io.hpp"
#include "normalkit/split.hpp"
#include "test_support.hpp"

namespace {

using ::testing::HasSubstr;

using nk::test::CliRun;
using nk::test::cube_quads;
using nk::test::cube_vertices;
using nk::test::run_cli;
using nk::test::write_text;

// The triangles of the cube quads of cli_run.hpp, as OBJ text.
const char* cube_triangles =
    "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";

class SharpCli : public nk::test::CliFilesTest {
 protected:
  SharpCli() : CliFilesTest("sharp-cli") {}
};

TEST_F(SharpCli, CreaseSplitsTheCubeInto24VerticesWithFaceNormals) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  const CliRun run = normals("cube.obj", "out.obj", "--crease 30 --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("24 vertices, 6 faces, angle-weighted corner normals"));
  EXPECT_THAT(run.out, HasSubstr("unsplit vertices    8\n"));
  EXPECT_THAT(run.out, HasSubstr("added by split      16\n"));
  EXPECT_THAT(run.out, HasSubstr("sharp edges         12 (crease 12,"));
  const nk::Mesh input = nk::read_mesh(path("cube.obj"));
  const nk::Mesh out = nk::read_mesh(path("out.obj"));
  ASSERT_EQ(out.vertex_count(), 24u);
  ASSERT_EQ(out.face_count(), 6u);
  ASSERT_EQ(out.indices.size(), input.indices.size());
  // Every corner: same position as the input corner (faces and corner order kept), and the
  // normal of its face.
  const std::array<nk::Vec3, 6> face_normal = {{{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}}};
  for (std::size_t c = 0; c < input.indices.size(); ++c) {
    EXPECT_EQ(out.positions[out.indices[c]], input.positions[input.indices[c]]) << c;
    const nk::Vec3 n = out.normal_indices.empty() ? out.normals[out.indices[c]] : out.normals[out.normal_indices[c]];
    EXPECT_EQ(n, face_normal[c / 4]) << c;
  }
  // At 90 degrees (and above) the cube stays smooth: no split.
  const CliRun smooth = normals("cube.obj", "smooth.obj", "--crease 90");
  ASSERT_EQ(smooth.exit_code, 0) << smooth.out;
  EXPECT_EQ(nk::read_mesh(path("smooth.obj")).vertex_count(), 8u);
}

TEST_F(SharpCli, StlSoupGivesTheSameNormalsAsTheIndexedMesh) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_triangles);
  const nk::Mesh indexed = nk::read_mesh(path("cube.obj"));
  nk::write_mesh(path("cube.stl"), indexed);  // a soup: three vertices per triangle, welded on read
  for (const char* input : {"cube.obj", "cube.stl"}) {
    const CliRun run = normals(input, std::string(input) + ".ply", "--crease 30");
    ASSERT_EQ(run.exit_code, 0) << run.out;
  }
  const nk::Mesh from_obj = nk::read_mesh(path("cube.obj.ply"));
  const nk::Mesh from_stl = nk::read_mesh(path("cube.stl.ply"));
  ASSERT_EQ(from_obj.vertex_count(), 24u);
  ASSERT_EQ(from_stl.vertex_count(), 24u);
  ASSERT_EQ(from_obj.indices.size(), from_stl.indices.size());
  for (std::size_t c = 0; c < from_obj.indices.size(); ++c) {
    EXPECT_EQ(from_stl.positions[from_stl.indices[c]], from_obj.positions[from_obj.indices[c]]) << c;
    EXPECT_EQ(from_stl.normals[from_stl.indices[c]], from_obj.normals[from_obj.indices[c]]) << c;
  }
  // And the library gives the same numbers.
  nk::CornerOptions options;
  options.sharp.crease_angle_degrees = 30.0f;
  const std::vector<nk::Vec3> expected = nk::corner_normals(indexed.view(), options);
  for (std::size_t c = 0; c < expected.size(); ++c) EXPECT_EQ(from_obj.normals[from_obj.indices[c]], expected[c]) << c;
}

TEST_F(SharpCli, SmoothingGroupsDecideWhichFacesShareNormals) {
  write_text(path("one.obj"), std::string(cube_vertices) + "s 1\n" + cube_quads);
  std::string separate = cube_vertices;
  for (int f = 0; f < 6; ++f)
    separate += "s " + std::to_string(f + 1) + "\n" + std::string(cube_quads).substr(std::size_t(f) * 10, 10);
  write_text(path("six.obj"), separate);
  ASSERT_EQ(normals("one.obj", "one.ply", "--smoothing-groups").exit_code, 0);
  ASSERT_EQ(normals("six.obj", "six.ply", "--smoothing-groups").exit_code, 0);
  EXPECT_EQ(nk::read_mesh(path("one.ply")).vertex_count(), 8u);
  EXPECT_EQ(nk::read_mesh(path("six.ply")).vertex_count(), 24u);
  // No groups in the file: a note, and nothing is sharp.
  write_text(path("none.obj"), std::string(cube_vertices) + cube_quads);
  const CliRun run = normals("none.obj", "none.ply", "--smoothing-groups");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("has no smoothing groups"));
  EXPECT_EQ(nk::read_mesh(path("none.ply")).vertex_count(), 8u);
}

TEST_F(SharpCli, ListedSharpEdgesCutOffTheTop) {
  // The four edges of the top face (vertices 4 5 6 7, 0-based): each top vertex gets one
  // normal for the top and one for the sides: 8 + 4 vertices.
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  write_text(path("edges.txt"), "# the top square\n4 5\n5 6   # comment after a pair\n\n  6 7\n7 4\n");
  // With --reorder the listed numbers still name the input's vertices: same result.
  for (const std::string extra : {"", " --reorder"}) {
    const CliRun run = normals("cube.obj", "out.ply", "--sharp-edges " + path("edges.txt") + " --stats" + extra);
    ASSERT_EQ(run.exit_code, 0) << run.out;
    EXPECT_THAT(run.out, HasSubstr("listed edges        4 (0 not in the mesh)"));
    const nk::Mesh out = nk::read_mesh(path("out.ply"));
    EXPECT_EQ(out.vertex_count(), 12u) << extra;
    std::size_t up = 0;
    for (std::size_t v = 0; v < out.vertex_count(); ++v) {
      up += out.normals[v] == nk::Vec3{0, 0, 1};
      if (out.normals[v] == nk::Vec3{0, 0, 1}) {
        EXPECT_EQ(out.positions[v].z, 1.0f) << extra;  // the top, only
      }
    }
    EXPECT_EQ(up, 4u) << extra;
  }
}

TEST_F(SharpCli, ListedSharpEdgesFollowTheirVerticesUnderReorder) {
  // The y = 0 side (vertices 0 1 5 4). --reorder renumbers 1 and 3 (first use: 0 3 2 1 ...), so
  // edges that were not followed would name {0,3} {3,5} ...: one of them is not in the mesh.
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  write_text(path("edges.txt"), "0 1\n1 5\n5 4\n4 0\n");
  const CliRun run = normals("cube.obj", "out.ply", "--sharp-edges " + path("edges.txt") + " --stats --reorder");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("listed edges        4 (0 not in the mesh)"));
  const nk::Mesh out = nk::read_mesh(path("out.ply"));
  EXPECT_EQ(out.vertex_count(), 12u);
  std::size_t side = 0;
  for (std::size_t v = 0; v < out.vertex_count(); ++v) {
    if (!(out.normals[v] == nk::Vec3{0, -1, 0})) continue;
    ++side;
    EXPECT_EQ(out.positions[v].y, 0.0f);
  }
  EXPECT_EQ(side, 4u);
}

TEST_F(SharpCli, BadSharpEdgeFilesExit2NamingFileAndLine) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  const std::pair<const char*, const char*> cases[] = {
      {"0 1\n# fine\n1 2 3\n", ":3: expected two vertex indices"},
      {"0 1\nfour five\n", ":2: expected two vertex indices"},
      {"\n\n0 -1\n", ":3: expected two vertex indices"},
      {"2 2\n", ":1: an edge needs two different vertices"},
      {"0 1\n\n 1 9 # out of range\n", ":3: vertex 9 is out of range: the mesh has 8 vertices"},
  };
  for (const auto& [text, message] : cases) {
    write_text(path("edges.txt"), text);
    const CliRun run = normals("cube.obj", "out.ply", "--sharp-edges " + path("edges.txt"));
    EXPECT_EQ(run.exit_code, 2) << text << run.out;
    EXPECT_THAT(run.out, HasSubstr("error: " + path("edges.txt") + message)) << text;
    EXPECT_FALSE(std::filesystem::exists(path("out.ply"))) << text;
  }
  const CliRun missing = normals("cube.obj", "out.ply", "--sharp-edges " + path("missing.txt"));
  EXPECT_EQ(missing.exit_code, 2) << missing.out;
  EXPECT_THAT(missing.out, HasSubstr(path("missing.txt") + ": cannot open"));
}

TEST_F(SharpCli, WeightedNormalWritesBlendersNormals) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_triangles);
  const CliRun run = normals("cube.obj", "out.ply",
                             "--weighted-normal mode=face-area,weight=50,threshold=0.01,keep-sharp --crease 30");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("weighted normals (face-area, weight 50, threshold 0.01, keep sharp)"));
  const nk::Mesh cube = nk::read_mesh(path("cube.obj"));
  nk::WeightedNormalOptions options;
  options.mode = nk::WeightedNormalMode::FaceArea;
  options.keep_sharp = true;
  options.sharp.crease_angle_degrees = 30.0f;
  const std::vector<nk::Vec3> expected = nk::weighted_normals(cube.view(), options);
  const nk::Mesh out = nk::read_mesh(path("out.ply"));
  const nk::SplitMesh split = nk::split_vertices(cube, expected);
  ASSERT_EQ(out.vertex_count(), split.mesh.vertex_count());
  EXPECT_EQ(out.indices, split.mesh.indices);
  EXPECT_EQ(out.normals, split.mesh.normals);
  // Without keep-sharp: one normal per vertex, so no split.
  ASSERT_EQ(normals("cube.obj", "smooth.ply", "--weighted-normal mode=corner-angle").exit_code, 0);
  EXPECT_EQ(nk::read_mesh(path("smooth.ply")).vertex_count(), 8u);
}

TEST_F(SharpCli, BadWeightedNormalSyntaxExits1) {
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  for (const char* spec : {"mode=round", "weight=0", "weight=101", "weight=5x", "threshold=-1", "colour=red", "mode",
                           "keep-sharp=1", "mode=face-area,,weight=2", "weight=2,weight=3"}) {
    const CliRun run = normals("cube.obj", "out.ply", std::string("--weighted-normal ") + spec);
    EXPECT_EQ(run.exit_code, 1) << spec << "\n" << run.out;
    EXPECT_THAT(run.out, HasSubstr("--weighted-normal")) << spec;
    EXPECT_FALSE(std::filesystem::exists(path("out.ply"))) << spec;
  }
  // --weighted-normal and --weighting exclude each other; --weld-tolerance needs --weld.
  EXPECT_EQ(normals("cube.obj", "out.ply", "--weighted-normal mode=face-area --weighting area").exit_code, 1);
  EXPECT_EQ(normals("cube.obj", "out.ply", "--weld-tolerance 0.01").exit_code, 1);
  EXPECT_EQ(normals("cube.obj", "out.ply", "--weld --weld-tolerance -1").exit_code, 1);
  EXPECT_EQ(normals("cube.obj", "out.ply", "--crease 181").exit_code, 1);
}

TEST_F(SharpCli, OrientFixesAFlippedFace) {
  // Face 3 (2 3 7 6) written backwards.
  std::string flipped = std::string(cube_vertices) + cube_quads;
  flipped.replace(flipped.find("f 2 3 7 6"), 9, "f 2 6 7 3");
  write_text(path("flipped.obj"), flipped);
  const CliRun run = normals("flipped.obj", "out.obj", "--orient --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("flipped faces       1\n"));
  write_text(path("cube.obj"), std::string(cube_vertices) + cube_quads);
  const nk::Mesh expected = nk::read_mesh(path("cube.obj"));
  const nk::Mesh out = nk::read_mesh(path("out.obj"));
  EXPECT_EQ(out.indices, expected.indices);  // corner 0 stays: 2 6 7 3 -> 2 3 7 6
  // The normals are those of the repaired cube.
  ASSERT_EQ(normals("cube.obj", "reference.obj", "").exit_code, 0);
  EXPECT_EQ(out.normals, nk::read_mesh(path("reference.obj")).normals);
  // Without --orient the face stays as it was.
  ASSERT_EQ(normals("flipped.obj", "kept.obj", "").exit_code, 0);
  EXPECT_NE(nk::read_mesh(path("kept.obj")).indices, expected.indices);
}

TEST_F(SharpCli, WeldToleranceMergesNearVerticesBeforeTheNormals) {
  // The cube's vertex 7 (0 1 1) stored twice, the second 1e-4 away, used by the last two faces.
  const std::string text = std::string(cube_vertices) + "v 0 1.0001 1\n" +
                           "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 9 7\nf 4 1 5 9\n";
  write_text(path("near.obj"), text);
  const CliRun run = normals("near.obj", "out.ply", "--weld --weld-tolerance 0.001 --crease 30 --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("welded vertices     1\n"));
  EXPECT_THAT(run.out, HasSubstr("unsplit vertices    8\n"));
  EXPECT_EQ(nk::read_mesh(path("out.ply")).vertex_count(), 24u);
  // Smooth normals: welded, the cube has 8 vertices; without the tolerance the two copies of
  // vertex 7 stay apart.
  ASSERT_EQ(normals("near.obj", "welded.ply", "--weld --weld-tolerance 0.001").exit_code, 0);
  EXPECT_EQ(nk::read_mesh(path("welded.ply")).vertex_count(), 8u);
  ASSERT_EQ(normals("near.obj", "apart.ply", "--weld").exit_code, 0);
  EXPECT_EQ(nk::read_mesh(path("apart.ply")).vertex_count(), 9u);
}

}  // namespace

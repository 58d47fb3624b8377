// The normalkit CLI end to end: exit codes, messages, outputs, no partial files.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_run.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/split.hpp"
#include "test_support.hpp"

namespace {

using ::testing::HasSubstr;

using nk::test::CliRun;
using nk::test::read_text;
using nk::test::run_cli;
using nk::test::write_text;

class Cli : public nk::test::CliFilesTest {
 protected:
  Cli() : CliFilesTest("cli") {}
};

TEST_F(Cli, NormalsOfAnIcosphereMatchTheLibraryForEveryWeighting) {
  const nk::Mesh sphere = nk::icosphere(3);
  nk::write_mesh(path("sphere.ply"), sphere);
  for (const char* weighting : {"uniform", "angle", "area", "max", "inv-edge", "inv-sqrt-edge", "area-angle"}) {
    const CliRun run = normals("sphere.ply", "out.ply", std::string("--weighting ") + weighting);
    ASSERT_EQ(run.exit_code, 0) << run.out;
    EXPECT_THAT(run.out, HasSubstr(std::string(weighting) + "-weighted normals"));
    const nk::Mesh result = nk::read_mesh(path("out.ply"));
    const auto expected = nk::vertex_normals(sphere.view(), {.weighting = nk::parse_weighting(weighting)});
    ASSERT_EQ(result.normals.size(), expected.size());
    for (std::size_t v = 0; v < expected.size(); ++v)
      ASSERT_EQ(result.normals[v], expected[v]) << weighting << " " << v;
  }
}

TEST_F(Cli, ReorderRenumbersVerticesByFirstUseAndKeepsEveryNormal) {
  const nk::Mesh shuffled = nk::shuffle_vertices(nk::icosphere(3), 11);
  nk::write_mesh(path("shuffled.ply"), shuffled);
  const CliRun run = normals("shuffled.ply", "out.ply", "--reorder --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("time reorder"));
  const nk::Mesh result = nk::read_mesh(path("out.ply"));
  const std::vector<std::uint32_t> order = nk::first_use_order(shuffled.view());
  const auto expected = nk::vertex_normals(shuffled.view());
  ASSERT_EQ(result.vertex_count(), shuffled.vertex_count());
  for (std::size_t n = 0; n < order.size(); ++n) {
    ASSERT_EQ(result.positions[n], shuffled.positions[order[n]]) << n;
    ASSERT_EQ(result.normals[n], expected[order[n]]) << n;
  }
  // Faces keep their order: face f still joins the same positions.
  for (std::size_t c = 0; c < shuffled.indices.size(); ++c)
    ASSERT_EQ(result.positions[result.indices[c]], shuffled.positions[shuffled.indices[c]]) << c;
}

TEST_F(Cli, ReorderKeepsObjLinesOnTheirVertices) {
  // `l 1 4` joins (0,0,0) and (5,5,5); first use renumbers both.
  nk::test::write_text(path("in.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nv 6 6 6\nf 3 2 1\nf 2 3 5\nl 1 4\n");
  const CliRun run = normals("in.obj", "out.obj", "--reorder");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nk::Mesh out = nk::read_mesh(path("out.obj"));
  ASSERT_EQ(out.obj_extra_statements, (std::vector<std::string>{"l 3 5"}));
  EXPECT_EQ(out.positions[2], (nk::Vec3{0, 0, 0}));
  EXPECT_EQ(out.positions[4], (nk::Vec3{5, 5, 5}));
}

TEST_F(Cli, OutputFormatFollowsTheExtension) {
  nk::write_mesh(path("sphere.off"), nk::icosphere(1));
  for (const char* extension : {".obj", ".ply", ".off"}) {
    const CliRun run = normals("sphere.off", std::string("out") + extension);
    ASSERT_EQ(run.exit_code, 0) << run.out;
    const nk::Mesh result = nk::read_mesh(path(std::string("out") + extension));
    EXPECT_EQ(result.vertex_count(), 42u) << extension;
    EXPECT_EQ(result.face_count(), 80u) << extension;
    EXPECT_FALSE(result.normals.empty()) << extension;
  }
}

TEST_F(Cli, StatsReportCountsDiagnosticsAndPhaseTimes) {
  // one zero-area triangle and an unused vertex
  write_text(path("degenerate.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 5 5 5\nf 1 2 3\nf 1 2 4\n");
  const CliRun run = normals("degenerate.obj", "out.obj", "--stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("vertices            5"));
  EXPECT_THAT(run.out, HasSubstr("faces               2"));
  EXPECT_THAT(run.out, HasSubstr("degenerate faces    1"));
  EXPECT_THAT(run.out, HasSubstr("isolated vertices   2"));  // vertex 4 (only in the zero-area face) and 5
  EXPECT_THAT(run.out, HasSubstr("time read"));
  EXPECT_THAT(run.out, HasSubstr("time normals"));
  EXPECT_THAT(run.out, HasSubstr("time write"));
}

TEST_F(Cli, StrictTurnsDegenerateGeometryIntoExitCode2) {
  write_text(path("degenerate.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  const CliRun run = normals("degenerate.obj", "out.obj", "--strict");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr("strict: 1 degenerate faces"));
  EXPECT_FALSE(std::filesystem::exists(path("out.obj")));
}

TEST_F(Cli, MalformedInputExits2NamingFileAndLineAndWritesNothing) {
  write_text(path("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  write_text(path("out.obj"), "previous content");
  const CliRun run = normals("bad.obj", "out.obj");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr("error: " + path("bad.obj") + ":4:"));
  EXPECT_EQ(read_text(path("out.obj")), "previous content");  // untouched
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST_F(Cli, MissingInputFileExits2) {
  const CliRun run = normals("nope.ply", "out.ply");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr("nope.ply: cannot open"));
}

TEST_F(Cli, UsageErrorsExit1) {
  EXPECT_EQ(run_cli("").exit_code, 1);
  EXPECT_EQ(run_cli("normals").exit_code, 1);
  EXPECT_EQ(run_cli("frobnicate x").exit_code, 1);
  const CliRun bad_weighting = run_cli("normals a.ply -o b.ply --weighting cotan");
  EXPECT_EQ(bad_weighting.exit_code, 1);
  EXPECT_THAT(bad_weighting.out, HasSubstr("cotan"));
  EXPECT_EQ(run_cli("normals a.ply -o b.ply --threads 0").exit_code, 1);
}

TEST_F(Cli, UnknownOutputExtensionExits2BeforeReading) {
  nk::write_mesh(path("sphere.ply"), nk::icosphere(1));
  const CliRun run = normals("sphere.ply", "out.xyz");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr("unknown mesh format '.xyz'"));
}

TEST_F(Cli, HelpForEverySubcommand) {
  for (const char* command : {"--help", "normals --help", "info --help"}) {
    const CliRun run = run_cli(command);
    EXPECT_EQ(run.exit_code, 0) << command;
    EXPECT_THAT(run.out, HasSubstr("Usage")) << command;
  }
  EXPECT_THAT(run_cli("normals --help").out, HasSubstr("--weighting"));
}

TEST_F(Cli, ThreadCountDoesNotChangeTheOutputBytes) {
  nk::write_mesh(path("sphere.ply"), nk::icosphere(6));
  ASSERT_EQ(normals("sphere.ply", "one.ply", "--threads 1").exit_code, 0);
  ASSERT_EQ(normals("sphere.ply", "two.ply", "--threads 2").exit_code, 0);
  EXPECT_EQ(read_text(path("one.ply")), read_text(path("two.ply")));
}

TEST_F(Cli, InfoReportsTopology) {
  // A unit cube as 6 quads, plus a separate triangle: 2 components, 3 boundary edges.
  write_text(path("cube.obj"),
             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
             "v 5 5 5\nv 6 5 5\nv 5 6 5\n"
             "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\nf 9 10 11\n");
  const CliRun run = run_cli("info " + path("cube.obj"));
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("vertices            11"));
  EXPECT_THAT(run.out, HasSubstr("faces               7 (1 triangles, 6 polygons)"));
  EXPECT_THAT(run.out, HasSubstr("edges               15"));
  EXPECT_THAT(run.out, HasSubstr("boundary edges      3"));
  EXPECT_THAT(run.out, HasSubstr("non-manifold edges  0"));
  EXPECT_THAT(run.out, HasSubstr("inconsistently oriented edges 0"));
  EXPECT_THAT(run.out, HasSubstr("connected components 2"));
  EXPECT_THAT(run.out, HasSubstr("bounds              (0, 0, 0) .. (6, 6, 5)"));
}

TEST_F(Cli, InfoCountsNonManifoldAndFlippedEdges) {
  // Three triangles on one edge (non-manifold), and a pair sharing an edge in the same direction.
  write_text(path("fin.obj"),
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\n"
             "v 3 0 0\nv 4 0 0\nv 3 1 0\nv 3 -1 0\n"
             "f 1 2 3\nf 1 2 4\nf 1 2 5\nf 6 7 8\nf 6 7 9\n");
  const CliRun run = run_cli("info " + path("fin.obj"));
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("non-manifold edges  1"));
  EXPECT_THAT(run.out, HasSubstr("inconsistently oriented edges 1"));
  EXPECT_THAT(run.out, HasSubstr("connected components 2"));
}

// The "peak memory  N MiB" line of --stats, as a number; -1 without one.
double stats_peak_mib(const std::string& out) {
  const std::size_t at = out.find("peak memory");
  if (at == std::string::npos) return -1;
  return std::stod(out.substr(at + std::string("peak memory").size()));
}

TEST_F(Cli, StatsReportThePeakMemoryOfTheRun) {
  // The peak holds at least the mesh with its normals: for the 1.3 M-triangle sphere 7.9 MB of
  // positions, 15.7 MB of indices and 7.9 MB of normals (30 MiB); a sphere 64 times smaller
  // needs less.
  nk::write_mesh(path("small.ply"), nk::icosphere(5));
  nk::write_mesh(path("large.ply"), nk::icosphere(8));
  const CliRun small = normals("small.ply", "small-out.ply", "--stats");
  const CliRun large = normals("large.ply", "large-out.ply", "--stats");
  ASSERT_EQ(small.exit_code, 0) << small.out;
  ASSERT_EQ(large.exit_code, 0) << large.out;
  EXPECT_THAT(large.out, ::testing::ContainsRegex("peak memory +[0-9]+\\.[0-9] MiB"));
  const double small_mib = stats_peak_mib(small.out), large_mib = stats_peak_mib(large.out);
  EXPECT_GT(small_mib, 0);
  EXPECT_GT(large_mib, 30);
  EXPECT_LT(large_mib, 1024);
  EXPECT_LT(small_mib, large_mib);
}

TEST_F(Cli, DemoInputRunsWhenFetched) {
  const std::filesystem::path bunny = std::filesystem::path(NK_SOURCE_DIR) / "build/data/bunny.off";
  if (!std::filesystem::exists(bunny)) GTEST_SKIP() << "demo input not fetched: " << bunny << " (scripts/setup.sh)";
  const CliRun run = run_cli("normals " + bunny.string() + " -o " + path("bunny.ply") + " --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nk::Mesh result = nk::read_mesh(path("bunny.ply"));
  ASSERT_EQ(result.normals.size(), result.vertex_count());
  for (const nk::Vec3& n : result.normals) EXPECT_NEAR(n.x * n.x + n.y * n.y + n.z * n.z, 1.0, 1e-5);
}

}  // namespace

namespace {

TEST_F(Cli, ObjUvSeamsAreSplitWhenWritingPerVertexFormats) {
  // Two triangles sharing an edge whose vertices carry different texcoords in each face.
  write_text(path("seam.obj"),
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
             "vt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\nvt 0.25 0.25\nvt 1 1\n"
             "f 1/1 2/2 3/3\nf 2/4 4/6 3/5\n");
  const CliRun run = normals("seam.obj", "seam.ply");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nk::Mesh result = nk::read_mesh(path("seam.ply"));
  ASSERT_EQ(result.vertex_count(), 6u);  // vertices 2 and 3 are each split in two
  ASSERT_EQ(result.texcoords.size(), 6u);
  EXPECT_EQ(result.texcoords[result.indices[3]], (nk::Vec2{0.5f, 0.5f}));
  EXPECT_EQ(result.texcoords[result.indices[5]], (nk::Vec2{0.25f, 0.25f}));
  for (const nk::Vec3& n : result.normals) EXPECT_EQ(n, (nk::Vec3{0, 0, 1}));
}

}  // namespace

// glTF in and out: normals recomputed with a crease, the document (materials, textures) kept,
// info reads it, --help names the formats.
TEST_F(Cli, GltfNormalsAndInfo) {
  const std::string input = nk::test::shared_data("gltf-with-tangents/MultiUVTest.glb").string();
  if (!std::filesystem::exists(input)) GTEST_SKIP() << "shared test data not found: " << input;
  const CliRun run = run_cli("normals " + input + " -o " + path("out.glb") + " --crease 30");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nk::Mesh in = nk::read_mesh(input), out = nk::read_mesh(path("out.glb"));
  EXPECT_EQ(out.face_count(), in.face_count());
  EXPECT_EQ(out.normals.size(), out.vertex_count());
  const CliRun info = run_cli("info " + path("out.glb"));
  ASSERT_EQ(info.exit_code, 0) << info.out;
  EXPECT_THAT(info.out, HasSubstr("faces               12 (12 triangles, 0 polygons)"));
  EXPECT_THAT(info.out, HasSubstr("vertex TEXCOORD_1.x"));
  const CliRun gltf = run_cli("normals " + input + " -o " + path("out.gltf"));
  ASSERT_EQ(gltf.exit_code, 0) << gltf.out;
  EXPECT_TRUE(std::filesystem::exists(path("out.bin")));
  EXPECT_THAT(run_cli("normals --help").out, HasSubstr(".glb .gltf"));
  write_text(path("broken.glb"), "glTF");
  const CliRun broken = run_cli("info " + path("broken.glb"));
  EXPECT_EQ(broken.exit_code, 2);
  EXPECT_THAT(broken.out, HasSubstr("broken.glb: byte 0: a GLB header has 12 bytes, but the file has 4"));
}

// The corner-normal shortcut (src/core/one_fan_vertices.hpp): which vertices the indices make
// one manifold fan, and that taking the shortcut changes no normal, no fan and no count
// against grouping every vertex, on hand-made, generated and real meshes under every rule;
// and the same for corner_normals from scratch, which certifies closed fans without a
// Topology (src/core/closed_fans.hpp; its own cases are in closed_fans_test.cpp).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../../src/core/one_fan_vertices.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using reference::all_weightings;
using reference::weighting_label;

constexpr std::uint8_t grouping = detail::shape_needs_grouping;
constexpr std::uint8_t unused = detail::shape_unused;
constexpr std::uint8_t closed = detail::shape_one_fan;
std::uint8_t open(unsigned counted_boundary_edges) {
  return std::uint8_t(detail::shape_one_fan + counted_boundary_edges);
}

Mesh triangles(std::vector<Vec3> positions, std::vector<std::uint32_t> indices) {
  Mesh m;
  m.positions = std::move(positions);
  m.indices = std::move(indices);
  return m;
}

std::vector<std::uint8_t> shapes_of(const Mesh& m) {
  const Topology topology = Topology::build(m.view());
  const std::span<const std::uint8_t> s = topology.fan_shapes();
  return {s.begin(), s.end()};
}

// A square of two triangles (0 1 2, 0 2 3) and an unused vertex 4.
TEST(FanShapes, OpenFansCountTheirBoundaryEdgesAtTheSmallerVertex) {
  const Mesh square = triangles({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {5, 5, 5}}, {0, 1, 2, 0, 2, 3});
  // Boundary edges 01, 12, 23, 30. Vertex 0 counts 01 and 03; 1 counts 12; 2 counts 23; 3 none.
  EXPECT_EQ(shapes_of(square), (std::vector<std::uint8_t>{open(2), open(1), open(1), open(0), unused}));
}

TEST(FanShapes, ClosedFansOnAClosedMesh) {
  const Mesh sphere = icosphere(2);
  for (std::uint8_t s : shapes_of(sphere)) EXPECT_EQ(s, closed);
  const Mesh tetrahedron =
      triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
  EXPECT_EQ(shapes_of(tetrahedron), (std::vector<std::uint8_t>{closed, closed, closed, closed}));
}

// Two triangles meeting only at vertex 0 (two fans there); the others are open fans.
TEST(FanShapes, ABowtieVertexNeedsGrouping) {
  const Mesh bowtie = triangles({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {0, 1, 2, 0, 3, 4});
  const std::vector<std::uint8_t> s = shapes_of(bowtie);
  EXPECT_EQ(s[0], grouping);
  EXPECT_EQ(s[1], open(1));  // edge 12 (10 is counted by 0)
}

// Two tetrahedra glued at one vertex: every edge manifold, but vertex 0 has two closed fans.
TEST(FanShapes, TwoClosedFansAtOneVertexNeedGrouping) {
  Mesh m = triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}},
                     {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 0, 5, 4, 0, 4, 6, 0, 6, 5, 4, 5, 6});
  const std::vector<std::uint8_t> s = shapes_of(m);
  EXPECT_EQ(s[0], grouping);
  for (std::size_t v = 1; v < s.size(); ++v) EXPECT_EQ(s[v], closed) << v;
}

TEST(FanShapes, NonManifoldEdgesInconsistentWindingAndRepeatedCornersNeedGrouping) {
  // Three triangles on edge 01.
  const Mesh fin = triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}}, {0, 1, 2, 1, 0, 3, 0, 1, 4});
  const std::vector<std::uint8_t> f = shapes_of(fin);
  EXPECT_EQ(f[0], grouping);
  EXPECT_EQ(f[1], grouping);
  EXPECT_EQ(f[2], open(0));  // 2's edges 20 and 21 are counted by 0 and 1
  // The square with its second triangle flipped: edge 02 traversed twice the same way.
  const Mesh flipped = triangles({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, 0, 3, 2});
  const std::vector<std::uint8_t> g = shapes_of(flipped);
  EXPECT_EQ(g[0], grouping);
  EXPECT_EQ(g[2], grouping);
  EXPECT_EQ(g[1], open(1));
  // A face that uses vertex 0 twice.
  const Mesh repeated = triangles({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, {0, 1, 0, 0, 1, 2});
  EXPECT_EQ(shapes_of(repeated)[0], grouping);
}

// A fan of 17 triangles around vertex 0 (more corners than the shortcut checks).
TEST(FanShapes, VerticesWithManyCornersNeedGrouping) {
  for (std::uint32_t n : {16u, 17u}) {
    Mesh m;
    m.positions.push_back({0, 0, 0});
    for (std::uint32_t i = 0; i < n; ++i) {
      const double a = 2 * 3.141592653589793 * i / n;
      m.positions.push_back({float(std::cos(a)), float(std::sin(a)), 0});
    }
    for (std::uint32_t i = 0; i < n; ++i) m.indices.insert(m.indices.end(), {0, 1 + i, 1 + (i + 1) % n});
    EXPECT_EQ(shapes_of(m)[0], n == 16 ? closed : grouping) << n;
  }
}

// Polygon faces: a cube of quads is closed fans of 3 corners everywhere.
TEST(FanShapes, PolygonFaces) {
  for (std::uint8_t s : shapes_of(reference::cube_quads())) EXPECT_EQ(s, closed);
}

// The shape of vertex v worked out plainly from its corners' (next, previous) pairs, with
// counts instead of the successor masks: the oracle for fan_shapes on large meshes.
std::uint8_t reference_shape(std::uint32_t v, const std::vector<std::array<std::uint32_t, 2>>& around) {
  const std::size_t k = around.size();
  if (k == 0) return unused;
  if (k > 16) return grouping;
  for (const auto& [next, previous] : around)
    if (next == v || previous == v || next == previous) return grouping;
  for (const auto& [next, previous] : around) {
    std::size_t out = 0, in = 0;
    for (const auto& [n, p] : around) out += n == next, in += p == previous;
    if (out != 1 || in != 1) return grouping;
  }
  auto successor = [&](std::size_t i) -> std::size_t {
    for (std::size_t j = 0; j < k; ++j)
      if (around[j][1] == around[i][0]) return j;
    return k;
  };
  std::vector<bool> reached(k);
  for (std::size_t i = 0; i < k; ++i)
    if (successor(i) < k) reached[successor(i)] = true;
  std::vector<std::size_t> starts;
  for (std::size_t j = 0; j < k; ++j)
    if (!reached[j]) starts.push_back(j);
  if (starts.size() > 1) return grouping;
  const std::size_t start = starts.empty() ? 0 : starts[0];
  std::size_t at = start, steps = 1;
  while (successor(at) < k && successor(at) != start && steps <= k) at = successor(at), ++steps;
  if (steps != k) return grouping;
  if (starts.empty()) return closed;
  return open(unsigned(v < around[start][1]) + unsigned(v < around[at][0]));
}

// A sphere large enough for the parallel, staged path, with holes (open fans, and vertices
// with two), flipped faces (inconsistent winding), doubled faces (non-manifold edges) and
// bowties (triangles hung on a single vertex): every vertex's shape as the oracle says.
TEST(FanShapes, LargeMeshWithDefectsMatchesAPlainCount) {
  const Mesh sphere = icosphere(6);
  Mesh m;
  m.positions = sphere.positions;
  const std::size_t faces = sphere.indices.size() / 3;
  for (std::size_t f = 0; f < faces; ++f) {
    const std::uint32_t* c = sphere.indices.data() + 3 * f;
    if (f % 97 == 0) continue;  // a hole
    if (f % 89 == 0)
      m.indices.insert(m.indices.end(), {c[0], c[2], c[1]});
    else
      m.indices.insert(m.indices.end(), {c[0], c[1], c[2]});
    if (f % 101 == 0) m.indices.insert(m.indices.end(), {c[0], c[1], c[2]});
    if (f % 211 == 0) {  // a bowtie at c[0]: a triangle of two new vertices
      const auto a = std::uint32_t(m.positions.size());
      const Vec3 p = sphere.positions[c[1]], q = sphere.positions[c[2]];
      m.positions.push_back({1.5f * p.x, 1.5f * p.y, 1.5f * p.z});
      m.positions.push_back({1.5f * q.x, 1.5f * q.y, 1.5f * q.z});
      m.indices.insert(m.indices.end(), {c[0], a, a + 1});
    }
  }
  ASSERT_GE(m.indices.size() / 3, 16384u);  // the parallel paths
  std::vector<std::vector<std::array<std::uint32_t, 2>>> around(m.positions.size());
  for (std::size_t f = 0; f < m.indices.size() / 3; ++f)
    for (std::size_t k = 0; k < 3; ++k)
      around[m.indices[3 * f + k]].push_back({m.indices[3 * f + (k + 1) % 3], m.indices[3 * f + (k + 2) % 3]});
  const Topology topology = Topology::build(m.view());
  // Read through the adjacency, and staged (what meshes above 2^23 corners do).
  const std::vector<std::uint8_t> direct = detail::fan_shapes(topology, std::size_t(-1));
  const std::vector<std::uint8_t> staged = detail::fan_shapes(topology, 0);
  std::size_t counts[5] = {};
  for (std::uint32_t v = 0; v < m.positions.size(); ++v) {
    const std::uint8_t expected = reference_shape(v, around[v]);
    ASSERT_EQ(int(direct[v]), int(expected)) << "vertex " << v;
    ASSERT_EQ(int(staged[v]), int(expected)) << "vertex " << v << ", staged";
    ++counts[expected == unused ? 4 : expected];
  }
  for (std::size_t c = 0; c < 4; ++c) EXPECT_GT(counts[c], 0u) << "no vertex of shape " << c;
}

// ---- The shortcut changes nothing ---------------------------------------------------------

void expect_same_diagnostics(const CornerDiagnostics& a, const CornerDiagnostics& b, const std::string& what) {
  EXPECT_EQ(a.fans, b.fans) << what;
  EXPECT_EQ(a.degenerate_faces, b.degenerate_faces) << what;
  EXPECT_EQ(a.isolated_fans, b.isolated_fans) << what;
  EXPECT_EQ(a.cancelled_fans, b.cancelled_fans) << what;
  EXPECT_EQ(a.welded_vertices, b.welded_vertices) << what;
  EXPECT_EQ(a.edges.sharp, b.edges.sharp) << what;
  EXPECT_EQ(a.edges.by_crease_angle, b.edges.by_crease_angle) << what;
  EXPECT_EQ(a.edges.by_smoothing_group, b.edges.by_smoothing_group) << what;
  EXPECT_EQ(a.edges.by_list, b.edges.by_list) << what;
  EXPECT_EQ(a.edges.by_flat_face, b.edges.by_flat_face) << what;
  EXPECT_EQ(a.edges.non_manifold, b.edges.non_manifold) << what;
  EXPECT_EQ(a.edges.boundary, b.edges.boundary) << what;
  EXPECT_EQ(a.edges.unmatched_listed, b.edges.unmatched_listed) << what;
}

// Normals, fans and diagnostics with and without the shortcut, bitwise.
void expect_shortcut_changes_nothing(const Mesh& m, const CornerOptions& options, const std::string& what) {
  const Topology topology = Topology::build(m.view(), {.weld = options.weld});
  const std::size_t corners = m.indices.size();
  std::vector<Vec3> fast(corners), slow(corners);
  const CornerDiagnostics a = detail::corner_pass(topology, m.positions, options.weighting, options, fast, {}, true);
  const CornerDiagnostics b = detail::corner_pass(topology, m.positions, options.weighting, options, slow, {}, false);
  expect_same_diagnostics(a, b, what + " normals");
  const std::size_t d = reference::first_difference(fast, slow);
  EXPECT_EQ(d, corners) << what << ": first different corner " << d;
  std::vector<std::uint32_t> fast_fans(corners), slow_fans(corners);
  const CornerDiagnostics c =
      detail::corner_pass(topology, m.positions, Weighting::Uniform, options, {}, fast_fans, true);
  const CornerDiagnostics e =
      detail::corner_pass(topology, m.positions, Weighting::Uniform, options, {}, slow_fans, false);
  expect_same_diagnostics(c, e, what + " fans");
  EXPECT_TRUE(fast_fans == slow_fans) << what;
  // From scratch, without a Topology where that applies (closed_fans.hpp).
  std::vector<Vec3> scratch(corners);
  const CornerDiagnostics g = corner_normals(m.view(), scratch, options);
  expect_same_diagnostics(g, b, what + " from scratch");
  const std::size_t s = reference::first_difference(scratch, slow);
  EXPECT_EQ(s, corners) << what << ": from scratch, first different corner " << s;
}

CornerOptions crease(std::optional<float> degrees, Weighting w = Weighting::Angle) {
  CornerOptions o;
  o.weighting = w;
  o.sharp.crease_angle_degrees = degrees;
  return o;
}

const std::optional<float> creases[] = {std::nullopt, 0.5f, 1.0f, 10.0f, 30.0f, 44.99f, 60.0f, 90.0f, 179.0f};

std::string label(const std::string& mesh, std::optional<float> degrees, Weighting w) {
  return mesh + " crease " + (degrees ? std::to_string(*degrees) : std::string("off")) + " " + weighting_label(w);
}

TEST(OneFanShortcut, ChangesNothingOnGeneratedMeshes) {
  std::vector<std::pair<std::string, Mesh>> meshes;
  meshes.emplace_back("icosphere", icosphere(3));
  meshes.emplace_back("jittered icosphere", reference::jitter_on_sphere(icosphere(3), 0.3, 7));
  meshes.emplace_back("shuffled icosphere", shuffle_vertices(icosphere(3), 11));
  meshes.emplace_back("cube quads", reference::cube_quads());
  const bool split[6] = {true, false, true, false, false, true};
  meshes.emplace_back("cube triangles", reference::cube_triangles(split));
  for (const auto& [name, m] : meshes)
    for (std::optional<float> degrees : creases)
      for (Weighting w : all_weightings)
        expect_shortcut_changes_nothing(m, crease(degrees, w), label(name, degrees, w));
}

// Degenerate faces (a collapsed triangle in the middle of a sphere), an open sheet folded onto
// itself (cancelling sums), and a large generated mesh that runs the parallel paths.
TEST(OneFanShortcut, ChangesNothingOnDegenerateAndFoldedInput) {
  Mesh collapsed = icosphere(3);
  for (std::size_t f = 0; f < 20; ++f) {
    const std::uint32_t* c = collapsed.indices.data() + 3 * (f * 37);
    collapsed.positions[c[1]] = collapsed.positions[c[0]];  // zero area, and its neighbours' shapes change
  }
  // A strip of two squares folded back flat onto itself: the middle vertices' sums cancel.
  const Mesh folded = triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 0}, {0, 1, 0}},
                                {0, 1, 3, 0, 3, 2, 1, 4, 5, 1, 5, 3});
  for (std::optional<float> degrees : creases)
    for (Weighting w : all_weightings) {
      expect_shortcut_changes_nothing(collapsed, crease(degrees, w), label("collapsed faces", degrees, w));
      expect_shortcut_changes_nothing(folded, crease(degrees, w), label("folded strip", degrees, w));
    }
  const Mesh large = reference::jitter_on_sphere(icosphere(6), 0.4, 3);  // 81920 faces: parallel
  for (std::optional<float> degrees : {std::optional<float>(5.0f), std::optional<float>(30.0f)})
    expect_shortcut_changes_nothing(large, crease(degrees, Weighting::Area), label("large", degrees, Weighting::Area));
}

// Smoothing groups (uniform, all off, and in patches), flat faces and listed edges: the
// vertices they touch are grouped, the others keep the shortcut, and nothing changes.
TEST(OneFanShortcut, ChangesNothingUnderGroupsFlatFacesAndListedEdges) {
  const Mesh m = reference::jitter_on_sphere(icosphere(4), 0.2, 5);
  const std::size_t faces = m.indices.size() / 3;
  std::vector<std::uint32_t> uniform(faces, 3), off(faces, 0), patches(faces);
  for (std::size_t f = 0; f < faces; ++f) patches[f] = std::uint32_t(f / 97 % 4);  // includes group 0
  std::vector<std::uint8_t> flat(faces);
  for (std::size_t f = 0; f < faces; f += 53) flat[f] = 1;
  std::vector<std::array<std::uint32_t, 2>> edges;
  for (std::size_t f = 0; f < faces; f += 41) edges.push_back({m.indices[3 * f], m.indices[3 * f + 1]});
  edges.push_back({0, std::uint32_t(m.positions.size() - 1)});  // not an edge: unmatched
  for (std::optional<float> degrees : {std::optional<float>(), std::optional<float>(20.0f)}) {
    for (const auto* groups : {&uniform, &off, &patches}) {
      CornerOptions o = crease(degrees, Weighting::AreaAngle);
      o.sharp.smoothing_groups = *groups;
      expect_shortcut_changes_nothing(m, o, label("groups", degrees, o.weighting));
    }
    CornerOptions o = crease(degrees, Weighting::Max);
    o.sharp.flat_faces = flat;
    expect_shortcut_changes_nothing(m, o, label("flat faces", degrees, o.weighting));
    o.sharp.flat_faces = {};
    o.sharp.sharp_edges = edges;
    expect_shortcut_changes_nothing(m, o, label("listed edges", degrees, o.weighting));
    o.sharp.sharp_non_manifold = false;
    expect_shortcut_changes_nothing(m, o, label("listed edges, non-manifold soft", degrees, o.weighting));
  }
}

// A Topology keeps the shortcut's scratch between calls: a call must not see what an earlier one
// with other rules left there, and calls from two threads at once (one of them then allocates
// its own scratch) must each get the right answer.
TEST(OneFanShortcut, ReusedAndConcurrentCallsOverOneTopology) {
  const Mesh m = reference::jitter_on_sphere(icosphere(6), 0.3, 9);  // parallel paths
  const std::size_t faces = m.indices.size() / 3;
  std::vector<std::uint8_t> flat(faces);
  for (std::size_t f = 0; f < faces; f += 7) flat[f] = 1;
  CornerOptions with_flat = crease(30.0f, Weighting::Area);
  with_flat.sharp.flat_faces = flat;
  const CornerOptions plain = crease(30.0f, Weighting::Area);
  const std::vector<Vec3> expected_flat = corner_normals(m.view(), with_flat);
  const std::vector<Vec3> expected_plain = corner_normals(m.view(), plain);
  ASSERT_FALSE(expected_flat == expected_plain);

  const Topology topology = Topology::build(m.view());
  std::vector<Vec3> out(m.indices.size());
  for (int round = 0; round < 2; ++round) {
    corner_normals(topology, m.positions, out, with_flat);
    EXPECT_TRUE(out == expected_flat) << "round " << round;
    corner_normals(topology, m.positions, out, plain);
    EXPECT_TRUE(out == expected_plain) << "round " << round;
  }
  bool all_equal[2] = {true, true};
  auto run = [&](int id) {
    std::vector<Vec3> mine(m.indices.size());
    for (int k = 0; k < 8; ++k) {
      corner_normals(topology, m.positions, mine, id == 0 ? with_flat : plain);
      all_equal[id] = all_equal[id] && mine == (id == 0 ? expected_flat : expected_plain);
    }
  };
  std::thread a(run, 0), b(run, 1);
  a.join();
  b.join();
  EXPECT_TRUE(all_equal[0]);
  EXPECT_TRUE(all_equal[1]);
}

// Every real mesh of the test data, at the thresholds people use, welded and not.
TEST(OneFanShortcut, ChangesNothingOnRealMeshes) {
  const char* files[] = {"meshes/fandisk.off",      "meshes/bunny00.off",        "meshes/camel.off",
                         "meshes/polygon_mesh.off", "meshes/sphereWithHole.stl", "meshes/Wuson.off",
                         "meshes/box.obj",          "meshes/cube_usemtl.obj"};
  std::size_t tested = 0;
  for (const char* file : files) {
    if (!std::filesystem::exists(test::shared_data(file))) continue;
    const Mesh m = read_mesh(test::shared_data(file));
    for (std::optional<float> degrees :
         {std::optional<float>(), std::optional<float>(30.0f), std::optional<float>(60.0f)})
      for (bool weld : {false, true}) {
        CornerOptions o = crease(degrees, Weighting::Angle);
        o.weld = weld;
        if (!m.face_smoothing_groups.empty()) o.sharp.smoothing_groups = m.face_smoothing_groups;
        expect_shortcut_changes_nothing(m, o, label(file, degrees, o.weighting) + (weld ? " welded" : ""));
      }
    ++tested;
  }
  if (tested == 0) GTEST_SKIP() << "shared test data not found: " << test::shared_data("meshes");
}

}  // namespace
}  // namespace nk

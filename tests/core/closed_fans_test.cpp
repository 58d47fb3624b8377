// corner_normals from scratch without a Topology (src/core/closed_fans.hpp): where the method
// applies, and the configurations each of its tests exists for -- two closed fans at one
// vertex (the crossing count), two open fans that tile the circle around it (the link sum),
// neighbours exactly on the reference line, sliver faces, any number of corners -- each giving
// the grouping's answer, bitwise.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "../../src/core/closed_fans.hpp"
#include "../../src/core/one_fan_vertices.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using test::error_of;

CornerOptions crease(float degrees, Weighting w = Weighting::Area) {
  CornerOptions o;
  o.weighting = w;
  o.sharp.crease_angle_degrees = degrees;
  return o;
}

// Runs the method; expects it to apply and to agree bitwise with the Topology path.
detail::ClosedFanReport expect_agrees(const Mesh& m, const CornerOptions& options, const std::string& what) {
  std::vector<Vec3> direct(m.indices.size());
  detail::ClosedFanReport report;
  const auto diagnostics = detail::corner_normals_without_topology(m.view(), direct, options, &report);
  EXPECT_TRUE(diagnostics.has_value()) << what;
  EXPECT_TRUE(report.applied) << what;
  const Topology topology = Topology::build(m.view());
  std::vector<Vec3> expected(m.indices.size());
  const CornerDiagnostics e = corner_normals(topology, m.positions, expected, options);
  EXPECT_EQ(reference::first_difference(direct, expected), direct.size()) << what;
  if (diagnostics) {
    EXPECT_EQ(diagnostics->fans, e.fans) << what;
    EXPECT_EQ(diagnostics->edges.sharp, e.edges.sharp) << what;
    EXPECT_EQ(diagnostics->edges.boundary, e.edges.boundary) << what;
    EXPECT_EQ(diagnostics->degenerate_faces, e.degenerate_faces) << what;
  }
  return report;
}

// A ring of n triangles around vertex `center`, its outer vertices appended to m at `radius`
// in the plane through the origin tilted by `tilt` degrees about the x axis.
void add_ring(Mesh& m, std::uint32_t center, std::uint32_t n, float radius, double tilt) {
  const auto first = std::uint32_t(m.positions.size());
  const double t = tilt * std::numbers::pi / 180;
  for (std::uint32_t i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    const double x = radius * std::cos(a), y = radius * std::sin(a);
    m.positions.push_back({float(x), float(y * std::cos(t)), float(y * std::sin(t))});
  }
  for (std::uint32_t i = 0; i < n; ++i) m.indices.insert(m.indices.end(), {center, first + i, first + (i + 1) % n});
}

TEST(ClosedFans, ACleanClosedMeshNeedsNoGrouping) {
  for (Weighting w : reference::all_weightings) {
    const detail::ClosedFanReport r = expect_agrees(icosphere(4), crease(30, w), reference::weighting_label(w));
    EXPECT_EQ(r.grouped, 0u) << reference::weighting_label(w);
  }
}

// Open fans (a hole), a sharp edge and degenerate faces: those vertices are grouped.
TEST(ClosedFans, OpenSharpAndDegenerateVerticesAreGrouped) {
  Mesh m = icosphere(3);
  m.indices.erase(m.indices.begin(), m.indices.begin() + 3);  // a hole: three open fans
  const detail::ClosedFanReport open = expect_agrees(m, crease(30), "hole");
  EXPECT_EQ(open.grouped, 3u);
  m.positions[m.indices[30]] = m.positions[m.indices[31]];  // a collapsed face
  const detail::ClosedFanReport collapsed = expect_agrees(m, crease(30), "collapsed");
  EXPECT_GT(collapsed.grouped, open.grouped);
  const detail::ClosedFanReport sharp = expect_agrees(icosphere(1), crease(10), "coarse sphere at 10 degrees");
  EXPECT_EQ(sharp.grouped, icosphere(1).positions.size());  // 42 vertices, every edge sharp
}

// Every face at vertex v is within `degrees` of v's (area) vertex normal: the cone test of the
// method (half the crease angle) passes there, so another test must group v.
void expect_inside_cone(const Mesh& m, std::uint32_t v, double degrees) {
  const Vec3 u = vertex_normals(m.view(), {.weighting = Weighting::Area})[v];
  for (std::size_t f = 0; f < m.indices.size() / 3; ++f)
    if (m.indices[3 * f] == v || m.indices[3 * f + 1] == v || m.indices[3 * f + 2] == v) {
      EXPECT_LT(reference::angle_deg(u, reference::face_normal(m.view(), f)), degrees) << "face " << f;
    }
}

// Two closed fans at vertex 0, both within the cone (tilted +-5 degrees, crease 30): every
// edge at 0 is manifold and the link sums to 0, but the link goes around twice: two crossings.
// Each fan keeps its own normal, which the vertex normal (their average) is not.
TEST(ClosedFans, TwoClosedFansAtOneVertexAreFoundByTheirCrossings) {
  Mesh m;
  m.positions.push_back({0, 0, 0});
  add_ring(m, 0, 6, 1.0f, 5.0);
  add_ring(m, 0, 7, 2.0f, -5.0);
  expect_inside_cone(m, 0, 14.0);
  const detail::ClosedFanReport r = expect_agrees(m, crease(30), "two rings");
  EXPECT_EQ(r.grouped, m.positions.size());  // the center and every outer (open) vertex
  const std::vector<Vec3> n = corner_normals(m.view(), crease(30));
  EXPECT_NEAR(reference::angle_deg(n[0], reference::to_d(n[3 * 6])), 10.0, 1e-3);
}

// A disk cut along a diameter at vertex 0, its two halves folded up by 8 degrees about the cut
// (the vertices on the cut doubled): two open fans that together go once around vertex 0, so
// they cross once and only the link (unpaired neighbours) shows they are two fans.
TEST(ClosedFans, TwoOpenFansAroundOneVertexAreFoundByTheirLink) {
  Mesh m;
  m.positions.push_back({0, 0, 0});
  const double t = 8 * std::numbers::pi / 180;
  for (int half = 0; half < 2; ++half) {
    const auto first = std::uint32_t(m.positions.size());
    for (int i = 0; i <= 4; ++i) {  // from angle 0 to pi (upper) or pi to 2 pi (lower)
      const double a = std::numbers::pi * (half + i / 4.0);
      const double x = std::cos(a), y = std::sin(a);
      m.positions.push_back({float(x), float(y * std::cos(t)), float(std::abs(y) * std::sin(t))});
    }
    for (std::uint32_t i = 0; i < 4; ++i) m.indices.insert(m.indices.end(), {0, first + i, first + i + 1});
  }
  expect_inside_cone(m, 0, 9.0);
  const detail::ClosedFanReport r = expect_agrees(m, crease(30), "cut disk");
  EXPECT_EQ(r.grouped, m.positions.size());
  const std::vector<Vec3> n = corner_normals(m.view(), crease(30));
  EXPECT_NEAR(reference::angle_deg(n[0], reference::to_d(n[3 * 4])), 16.0, 1e-3);
}

// A flat disk of n triangles: its center is one closed fan, taken from the sums at any valence
// (the count of crossings is exact; an angle sum's error would grow with the corners).
TEST(ClosedFans, OneFanOfAnyValenceIsTakenFromTheSums) {
  for (std::uint32_t n : {3u, 4096u, 20000u}) {
    Mesh m;
    m.positions.push_back({0, 0, 0});
    add_ring(m, 0, n, 1.0f, 0.0);
    const detail::ClosedFanReport r = expect_agrees(m, crease(30), std::to_string(n) + " corners");
    EXPECT_EQ(r.grouped, n) << n;  // the outer vertices are open fans
  }
}

// The reference line of a vertex with normal +z or -z is the x axis (r = (0, -u.z, u.y)); a
// square fan whose neighbours lie on it exactly, at (1, 0) and (-1, 0), with side values +0 and
// -0 depending on the corner that computes them, is still counted as crossing once: each
// neighbour's side is decided the same way at both its corners. Also flipped (u = -z), and
// turned by 45 degrees so that no neighbour is on the line.
TEST(ClosedFans, NeighboursOnTheReferenceLineAreCountedOnce) {
  for (const bool flip : {false, true})
    for (const bool turned : {false, true}) {
      Mesh m;
      m.positions.push_back({0, 0, 0});
      const float h = std::sqrt(0.5f);
      if (turned)
        m.positions.insert(m.positions.end(), {{h, h, 0}, {-h, h, 0}, {-h, -h, 0}, {h, -h, 0}});
      else
        m.positions.insert(m.positions.end(), {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}});
      for (std::uint32_t i = 0; i < 4; ++i) {
        // The center as corner 0, 1, 2 and 0 of its faces: its edges come negated from some.
        std::array<std::uint32_t, 3> face{0, 1 + i, 1 + (i + 1) % 4};
        if (flip) std::swap(face[1], face[2]);
        std::rotate(face.begin(), face.begin() + (3 - i % 3) % 3, face.end());
        m.indices.insert(m.indices.end(), face.begin(), face.end());
      }
      const std::string what = std::string(flip ? "-z" : "+z") + (turned ? " turned" : "");
      const detail::ClosedFanReport r = expect_agrees(m, crease(30), what);
      EXPECT_EQ(r.grouped, 4u) << what;  // only the four open outer vertices
    }
}

// A sliver in a closed fan (two neighbours 1e-6 rad apart seen from the center): its turn is
// below the margin that makes the count exact, so the center is grouped -- with the same
// normals, which the grouping gives it anyway.
TEST(ClosedFans, SliverFacesSendTheirVerticesToTheGrouping) {
  Mesh m;
  m.positions.push_back({0, 0, 0});
  for (const double a : {0.0, 1e-6, 2.0, 4.0}) m.positions.push_back({float(std::cos(a)), float(std::sin(a)), 0.0f});
  for (std::uint32_t i = 0; i < 4; ++i) m.indices.insert(m.indices.end(), {0, 1 + i, 1 + (i + 1) % 4});
  ASSERT_NE(m.positions[1].y, m.positions[2].y);  // not degenerate: a real, thin face
  const detail::ClosedFanReport r = expect_agrees(m, crease(30), "sliver");
  EXPECT_EQ(r.grouped, 5u);  // the center too
}

// An nx x ny grid of quads (two triangles each) appended to m at x offset x0, its height a
// triangle wave across x of period 2 * half cells and slope 1: 90 degrees between the faces on
// either side of each ridge and valley line, every quad flat.
void add_ridged_grid(Mesh& m, int nx, int ny, int half, float x0) {
  const auto first = std::uint32_t(m.positions.size());
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const int phase = i % (2 * half);
      const int height = phase <= half ? phase : 2 * half - phase;
      m.positions.push_back({x0 + float(i), float(j), float(height)});
    }
  const auto at = [&](int i, int j) { return first + std::uint32_t(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      m.indices.insert(m.indices.end(),
                       {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)});
}

// A disk of n triangles around a new center at height z0, its outer vertices alternately up
// and down by `pleat`: creases at the center, which has n corners (more than the 16 of the
// manifold fast path, so the general grouping sorts its edges).
void add_pleated_disk(Mesh& m, std::uint32_t n, float pleat, float z0) {
  const auto center = std::uint32_t(m.positions.size());
  m.positions.push_back({0, 0, z0});
  const auto first = center + 1;
  for (std::uint32_t i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    m.positions.push_back({float(std::cos(a)), float(std::sin(a)), z0 + (i % 2 ? pleat : -pleat)});
  }
  for (std::uint32_t i = 0; i < n; ++i) m.indices.insert(m.indices.end(), {center, first + i, first + (i + 1) % n});
}

// Few vertices to group (well under 1/8) on a mesh large enough to run in parallel: they are
// grouped from one pass over the faces (closed_fans.cpp, group_listed), not over a Topology,
// and must give the Topology path's normals and counts, bitwise, under every weighting and on
// one thread and on all. The mesh has ridges and valleys (two fans per vertex on them), grid
// boundaries (open fans), a vertex of 64 corners in many fans, a zero-area face (three
// collinear vertices, which also makes its three edges non-manifold), and the grouped
// vertices' faces spread over many blocks before and after a sphere's.
TEST(ClosedFans, FewGroupedVerticesAreGroupedInFaceOrder) {
  Mesh m;
  add_pleated_disk(m, 64, 0.05f, 3.0f);
  const Mesh sphere = icosphere(6);  // 81,920 faces
  const auto offset = std::uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), sphere.positions.begin(), sphere.positions.end());
  for (std::uint32_t i : sphere.indices) m.indices.push_back(offset + i);
  const auto grid = std::uint32_t(m.positions.size());
  add_ridged_grid(m, 60, 40, 5, 4.0f);
  m.indices.insert(m.indices.end(), {grid + 1, grid + 2, grid + 3});  // collinear: zero area
  for (const Weighting w : reference::all_weightings) {
    std::vector<Vec3> first;
    for (const int threads : {1, 0}) {
      std::unique_ptr<tbb::global_control> limit;
      if (threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
      const std::string what = std::string(reference::weighting_label(w)) + ", " + std::to_string(threads) + " threads";
      const detail::ClosedFanReport r = expect_agrees(m, crease(30, w), what);
      EXPECT_TRUE(r.in_face_order) << what;
      EXPECT_GT(r.grouped, 400u) << what;
      EXPECT_LT(r.grouped, m.positions.size() / 8) << what;
      std::vector<Vec3> out(m.indices.size());
      const CornerDiagnostics d = corner_normals(m.view(), out, crease(30, w));
      EXPECT_EQ(d.degenerate_faces, 1u) << what;
      EXPECT_GT(d.edges.sharp, 11u * 40u) << what;
      if (first.empty())
        first = out;
      else
        EXPECT_EQ(reference::first_difference(out, first), out.size()) << what;
    }
  }
}

// More than 1/8 of the vertices to group: over a full Topology, with the same answer.
TEST(ClosedFans, ManyGroupedVerticesAreGroupedOverATopology) {
  Mesh m;
  add_ridged_grid(m, 200, 100, 2, 0.0f);  // 40,000 faces, every other column of vertices creased
  const detail::ClosedFanReport r = expect_agrees(m, crease(30), "dense ridges");
  EXPECT_FALSE(r.in_face_order);
  EXPECT_GT(r.grouped, m.positions.size() / 8);
}

// Random damage to a small sphere -- faces flipped, doubled and removed, vertices pinched
// together (bowties, non-manifold edges, repeated corners), positions collapsed -- and the
// method must give what grouping every vertex gives, bitwise, with the same counts.
TEST(ClosedFans, RandomlyDamagedMeshesGiveTheGroupingsAnswer) {
  const Mesh sphere = icosphere(2);
  std::size_t grouped = 0, vertices = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    std::mt19937_64 random(seed);
    auto chance = [&](double p) { return std::uniform_real_distribution<double>(0, 1)(random) < p; };
    auto any = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(random); };
    Mesh m;
    m.positions = sphere.positions;
    for (std::size_t f = 0; f < sphere.indices.size() / 3; ++f) {
      const std::uint32_t* c = sphere.indices.data() + 3 * f;
      if (chance(0.03)) continue;
      if (chance(0.03))
        m.indices.insert(m.indices.end(), {c[0], c[2], c[1]});
      else
        m.indices.insert(m.indices.end(), {c[0], c[1], c[2]});
      if (chance(0.02)) m.indices.insert(m.indices.end(), {c[0], c[1], c[2]});
    }
    for (int k = 0; k < 3; ++k) {
      if (!chance(0.5)) continue;
      const auto from = std::uint32_t(any(m.positions.size())), to = std::uint32_t(any(m.positions.size()));
      for (std::uint32_t& i : m.indices)
        if (i == from) i = to;
    }
    if (chance(0.3)) m.positions[any(m.positions.size())] = m.positions[any(m.positions.size())];
    for (const std::optional<float> degrees : {std::optional<float>(30.0f), std::optional<float>()}) {
      CornerOptions options;
      options.weighting = seed % 2 ? Weighting::Angle : Weighting::Area;
      options.sharp.crease_angle_degrees = degrees;
      const Topology topology = Topology::build(m.view());
      std::vector<Vec3> expected(m.indices.size()), direct(m.indices.size());
      const CornerDiagnostics e =
          detail::corner_pass(topology, m.positions, options.weighting, options, expected, {}, false);
      detail::ClosedFanReport report;
      const auto d = detail::corner_normals_without_topology(m.view(), direct, options, &report);
      ASSERT_TRUE(d.has_value()) << "seed " << seed;
      ASSERT_EQ(reference::first_difference(direct, expected), direct.size()) << "seed " << seed;
      EXPECT_EQ(d->fans, e.fans) << "seed " << seed;
      EXPECT_EQ(d->degenerate_faces, e.degenerate_faces) << "seed " << seed;
      EXPECT_EQ(d->isolated_fans, e.isolated_fans) << "seed " << seed;
      EXPECT_EQ(d->cancelled_fans, e.cancelled_fans) << "seed " << seed;
      EXPECT_EQ(d->edges.sharp, e.edges.sharp) << "seed " << seed;
      EXPECT_EQ(d->edges.non_manifold, e.edges.non_manifold) << "seed " << seed;
      EXPECT_EQ(d->edges.boundary, e.edges.boundary) << "seed " << seed;
      grouped += report.grouped, vertices += m.positions.size();
    }
  }
  // Both kinds of vertex occur: most take the shortcut, the damaged ones are grouped.
  EXPECT_GT(grouped, vertices / 50);
  EXPECT_LT(grouped, vertices / 2);
}

// A mesh large enough for the pass to split its faces between threads, each summing into its
// own words that are then combined: with holes, pinched vertices and flipped faces spread over
// it, the result on one thread and on all of them is the grouping's, bitwise.
TEST(ClosedFans, ThreadsCombiningTheirWordsGiveTheSameAnswer) {
  Mesh m = icosphere(7);  // 327,680 faces: 20 shares of the pass
  std::mt19937_64 random(7);
  const auto faces = std::uint32_t(m.indices.size() / 3);
  for (int k = 0; k < 300; ++k) {
    const std::uint32_t f = std::uniform_int_distribution<std::uint32_t>(0, faces - 1)(random);
    if (k % 3 == 0) std::swap(m.indices[3 * f + 1], m.indices[3 * f + 2]);           // flipped
    if (k % 3 == 1) m.indices[3 * f] = m.indices[3 * ((f + faces / 2) % faces)];     // pinched
    if (k % 3 == 2) m.indices[3 * f + 1] = m.indices[3 * f + 2] = m.indices[3 * f];  // collapsed
  }
  std::vector<Vec3> first;
  std::size_t grouped = 0;
  for (const int threads : {1, 0}) {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    const detail::ClosedFanReport r = expect_agrees(m, crease(30), std::to_string(threads) + " threads");
    EXPECT_GT(r.grouped, 300u);
    if (grouped) {
      EXPECT_EQ(r.grouped, grouped);
    }
    grouped = r.grouped;
    const std::vector<Vec3> out = corner_normals(m.view(), crease(30));
    if (first.empty())
      first = out;
    else
      EXPECT_TRUE(out == first);
  }
}

// The word arrays are zeroed scratch that the verdict leaves zero again (closed_fans.cpp,
// fan_pass): on a mesh whose arrays are pooled (655,362 vertices, 5.2 MB each), the pool's
// blocks are zero where declared so after each call, and a second call finds every fan as the
// first did (words left over would add up to two crossings a vertex, and every vertex would be
// grouped).
TEST(ClosedFans, AnEarlierCallLeavesNoTraceInTheWords) {
  const Mesh m = icosphere(8);
  std::vector<Vec3> out(m.indices.size()), again(m.indices.size());
  for (const int threads : {1, 2}) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    release_scratch_memory();
    detail::ClosedFanReport first, second;
    ASSERT_TRUE(detail::corner_normals_without_topology(m.view(), out, crease(30), &first).has_value());
    EXPECT_TRUE(scratch_zero_claims_hold()) << threads << " threads";
    ASSERT_TRUE(detail::corner_normals_without_topology(m.view(), again, crease(30), &second).has_value());
    EXPECT_EQ(first.grouped, 0u) << threads << " threads";
    EXPECT_EQ(second.grouped, 0u) << threads << " threads";
    EXPECT_TRUE(out == again) << threads << " threads";
  }
}

TEST(ClosedFans, AppliesOnlyWhereItCan) {
  const Mesh sphere = icosphere(2);
  std::vector<Vec3> out(sphere.indices.size());
  CornerOptions welded = crease(30);
  welded.weld = true;
  EXPECT_FALSE(detail::corner_normals_without_topology(sphere.view(), out, welded));
  CornerOptions fine = crease(0.5f);  // under 1 degree: the cone test would be decided by rounding
  EXPECT_FALSE(detail::corner_normals_without_topology(sphere.view(), out, fine));
  const std::vector<std::uint32_t> groups(sphere.indices.size() / 3, 1);
  CornerOptions grouped = crease(30);
  grouped.sharp.smoothing_groups = groups;
  EXPECT_FALSE(detail::corner_normals_without_topology(sphere.view(), out, grouped));
  const Mesh quads = reference::cube_quads();
  std::vector<Vec3> quad_out(quads.indices.size());
  EXPECT_FALSE(detail::corner_normals_without_topology(quads.view(), quad_out, crease(30)));
  CornerOptions off;  // no crease: the cone is 80 degrees, the method applies
  EXPECT_TRUE(detail::corner_normals_without_topology(sphere.view(), out, off));
}

// Invalid input: the Topology path's errors, word for word.
TEST(ClosedFans, InvalidInputGivesTheTopologyPathsErrors) {
  const Mesh sphere = icosphere(1);
  Mesh bad_index = sphere;
  bad_index.indices[7] = 1000;
  std::vector<Vec3> out(sphere.indices.size());
  const std::string index_error = error_of([&] { (void)Topology::build(bad_index.view()); });
  EXPECT_NE(index_error, "(no error)");
  EXPECT_EQ(error_of([&] { corner_normals(bad_index.view(), out, crease(30)); }), index_error);

  const Topology topology = Topology::build(sphere.view());
  std::vector<Vec3> short_out(out.size() - 1);
  EXPECT_EQ(error_of([&] { corner_normals(sphere.view(), short_out, crease(30)); }),
            error_of([&] { corner_normals(topology, sphere.positions, short_out, crease(30)); }));
  EXPECT_EQ(error_of([&] { corner_normals(sphere.view(), out, crease(-1)); }),
            error_of([&] { corner_normals(topology, sphere.positions, out, crease(-1)); }));
  Mesh nan = sphere;
  nan.positions[3].y = std::nanf("");
  EXPECT_EQ(error_of([&] { corner_normals(nan.view(), out, crease(30)); }),
            error_of([&] { (void)Topology::build(nan.view()); }));
}

}  // namespace
}  // namespace nk

// Two paths decide most cancellation tests with the bound of src/core/bounded_sums.hpp instead
// of summing every term's length: vertex normals over a Topology (topology_vertex_normals.cpp)
// and, from scratch, the counted sums that vertex_normals uses (normals_with_counts,
// vertex_normals.cpp). Every case here checks that neither changes a bit
// of any normal or any count against the sums with lengths (normals_with_lengths), and that the
// case really took the branch it is meant to: decided by the bound, exact sums for the undecided
// vertices, or the sums redone when too many were undecided.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "../../src/core/vertex_sums.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"

namespace nk {
namespace {

using reference::all_weightings;
using reference::first_difference;
using reference::weighting_label;

// `small` scaled by `factor` and moved beside `large`, as one mesh (two components).
Mesh with_small_copy(const Mesh& large, const Mesh& small, float factor) {
  Mesh m = large;
  const std::uint32_t base = std::uint32_t(m.positions.size());
  for (const Vec3& p : small.positions) m.positions.push_back({3 + p.x * factor, p.y * factor, p.z * factor});
  const bool polygons = !large.face_offsets.empty();
  for (std::uint32_t i : small.indices) m.indices.push_back(base + i);
  if (polygons) {
    const std::uint32_t corner_base = m.face_offsets.back();
    for (std::size_t f = 1; f < small.face_offsets.size(); ++f)
      m.face_offsets.push_back(corner_base + small.face_offsets[f]);
  }
  return m;
}

// An n x n grid of quads on a gentle bump, as a polygon mesh.
Mesh quad_grid(std::uint32_t n) {
  Mesh m;
  for (std::uint32_t j = 0; j <= n; ++j)
    for (std::uint32_t i = 0; i <= n; ++i) {
      const float x = float(i) / float(n), y = float(j) / float(n);
      m.positions.push_back({x, y, 0.2f * x * (1 - x) + 0.1f * y * y});
    }
  m.face_offsets.push_back(0);
  for (std::uint32_t j = 0; j < n; ++j)
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t a = j * (n + 1) + i;
      m.indices.insert(m.indices.end(), {a, a + 1, a + n + 2, a + n + 1});
      m.face_offsets.push_back(std::uint32_t(m.indices.size()));
    }
  return m;
}

void expect_same(const std::vector<Vec3>& want, const Diagnostics& want_counts, const std::vector<Vec3>& got,
                 const Diagnostics& got_counts, const std::string& label) {
  EXPECT_EQ(first_difference(want, got), want.size()) << label;
  EXPECT_EQ(got_counts.degenerate_faces, want_counts.degenerate_faces) << label;
  EXPECT_EQ(got_counts.isolated_vertices, want_counts.isolated_vertices) << label;
  EXPECT_EQ(got_counts.cancelled_vertices, want_counts.cancelled_vertices) << label;
  EXPECT_EQ(got_counts.welded_vertices, want_counts.welded_vertices) << label;
}

// How the bound went on each path.
struct Reports {
  detail::BoundReport topology, counted;
};

// The Topology path, the counted sums (not with weld, which they do not see: vertex_normals
// welds the indices first) and the public entry points agree bitwise with the sums with lengths
// (with weld: with the fresh call), normals and counts.
Reports expect_same_as_with_lengths(const Mesh& m, Weighting w, bool weld = false) {
  NormalOptions options;
  options.weighting = w;
  options.weld = weld;
  const std::string label = weighting_label(w);
  const std::size_t n = m.positions.size();
  const float scale = detail::position_scale(m.positions);
  Reports reports;
  std::vector<Vec3> fresh(n);
  const Diagnostics fresh_counts = vertex_normals(m.view(), fresh, options);
  if (!weld) {
    const detail::BlockBounds bounds = detail::check_indices(m.view());
    std::vector<Vec3> with_lengths(n), counted(n);
    const Diagnostics lengths_counts = detail::normals_with_lengths(m.view(), bounds, w, scale, with_lengths);
    const Diagnostics counted_counts =
        detail::normals_with_counts(m.view(), bounds, w, scale, counted, &reports.counted);
    expect_same(with_lengths, lengths_counts, counted, counted_counts, label + ", counted");
    expect_same(with_lengths, lengths_counts, fresh, fresh_counts, label + ", vertex_normals");
  }
  const Topology topology = Topology::build(m.view(), {.weld = weld});
  std::vector<Vec3> reused(n), public_path(n);
  const Diagnostics reused_counts =
      detail::vertex_normals_of_checked(topology, m.positions, scale, reused, options, &reports.topology);
  expect_same(fresh, fresh_counts, reused, reused_counts, label + ", Topology");
  // The public entry point is the same computation.
  vertex_normals(topology, m.positions, public_path, options);
  EXPECT_EQ(first_difference(fresh, public_path), n) << label;
  return reports;
}

TEST(BoundedCancellation, RegularMeshIsDecidedByTheBoundAlone) {
  const Mesh m = icosphere(4);
  for (Weighting w : all_weightings) {
    const Reports r = expect_same_as_with_lengths(m, w);
    for (const detail::BoundReport& report : {r.topology, r.counted}) {
      EXPECT_EQ(report.undecided, 0u) << weighting_label(w);
      EXPECT_FALSE(report.redone) << weighting_label(w);
    }
  }
}

TEST(BoundedCancellation, TinyFacesBesideLargeOnesAreSummedExactlyOrRedone) {
  // A sphere of radius 1e-3 beside one of radius 1: its area terms are 1e-6 of the large
  // sphere's, below the bound, so its 162 vertices (6%) are summed exactly. Under Max
  // weighting (terms grow as 1/area) it is the other way round: the large sphere's vertices,
  // 94%, are undecided, and the sums are redone with their lengths.
  const Mesh m = with_small_copy(icosphere(4), icosphere(2), 1e-3f);
  const Reports area = expect_same_as_with_lengths(m, Weighting::Area);
  const Reports max = expect_same_as_with_lengths(m, Weighting::Max);
  for (const auto& [a, b] : {std::pair{area.topology, max.topology}, std::pair{area.counted, max.counted}}) {
    EXPECT_EQ(a.undecided, 162u);
    EXPECT_FALSE(a.redone);
    EXPECT_EQ(b.undecided, 2562u);
    EXPECT_TRUE(b.redone);
  }
  // Unit and angle terms do not depend on size: nothing undecided.
  for (Weighting w : {Weighting::Uniform, Weighting::Angle}) {
    const Reports r = expect_same_as_with_lengths(m, w);
    EXPECT_EQ(r.topology.undecided, 0u) << weighting_label(w);
    EXPECT_EQ(r.counted.undecided, 0u) << weighting_label(w);
  }
  for (Weighting w : all_weightings) expect_same_as_with_lengths(m, w);
}

TEST(BoundedCancellation, CancelledIsolatedAndUnusedVerticesTakeTheExactDecision) {
  Mesh m = icosphere(3);
  const std::uint32_t base = std::uint32_t(m.positions.size());
  ASSERT_EQ(base % 4, 2u);
  // A two-sided square sheet: both windings of the same two triangles, so every sum cancels.
  m.positions.insert(m.positions.end(), {{3, 0, 0}, {4, 0, 0}, {4, 1, 0}, {3, 1, 0}});
  m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
  // A zero-area triangle with its own three vertices (isolated), and one unused vertex. With the
  // sheet's, these vertices (642-649) fill each of the four lanes of record_sums.cpp's
  // four-record finish twice, once undecided and once without terms.
  m.positions.insert(m.positions.end(), {{5, 0, 0}, {6, 0, 0}, {7, 0, 0}, {9, 9, 9}});
  m.indices.insert(m.indices.end(), {base + 4, base + 5, base + 6});
  // A fin folded to 1.5e-4 rad short of flat back onto itself: at its hinge |sum| is 0.75e-4 of
  // the sum of lengths, just under the 1e-4 of the cancellation test, so O and X cancel (an
  // exact decision that a looser or stricter threshold would get wrong); P and Q do not.
  const std::uint32_t o = base + 8;
  m.positions.insert(m.positions.end(), {{0, 0, 5}, {1, 0, 5}, {0, 1, 5}, {0, 1, 5 + 1.5e-4f}});
  m.indices.insert(m.indices.end(), {o, o + 1, o + 2, o, o + 3, o + 1});
  for (Weighting w : all_weightings) {
    const Reports r = expect_same_as_with_lengths(m, w);
    // Sheet and the fin's hinge; the unused vertex has no corner, and the degenerate face's
    // vertices have no term (on a triangle mesh both paths count terms, record_sums.hpp).
    EXPECT_EQ(r.topology.undecided, 6u) << weighting_label(w);
    EXPECT_EQ(r.counted.undecided, 6u) << weighting_label(w);
    EXPECT_FALSE(r.topology.redone) << weighting_label(w);
    EXPECT_FALSE(r.counted.redone) << weighting_label(w);
    std::vector<Vec3> out(m.positions.size());
    for (const Diagnostics& d : {vertex_normals(Topology::build(m.view()), m.positions, out, {.weighting = w}),
                                 vertex_normals(m.view(), out, {.weighting = w})}) {
      EXPECT_EQ(d.cancelled_vertices, 6u) << weighting_label(w);
      EXPECT_EQ(d.isolated_vertices, 4u) << weighting_label(w);
      EXPECT_EQ(d.degenerate_faces, 1u) << weighting_label(w);
    }
  }
}

TEST(BoundedCancellation, PolygonMeshesWithTinyFaces) {
  const Mesh m = with_small_copy(quad_grid(40), quad_grid(4), 1e-3f);
  const Reports area = expect_same_as_with_lengths(m, Weighting::Area);
  for (const detail::BoundReport& report : {area.topology, area.counted}) {
    EXPECT_EQ(report.undecided, 25u);
    EXPECT_FALSE(report.redone);
  }
  for (Weighting w : all_weightings) expect_same_as_with_lengths(m, w);
}

TEST(BoundedCancellation, WeldedTopologyCountsMergedVerticesAsWelded) {
  // A soup: every face has its own vertices, welded back together by the Topology. The merged
  // vertices have no corners of their own, which the bound decides without a sum.
  const Mesh soup = reference::deindex(with_small_copy(icosphere(3), icosphere(1), 1e-3f));
  for (Weighting w : all_weightings) EXPECT_FALSE(expect_same_as_with_lengths(soup, w, true).topology.redone);
  EXPECT_EQ(expect_same_as_with_lengths(soup, Weighting::Area, true).topology.undecided, 42u);
}

TEST(BoundedCancellation, RenumberedCopyOfAShuffledMesh) {
  // Large enough (>= 2^16 vertices) and shuffled, so the Topology path and vertex_normals
  // compute on the first-use renumbered copy; the exact sums must find each renumbered vertex's
  // own corners. The counted sums run on the shuffled order itself. (The large sphere's faces are
  // small already: the small one is 1e-4 of its size, 1e-5 of its face areas.)
  const Mesh m = shuffle_vertices(with_small_copy(icosphere(7), icosphere(2), 1e-4f), 11);
  ASSERT_FALSE(Topology::build(m.view()).first_use_order().empty());
  const Reports area = expect_same_as_with_lengths(m, Weighting::Area);
  for (const detail::BoundReport& report : {area.topology, area.counted}) {
    EXPECT_EQ(report.undecided, 162u);
    EXPECT_FALSE(report.redone);
  }
  EXPECT_EQ(expect_same_as_with_lengths(m, Weighting::Angle).topology.undecided, 0u);
}

TEST(BoundedCancellation, TheLongestTermBoundsTheTestWhereverItsFaceSits) {
  // The fin of the test above, its two long faces second and fourth among tiny ones (terms
  // ~1e-8 of theirs): where two faces go through the area loop together (record_sums.cpp,
  // add_pair), the fin's faces are the second of each pair, and the bound's longest term L must
  // come from them. Were it taken from the tiny faces only, the hinge would pass the bound and
  // be normalised instead of cancelled.
  Mesh m;
  m.positions = {{0, 0, 5}, {1, 0, 5}, {0, 1, 5}, {0, 1, 5 + 1.5e-4f}};
  const auto add_tiny_face = [&m](float x) {
    const std::uint32_t t = std::uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {{x, 0, 0}, {x + 1e-4f, 0, 0}, {x, 1e-4f, 0}});
    m.indices.insert(m.indices.end(), {t, t + 1, t + 2});
  };
  add_tiny_face(10);
  m.indices.insert(m.indices.end(), {0, 1, 2});
  add_tiny_face(11);
  m.indices.insert(m.indices.end(), {0, 3, 1});
  add_tiny_face(12);
  add_tiny_face(13);
  // One unused vertex last: a block using the last vertex reads it by its three floats, one face
  // at a time, and this mesh is one block.
  m.positions.push_back({20, 20, 20});
  const Reports r = expect_same_as_with_lengths(m, Weighting::Area);
  // Undecided: the hinge's two vertices and the tiny faces' twelve, whose terms are far below L.
  EXPECT_EQ(r.counted.undecided, 14u);
  EXPECT_EQ(r.topology.undecided, 14u);
  std::vector<Vec3> out(m.positions.size());
  EXPECT_EQ(vertex_normals(m.view(), out, {.weighting = Weighting::Area}).cancelled_vertices, 2u);
}

TEST(BoundedCancellation, DegenerateFacesOfAParallelCallAreCountedOnce) {
  // Large enough for several vertex ranges, whose tasks evaluate the faces they share each: a
  // degenerate face is counted by the owner of its corner 0 only.
  Mesh m = icosphere(7);
  std::size_t made = 0;
  for (std::size_t f = 0; f < m.face_count(); f += 997, ++made) m.indices[3 * f + 1] = m.indices[3 * f];
  for (Weighting w : all_weightings) {
    const Reports r = expect_same_as_with_lengths(m, w);
    EXPECT_FALSE(r.counted.redone) << weighting_label(w);
  }
  std::vector<Vec3> out(m.positions.size());
  EXPECT_EQ(vertex_normals(m.view(), out).degenerate_faces, made);
}

TEST(BoundedCancellation, AVertexWithMoreTermsThanTheBoundCoversIsDecidedExactly) {
  // A flat fan of 2^20 + 2 triangles around vertex 0: more terms than the bound's summation
  // argument covers (bounded_sums.hpp, max_bounded_corners), so the centre is left to the exact
  // decision on both paths, and its normal is still +z.
  const std::uint32_t rim = (std::uint32_t(1) << 20) + 2;
  Mesh m;
  m.positions.push_back({0, 0, 0});
  for (std::uint32_t i = 0; i < rim; ++i) {
    const double a = 2 * 3.14159265358979323846 * double(i) / double(rim);
    m.positions.push_back({float(std::cos(a)), float(std::sin(a)), 0});
  }
  for (std::uint32_t i = 0; i < rim; ++i) m.indices.insert(m.indices.end(), {0, 1 + i, 1 + (i + 1) % rim});
  const Reports r = expect_same_as_with_lengths(m, Weighting::Area);
  EXPECT_EQ(r.counted.undecided, 1u);
  EXPECT_EQ(r.topology.undecided, 1u);
  const std::vector<Vec3> out = vertex_normals(m.view());
  EXPECT_EQ(out[0], (Vec3{0, 0, 1}));
}

TEST(BoundedCancellation, TriangleSumsWithCountsTakeThePolygonWalk) {
  // accumulate_vertex_sums on a triangle mesh without lengths (no caller asks for it since
  // record_sums.hpp): the polygon walk's sums, bit for bit those with lengths, and the counts.
  const Mesh m = icosphere(3);
  const std::size_t n = m.positions.size();
  const detail::BlockBounds bounds = detail::check_indices(m.view());
  const float scale = detail::position_scale(m.positions);
  std::vector<Vec3> with_lengths(n), counted(n);
  std::vector<float> lengths(n);
  std::vector<std::uint32_t> counts(n);
  detail::accumulate_vertex_sums(m.view(), bounds, Weighting::Angle, scale, with_lengths, lengths);
  detail::accumulate_vertex_sums(m.view(), bounds, Weighting::Angle, scale, counted, {}, counts);
  EXPECT_EQ(first_difference(with_lengths, counted), n);
  // An icosphere: the 12 vertices of the icosahedron have 5 faces, every other vertex 6.
  std::size_t fives = 0;
  for (std::size_t v = 0; v < n; ++v) {
    EXPECT_TRUE(counts[v] == 5 || counts[v] == 6) << v;
    fives += counts[v] == 5;
  }
  EXPECT_EQ(fives, 12u);
}

}  // namespace
}  // namespace nk

// The per-frame call's position check (docs/normals.md, The per-frame position check): under area
// weighting on a triangle mesh, vertex_normals(topology, positions, ...) sums with the scale of
// the Topology's last positions and confirms it from the box of the positions its terms read,
// plus the vertices no face uses; a NaN shows as a degenerate face or an undecided vertex. These
// tests hold it to what checking first gives (and the other weightings, which check first, to
// the same): the same bits frame after frame as the scale changes, the same error for every kind
// of bad coordinate wherever it sits, and out zeroed when it throws.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "../../src/core/mesh_scan.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace {

using nk::Mesh;
using nk::Topology;
using nk::Vec3;
using nk::reference::first_difference;
using nk::test::error_of;

const nk::Weighting weightings[] = {nk::Weighting::Area,
                                    nk::Weighting::Angle,
                                    nk::Weighting::Uniform,
                                    nk::Weighting::Max,
                                    nk::Weighting::InverseEdgeLength,
                                    nk::Weighting::InverseSqrtEdgeLength,
                                    nk::Weighting::AreaAngle};
constexpr float nan = std::numeric_limits<float>::quiet_NaN();
constexpr float inf = std::numeric_limits<float>::infinity();

// A flat n x n grid of squares in the plane z = 0, two triangles each: every face with a NaN
// coordinate among its corners comes out degenerate (its vector's z is zero, x and y NaN).
Mesh flat_grid(std::uint32_t n) {
  Mesh m;
  for (std::uint32_t y = 0; y <= n; ++y)
    for (std::uint32_t x = 0; x <= n; ++x) m.positions.push_back({float(x), float(y), 0});
  for (std::uint32_t y = 0; y < n; ++y)
    for (std::uint32_t x = 0; x < n; ++x) {
      const std::uint32_t a = y * (n + 1) + x, b = a + 1, c = a + n + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  return m;
}

// Runs f on one thread (one vertex range) and on two (eight ranges on these meshes).
template <typename F>
void on_one_and_two_threads(const F& f) {
  for (const int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    f();
  }
}

TEST(FramePositions, EveryFrameHasTheBitsOfFromScratchAsTheScaleChanges) {
  const Mesh sphere = nk::icosphere(6);  // 81,920 faces
  for (const nk::Weighting w : weightings)
    on_one_and_two_threads([&] {
      SCOPED_TRACE(nk::to_string(w));
      const nk::NormalOptions options{.weighting = w};
      const Topology topology = Topology::build(sphere.view());
      EXPECT_EQ(topology.scale_hint(), nk::detail::position_scale(sphere.positions));
      // Same scale, three other powers of two (each a wrong guess, then a right one), huge and
      // tiny meshes, a translation, and a scale within the same power of two.
      for (const float factor : {1.0f, 3.0f, 3.0f, 0.25f, 1e30f, 1e30f, 1e-30f, 1.0f, 1.2f}) {
        SCOPED_TRACE("factor " + std::to_string(factor));
        Mesh frame = sphere;
        for (Vec3& p : frame.positions) p = {p.x * factor + 0.5f * factor, p.y * factor, p.z * factor - factor};
        std::vector<Vec3> per_frame(frame.positions.size()), scratch(frame.positions.size());
        const nk::Diagnostics d = nk::vertex_normals(topology, frame.positions, per_frame, options);
        const nk::Diagnostics s = nk::vertex_normals(frame.view(), scratch, options);
        EXPECT_EQ(first_difference(per_frame, scratch), per_frame.size());
        EXPECT_EQ(d.degenerate_faces, s.degenerate_faces);
        EXPECT_EQ(d.isolated_vertices, s.isolated_vertices);
        EXPECT_EQ(topology.scale_hint(), nk::detail::position_scale(frame.positions));
      }
    });
}

TEST(FramePositions, AMeshWithDegenerateFacesOrUnusedVerticesStillMatches) {
  // The degenerate faces send the check to the full pass; the unused vertex, far out, sets the
  // scale by itself (4.0e3 against the sphere's 2), so the box of the used positions alone would
  // give another scale.
  Mesh m = nk::icosphere(6);
  m.positions.push_back({4000, 0, 0});
  const std::size_t faces = m.indices.size() / 3;
  Mesh flat = m;
  for (std::size_t f = 0; f < faces; f += 997) flat.indices[3 * f + 1] = flat.indices[3 * f];
  for (const Mesh* mesh : {&m, &flat}) {
    on_one_and_two_threads([&] {
      const nk::NormalOptions area{.weighting = nk::Weighting::Area};
      const Topology topology = Topology::build(mesh->view());
      Mesh frame = *mesh;
      for (Vec3& p : frame.positions) p = {p.x * 0.5f, p.y * 0.5f, p.z * 0.5f};
      for (int repeat = 0; repeat < 2; ++repeat) {
        std::vector<Vec3> per_frame(frame.positions.size()), scratch(frame.positions.size());
        const nk::Diagnostics d = nk::vertex_normals(topology, frame.positions, per_frame, area);
        const nk::Diagnostics s = nk::vertex_normals(frame.view(), scratch, area);
        EXPECT_EQ(first_difference(per_frame, scratch), per_frame.size());
        EXPECT_EQ(d.degenerate_faces, s.degenerate_faces);
        EXPECT_EQ(d.isolated_vertices, 1u);
        EXPECT_EQ(topology.scale_hint(), nk::detail::position_scale(frame.positions));
      }
    });
  }
}

// A far vertex used once, as the last corner of the last face, sets the scale: the box the sums
// keep must take in every corner of every face, the one-by-one tail of a batch (63 faces) and of
// the area loop's pairs (an odd count) included.
TEST(FramePositions, TheLastCornerOfTheLastFaceCountsInTheBox) {
  Mesh m = flat_grid(6);
  m.indices.resize(3 * 62);
  m.positions.push_back({0.5f, 0.5f, 100});
  m.indices.insert(m.indices.end(), {0, 1, std::uint32_t(m.positions.size() - 1)});
  const Topology topology = Topology::build(m.view());
  for (const nk::Weighting w : weightings) {
    SCOPED_TRACE(nk::to_string(w));
    for (const float factor : {1.0f, 4.0f}) {
      Mesh frame = m;
      for (Vec3& p : frame.positions) p = {p.x * factor, p.y * factor, p.z * factor};
      std::vector<Vec3> per_frame(frame.positions.size()), scratch(frame.positions.size());
      nk::vertex_normals(topology, frame.positions, per_frame, {.weighting = w});
      nk::vertex_normals(frame.view(), scratch, {.weighting = w});
      EXPECT_EQ(first_difference(per_frame, scratch), per_frame.size());
      EXPECT_EQ(topology.scale_hint(), nk::detail::position_scale(frame.positions));
    }
  }
}

struct BadCase {
  const char* what;
  Mesh mesh;
  nk::TopologyOptions options;
  std::vector<std::pair<std::size_t, Vec3>> bad;  // vertex, new position
  std::size_t named;                              // the vertex the error names
};

std::vector<BadCase> bad_cases() {
  const Mesh sphere = nk::icosphere(6);
  Mesh spare = sphere;  // one vertex no face uses, the last
  spare.positions.push_back({0.25f, 0.5f, 0.125f});
  const std::size_t unused = spare.positions.size() - 1;
  Mesh twin = sphere;  // vertex 0 given twice, the copy used by no face once welded
  twin.positions.push_back(sphere.positions[0]);
  twin.indices[twin.indices.size() - 3] = std::uint32_t(twin.positions.size() - 1);
  const std::size_t copy = twin.positions.size() - 1;
  const Vec3 p = sphere.positions[1000];
  return {
      // A NaN in a used vertex of a curved mesh: each face around it gets NaN components but is
      // not degenerate, so the vertices it adds to are left undecided.
      {"NaN on the sphere", sphere, {}, {{1000, {nan, p.y, p.z}}}, 1000},
      // On a flat grid every face around it comes out degenerate instead.
      {"NaN on the flat grid", flat_grid(120), {}, {{7000, {3, nan, 0}}}, 7000},
      {"-Inf on the sphere", sphere, {}, {{20000, {p.x, p.y, -inf}}}, 20000},
      // Vertices no face reads: only the pass over the unused vertices can see these.
      {"NaN at an unused vertex", spare, {}, {{unused, {nan, 0, 0}}}, unused},
      {"+Inf at an unused vertex", spare, {}, {{unused, {0, inf, 0}}}, unused},
      {"NaN at a welded-away copy", twin, {.weld = true}, {{copy, {0, 0, nan}}}, copy},
      // Two bad vertices: the first is named, wherever the ranges meet them.
      {"two NaNs", sphere, {}, {{30000, {nan, 0, 0}}, {2000, {0, nan, 0}}}, 2000},
  };
}

TEST(FramePositions, ABadCoordinateIsNamedAsCheckingFirstNamesItAndOutIsZeroed) {
  for (const BadCase& c : bad_cases()) {
    SCOPED_TRACE(c.what);
    for (const nk::Weighting w : weightings)
      on_one_and_two_threads([&] {
        SCOPED_TRACE(nk::to_string(w));
        const nk::NormalOptions options{.weighting = w};
        const Topology topology = Topology::build(c.mesh.view(), c.options);
        Mesh frame = c.mesh;
        for (const auto& [v, p] : c.bad) frame.positions[v] = p;
        std::vector<Vec3> out(frame.positions.size(), Vec3{1, 2, 3});
        const std::string error = error_of([&] { nk::vertex_normals(topology, frame.positions, out, options); });
        EXPECT_EQ(error, error_of([&] { nk::detail::check_positions(frame.positions); }));
        EXPECT_NE(error.find("vertex " + std::to_string(c.named) + " "), std::string::npos) << error;
        // Under area weighting the sums have begun and out is zeroed; the others check first.
        const Vec3 left = w == nk::Weighting::Area ? Vec3{0, 0, 0} : Vec3{1, 2, 3};
        std::size_t changed = 0;
        for (const Vec3& n : out) changed += !(n.x == left.x && n.y == left.y && n.z == left.z);
        EXPECT_EQ(changed, 0u);
        EXPECT_TRUE(nk::scratch_zero_claims_hold());

        // The next, good frame is what it would have been without the bad one.
        const Topology fresh = Topology::build(c.mesh.view(), c.options);
        std::vector<Vec3> after(out.size()), expected(out.size());
        nk::vertex_normals(topology, c.mesh.positions, after, options);
        nk::vertex_normals(fresh, c.mesh.positions, expected, options);
        EXPECT_EQ(first_difference(after, expected), after.size());
      });
  }
}

// Corner normals over a Topology take their positions' check and scale from the vertex normals of
// their one-fan shortcut (per_frame_normals), before they write anything.
TEST(FramePositions, CornerNormalsOverATopologyMatchFromScratchAndNameTheSameBadVertex) {
  const nk::CornerOptions crease{.weighting = nk::Weighting::Area, .sharp = {.crease_angle_degrees = 30.0f}};
  Mesh cube_sphere = nk::icosphere(6);
  cube_sphere.positions.push_back({0.25f, 0.5f, 0.125f});               // one unused vertex
  for (Vec3& p : cube_sphere.positions) p.z = p.z > 0.5f ? 0.5f : p.z;  // a flattened cap: creases
  on_one_and_two_threads([&] {
    const Topology topology = Topology::build(cube_sphere.view());
    for (const float factor : {1.0f, 8.0f, 8.0f, 1e-30f}) {
      SCOPED_TRACE("factor " + std::to_string(factor));
      Mesh frame = cube_sphere;
      for (Vec3& p : frame.positions) p = {p.x * factor, p.y * factor, p.z * factor};
      std::vector<Vec3> per_frame(frame.indices.size()), scratch(frame.indices.size());
      nk::corner_normals(topology, frame.positions, per_frame, crease);
      nk::corner_normals(frame.view(), scratch, crease);
      EXPECT_EQ(first_difference(per_frame, scratch), per_frame.size());
    }
    for (const std::size_t bad : {std::size_t(1000), cube_sphere.positions.size() - 1}) {
      SCOPED_TRACE("bad vertex " + std::to_string(bad));
      Mesh frame = cube_sphere;
      frame.positions[bad].y = nan;
      std::vector<Vec3> out(frame.indices.size(), Vec3{1, 2, 3});
      const std::string error = error_of([&] { nk::corner_normals(topology, frame.positions, out, crease); });
      EXPECT_EQ(error, error_of([&] { nk::detail::check_positions(frame.positions); }));
      for (const Vec3& n : out) ASSERT_TRUE(n.x == 1 && n.y == 2 && n.z == 3);
    }
  });
}

// An empty Topology: corner normals' shortcut has no vertex normals to check the positions, and
// gives their scale itself.
TEST(FramePositions, CornerNormalsOverAnEmptyTopology) {
  const Topology topology = Topology::build(Mesh{}.view());
  std::vector<Vec3> out;
  const nk::CornerDiagnostics d = nk::corner_normals(
      topology, {}, out, {.weighting = nk::Weighting::Area, .sharp = {.crease_angle_degrees = 30.0f}});
  EXPECT_EQ(d.total(), 0u);
}

// A polygon mesh's sums are not the records', and a mesh in cache-hostile order is summed on a
// renumbered copy: both check the positions first, and a bad one leaves out as it was.
TEST(FramePositions, PolygonsAndRenumberedMeshesCheckFirstAndLeaveOutAsItWas) {
  Mesh quads = flat_grid(130);  // the grid's squares as quads, bent so that they are not flat
  quads.indices.clear();
  for (std::uint32_t y = 0; y < 130; ++y)
    for (std::uint32_t x = 0; x < 130; ++x) {
      const std::uint32_t a = y * 131 + x;
      quads.indices.insert(quads.indices.end(), {a, a + 1, a + 132, a + 131});
      quads.face_offsets.push_back(std::uint32_t(quads.indices.size() - 4));
    }
  quads.face_offsets.push_back(std::uint32_t(quads.indices.size()));
  for (Vec3& p : quads.positions) p.z = 0.01f * p.x * p.y;
  const Mesh shuffled = nk::shuffle_vertices(nk::icosphere(7), 7);
  for (const Mesh* mesh : {static_cast<const Mesh*>(&quads), &shuffled}) {
    const Topology topology = Topology::build(mesh->view());
    EXPECT_TRUE(mesh == &quads ? !topology.face_offsets().empty() : !topology.first_use_order().empty());
    for (const nk::Weighting w : {nk::Weighting::Area, nk::Weighting::Angle}) {
      Mesh frame = *mesh;
      frame.positions[5].x = nan;
      std::vector<Vec3> out(frame.positions.size(), Vec3{1, 2, 3});
      const std::string error = error_of([&] { nk::vertex_normals(topology, frame.positions, out, {.weighting = w}); });
      EXPECT_NE(error.find("vertex 5 "), std::string::npos) << error;
      for (const Vec3& n : out) ASSERT_TRUE(n.x == 1 && n.y == 2 && n.z == 3);
    }
  }
}

}  // namespace

// Invalid input (nk::Error naming the element) and degenerate-but-valid input (a documented
// result, counted in Diagnostics, an error only with strict).
//
// Messages are checked on their key part: the element's number and the numbers that make it
// wrong ("index ... of face 12 is 9001, but there are 9000 vertices").
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace {

using nk::Mesh;
using nk::NormalOptions;
using nk::Vec3;
using nk::Weighting;
using nk::reference::all_weightings;
using nk::reference::D3;
using nk::reference::weighting_label;

NormalOptions with(Weighting w, bool strict = false) {
  NormalOptions options;
  options.weighting = w;
  options.strict = strict;
  return options;
}

// The message of the nk::Error that f throws; a test failure if it throws nothing or another type.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const nk::Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a std::exception that is not nk::Error: " << e.what();
    return "<wrong exception type>";
  }
  ADD_FAILURE() << "no nk::Error thrown";
  return "<nothing thrown>";
}

void expect_contains(const std::string& message, std::initializer_list<const char*> parts) {
  for (const char* part : parts)
    EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

// Every entry point that validates a MeshView reports the same error.
void expect_invalid(const nk::MeshView& view, std::initializer_list<const char*> parts) {
  expect_contains(error_of([&] { nk::validate(view); }), parts);
  std::vector<Vec3> faces(view.face_count());
  std::vector<Vec3> vertices(view.positions.size());
  expect_contains(error_of([&] { nk::face_normals(view, faces); }), parts);
  expect_contains(error_of([&] { nk::vertex_normals(view, vertices); }), parts);
  expect_contains(error_of([&] { (void)nk::vertex_normals(view); }), parts);
  expect_contains(error_of([&] { (void)nk::Topology::build(view); }), parts);
}

std::vector<Vec3> grid_positions(std::size_t n) {
  std::vector<Vec3> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = {float(i % 100), float(i / 100), float((i * 7) % 13) * 0.1f};
  return p;
}

// 20 triangles over the first vertices of a grid.
std::vector<std::uint32_t> twenty_triangles() {
  std::vector<std::uint32_t> indices;
  for (std::uint32_t f = 0; f < 20; ++f) indices.insert(indices.end(), {f, f + 1, f + 100});
  return indices;
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(InvalidInput, IndexOutOfRangeNamesFaceIndexAndVertexCount) {
  const std::vector<Vec3> positions = grid_positions(9000);
  std::vector<std::uint32_t> indices = twenty_triangles();
  ASSERT_NO_THROW(nk::validate({positions, indices, {}}));
  indices[3 * 12 + 1] = 9001;
  expect_invalid({positions, indices, {}}, {"face 12", "9001", "9000"});
  indices[3 * 12 + 1] = 9000;  // one past the end
  expect_invalid({positions, indices, {}}, {"face 12", "9000"});
  indices[3 * 12 + 1] = 8999;  // the last vertex is fine
  EXPECT_NO_THROW(nk::validate({positions, indices, {}}));
  indices[3 * 19 + 2] = 0xFFFFFFFFu;
  expect_invalid({positions, indices, {}}, {"face 19", "4294967295", "9000"});
}

TEST(InvalidInput, PolygonIndexOutOfRangeNamesTheFace) {
  const std::vector<Vec3> positions = grid_positions(9000);
  std::vector<std::uint32_t> indices, offsets{0};
  for (std::uint32_t f = 0; f < 8; ++f) {
    indices.insert(indices.end(), {f, f + 1, f + 101, f + 100});
    offsets.push_back(std::uint32_t(indices.size()));
  }
  ASSERT_NO_THROW(nk::validate({positions, indices, offsets}));
  indices[offsets[5] + 3] = 9001;
  expect_invalid({positions, indices, offsets}, {"face 5", "9001", "9000"});
}

TEST(InvalidInput, IndexCountNotAMultipleOfThree) {
  const std::vector<Vec3> positions = grid_positions(10);
  std::vector<std::uint32_t> indices(3001);
  for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = std::uint32_t(i % 10);
  expect_invalid({positions, indices, {}}, {"3001"});
}

TEST(InvalidInput, FaceWithFewerThanThreeCorners) {
  const std::vector<Vec3> positions = grid_positions(300);
  std::vector<std::uint32_t> indices(40);
  for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = std::uint32_t(i);
  // Faces 0..6 triangles (21 corners), face 7 two corners, then 17 more in faces of 3,3,3,4,4.
  std::vector<std::uint32_t> offsets = {0, 3, 6, 9, 12, 15, 18, 21, 23, 26, 29, 32, 36, 40};
  expect_invalid({positions, indices, offsets}, {"face 7"});
  // A face with no corners at all.
  offsets = {0, 3, 6, 9, 12, 12, 15, 18, 21, 24, 27, 30, 33, 36, 40};
  expect_invalid({positions, indices, offsets}, {"face 4"});
}

TEST(InvalidInput, BadFaceOffsets) {
  const std::vector<Vec3> positions = grid_positions(100);
  std::vector<std::uint32_t> indices(30);
  for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = std::uint32_t(i);
  // Not starting at 0.
  expect_invalid({positions, indices, std::vector<std::uint32_t>{1, 4, 7, 10, 13, 16, 19, 22, 25, 30}}, {"offset"});
  // Decreasing (face 3 would run from 9 back to 7).
  {
    const std::vector<std::uint32_t> offsets{0, 3, 6, 9, 7, 12, 15, 18, 21, 24, 27, 30};
    const std::string message = error_of([&] { nk::validate({positions, indices, offsets}); });
    EXPECT_TRUE(message.find("offset") != std::string::npos || message.find("face 3") != std::string::npos) << message;
    std::vector<Vec3> out(100);
    EXPECT_THROW(nk::vertex_normals({positions, indices, offsets}, out), nk::Error);
  }
  // Last offset is not the number of indices.
  expect_invalid({positions, indices, std::vector<std::uint32_t>{0, 3, 6, 9, 12, 15, 18, 21, 24, 27}}, {"27", "30"});
  expect_invalid({positions, indices, std::vector<std::uint32_t>{0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 33}},
                 {"33", "30"});
  // A lone 0 describes zero faces, but there are 30 indices.
  expect_invalid({positions, indices, std::vector<std::uint32_t>{0}}, {"30"});
}

TEST(InvalidInput, NonFiniteCoordinateNamesTheVertex) {
  std::vector<Vec3> positions = grid_positions(9000);
  const std::vector<std::uint32_t> indices = twenty_triangles();
  positions[17].y = std::numeric_limits<float>::quiet_NaN();
  expect_invalid({positions, indices, {}}, {"vertex 17"});
  positions[17].y = 0;
  positions[105].z = std::numeric_limits<float>::infinity();
  expect_invalid({positions, indices, {}}, {"vertex 105"});
  positions[105].z = 0;
  positions[3].x = -std::numeric_limits<float>::infinity();
  expect_invalid({positions, indices, {}}, {"vertex 3"});
}

TEST(InvalidInput, OutputSpanOfTheWrongSize) {
  const std::vector<Vec3> positions = grid_positions(137);
  const std::vector<std::uint32_t> indices = twenty_triangles();
  const nk::MeshView view{positions, indices, {}};
  std::vector<Vec3> out(136);
  expect_contains(error_of([&] { nk::vertex_normals(view, out); }), {"136", "137"});
  out.resize(138);
  expect_contains(error_of([&] { nk::vertex_normals(view, out); }), {"138", "137"});
  std::vector<Vec3> faces(21);
  expect_contains(error_of([&] { nk::face_normals(view, faces); }), {"21", "20"});
  faces.resize(19);
  expect_contains(error_of([&] { nk::face_normals(view, faces); }), {"19", "20"});

  // The topology path checks both the positions and the output against its vertex count.
  const nk::Topology topology = nk::Topology::build(view);
  const std::vector<Vec3> fewer(positions.begin(), positions.end() - 1);
  std::vector<Vec3> right(137);
  expect_contains(error_of([&] { nk::vertex_normals(topology, fewer, right); }), {"136", "137"});
  out.resize(136);
  expect_contains(error_of([&] { nk::vertex_normals(topology, positions, out); }), {"136", "137"});
}

TEST(InvalidInput, TopologyPathWithNonFinitePositionNeverOutputsNaN) {
  // The per-frame path skips index validation; a NaN position must still not leak into the
  // output: either an nk::Error or finite normals.
  std::vector<Vec3> positions = grid_positions(300);
  const std::vector<std::uint32_t> indices = twenty_triangles();
  const nk::Topology topology = nk::Topology::build({positions, indices, {}});
  positions[5].x = std::numeric_limits<float>::quiet_NaN();
  std::vector<Vec3> out(300);
  try {
    nk::vertex_normals(topology, positions, out);
  } catch (const nk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 5"), std::string::npos) << e.what();
    return;
  }
  for (std::size_t v = 0; v < out.size(); ++v)
    EXPECT_TRUE(std::isfinite(out[v].x) && std::isfinite(out[v].y) && std::isfinite(out[v].z)) << "vertex " << v;
}

TEST(WeightingNames, RoundTripAndUnknownName) {
  const std::pair<Weighting, const char*> names[] = {{Weighting::Uniform, "uniform"},
                                                     {Weighting::Angle, "angle"},
                                                     {Weighting::Area, "area"},
                                                     {Weighting::Max, "max"},
                                                     {Weighting::InverseEdgeLength, "inv-edge"},
                                                     {Weighting::InverseSqrtEdgeLength, "inv-sqrt-edge"},
                                                     {Weighting::AreaAngle, "area-angle"}};
  for (const auto& [w, name] : names) {
    EXPECT_STREQ(nk::to_string(w), name);
    EXPECT_EQ(nk::parse_weighting(name), w) << name;
    EXPECT_EQ(nk::parse_weighting(nk::to_string(w)), w) << name;
  }
  expect_contains(error_of([] { (void)nk::parse_weighting("cotangent-ish"); }), {"cotangent-ish"});
  EXPECT_THROW((void)nk::parse_weighting(""), nk::Error);
  EXPECT_THROW((void)nk::parse_weighting("area-"), nk::Error);
  EXPECT_THROW((void)nk::parse_weighting("angle "), nk::Error);
}

// ---- degenerate but valid ----------------------------------------------------------------------------

// A pyramid fan: apex c = (0,0,1) over the square ring (+-2, 0, 0), (0, +-2, 0), with the edge
// c-r0 split at its exact midpoint m = (1, 0, 1/2). Vertices: c 0, r0 1, r1 2, r2 3, r3 4, m 5.
Mesh pyramid() {
  Mesh m;
  m.positions = {{0, 0, 1}, {2, 0, 0}, {0, 2, 0}, {-2, 0, 0}, {0, -2, 0}, {1, 0, 0.5f}};
  m.indices = {0, 5, 2, 5, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5, 5, 4, 1};
  return m;
}

TEST(Degenerate, ZeroAreaFaceHasZeroWeightAndIsCounted) {
  // Insert (c, m, r0), exactly collinear, and (r1, r1, r2), with a zero-length edge (a naive
  // InverseEdgeLength or Max weight would be 1/0, times a zero normal: NaN).
  const Mesh base = pyramid();
  Mesh m = base;
  m.indices.insert(m.indices.begin() + 6, {0, 5, 1});
  m.indices.insert(m.indices.begin() + 15, {2, 2, 3});
  ASSERT_EQ(m.indices.size(), base.indices.size() + 6);
  for (Weighting w : all_weightings) {
    std::vector<Vec3> n(6), expected(6);
    const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
    const nk::Diagnostics db = nk::vertex_normals(base.view(), expected, with(w));
    EXPECT_EQ(db.total(), 0u);
    EXPECT_EQ(d.degenerate_faces, 2u) << weighting_label(w);
    EXPECT_EQ(d.isolated_vertices, 0u);
    EXPECT_EQ(d.cancelled_vertices, 0u);
    for (std::size_t v = 0; v < 6; ++v) EXPECT_EQ(n[v], expected[v]) << weighting_label(w) << " vertex " << v;
  }
  std::vector<Vec3> f(8);
  const nk::Diagnostics fd = nk::face_normals(m.view(), f);
  EXPECT_EQ(fd.degenerate_faces, 2u);
  EXPECT_EQ(f[2], (Vec3{0, 0, 0}));
  EXPECT_EQ(f[5], (Vec3{0, 0, 0}));
  const std::vector<Vec3> fb = nk::face_normals(base.view());
  EXPECT_EQ(f[0], fb[0]);
  EXPECT_EQ(f[7], fb[5]);
}

TEST(Degenerate, IsolatedVerticesAreZeroAndCounted) {
  // Vertex 6 is unused; vertex 7 is used only by the zero-area face (7, 7, 0).
  const Mesh base = pyramid();
  Mesh m = base;
  m.positions.push_back({5, 5, 5});
  m.positions.push_back({-5, 3, 1});
  m.indices.insert(m.indices.end(), {7, 7, 0});
  for (Weighting w : all_weightings) {
    std::vector<Vec3> n(8, Vec3{7, 7, 7});
    const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
    EXPECT_EQ(n[6], (Vec3{0, 0, 0})) << weighting_label(w);
    EXPECT_EQ(n[7], (Vec3{0, 0, 0})) << weighting_label(w);
    EXPECT_EQ(d.isolated_vertices, 2u) << weighting_label(w);
    EXPECT_EQ(d.degenerate_faces, 1u) << weighting_label(w);
    EXPECT_EQ(d.cancelled_vertices, 0u);
    const std::vector<Vec3> expected = nk::vertex_normals(base.view(), with(w));
    for (std::size_t v = 0; v < 6; ++v) EXPECT_EQ(n[v], expected[v]) << weighting_label(w) << " vertex " << v;
  }
  // No faces at all: every vertex isolated.
  const std::vector<Vec3> lonely = {{1, 2, 3}, {4, 5, 6}};
  std::vector<Vec3> out(2, Vec3{1, 1, 1});
  EXPECT_EQ(nk::vertex_normals({lonely, {}, {}}, out).isolated_vertices, 2u);
  EXPECT_EQ(out[0], (Vec3{0, 0, 0}));
  EXPECT_EQ(out[1], (Vec3{0, 0, 0}));
  // And the empty mesh is valid and has nothing to report.
  std::vector<Vec3> none;
  EXPECT_EQ(nk::vertex_normals(nk::MeshView{}, none).total(), 0u);
  EXPECT_EQ(nk::face_normals(nk::MeshView{}, none).total(), 0u);
}

TEST(Degenerate, TwoSidedSheetFallsBackToAFaceNormal) {
  // A square as two triangles, and the same two triangles wound the other way: at every vertex
  // the sum cancels exactly (equal weights, opposite normals). Each vertex takes the normal of
  // one of its (equally) largest-weight faces: +z or -z, unit length; all four are counted.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.indices = {0, 1, 2, 0, 2, 3, 0, 2, 1, 0, 3, 2};
  for (Weighting w : all_weightings) {
    std::vector<Vec3> n(4);
    const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
    EXPECT_EQ(d.cancelled_vertices, 4u) << weighting_label(w);
    EXPECT_EQ(d.isolated_vertices, 0u);
    EXPECT_EQ(d.degenerate_faces, 0u);
    for (std::size_t v = 0; v < 4; ++v)
      EXPECT_TRUE(n[v] == (Vec3{0, 0, 1}) || n[v] == (Vec3{0, 0, -1}))
          << weighting_label(w) << " vertex " << v << ": " << n[v].x << " " << n[v].y << " " << n[v].z;
  }
}

TEST(Degenerate, CancelledVertexTakesTheLargestWeightFace) {
  // At the origin: A = (0, (2,0,0), (0,2,0)), +z, area 2; B = (0, (0,2,0), (1,0,0)) and
  // C = (0, (-1,0,0), (0,2,0)), both -z, area 1. Area weighting: 2z - z - z = 0, cancelled, so
  // the normal of A (the largest weight) = +z. Uniform and Angle (three right angles): -z.
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 2, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 2, 0}};
  m.indices = {0, 3, 4, 0, 1, 2, 0, 5, 6};  // A in the middle: not merely the first face
  std::vector<Vec3> n(7);
  nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(Weighting::Area));
  EXPECT_EQ(d.cancelled_vertices, 1u);
  EXPECT_EQ(n[0], (Vec3{0, 0, 1}));
  for (Weighting w : {Weighting::Uniform, Weighting::Angle}) {
    d = nk::vertex_normals(m.view(), n, with(w));
    EXPECT_EQ(d.cancelled_vertices, 0u) << weighting_label(w);
    EXPECT_NEAR(n[0].z, -1.0f, 1e-6f) << weighting_label(w);
  }
}

TEST(Degenerate, StrictTurnsEachCountIntoAnError) {
  const Mesh base = pyramid();
  Mesh degenerate = base;
  degenerate.indices.insert(degenerate.indices.end(), {0, 5, 1});
  Mesh isolated = base;
  isolated.positions.push_back({9, 9, 9});
  Mesh sheet;
  sheet.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  sheet.indices = {0, 1, 2, 0, 2, 1};
  for (Weighting w : all_weightings) {
    for (const Mesh* m : {&degenerate, &isolated, &sheet}) {
      std::vector<Vec3> n(m->positions.size());
      EXPECT_NO_THROW(nk::vertex_normals(m->view(), n, with(w, false)));
      EXPECT_THROW(nk::vertex_normals(m->view(), n, with(w, true)), nk::Error) << weighting_label(w);
      const nk::Topology topology = nk::Topology::build(m->view());
      EXPECT_THROW(nk::vertex_normals(topology, m->positions, n, with(w, true)), nk::Error) << weighting_label(w);
    }
    // A clean mesh passes strict with the same result.
    std::vector<Vec3> strict(6), lax(6);
    EXPECT_NO_THROW(nk::vertex_normals(base.view(), strict, with(w, true)));
    nk::vertex_normals(base.view(), lax, with(w, false));
    EXPECT_EQ(strict, lax);
  }
  std::vector<Vec3> f(degenerate.face_count());
  EXPECT_THROW(nk::face_normals(degenerate.view(), f, with(Weighting::Angle, true)), nk::Error);
  std::vector<Vec3> fb(base.face_count());
  EXPECT_NO_THROW(nk::face_normals(base.view(), fb, with(Weighting::Angle, true)));
}

TEST(Degenerate, HugeAndTinyCoordinatesNeverGiveNaNOrInf) {
  // Edges of 1e29 overflow a float cross product (1e58), edges of 1e-31 underflow it: the
  // output must still be finite, unit or zero, zeros counted; a non-zero normal must be the
  // right one (within 1 degree of the unscaled mesh's).
  const Mesh ico = nk::icosphere(2);
  const Mesh m = nk::reference::jitter_on_sphere(ico, 0.05, 9);
  for (double scale : {1e30, 1e-30, 3e37, 1e-35}) {
    Mesh s = m;
    for (Vec3& p : s.positions) p = nk::reference::to_f(scale * nk::reference::to_d(p));
    for (Weighting w : all_weightings) {
      const std::vector<Vec3> unscaled = nk::vertex_normals(m.view(), with(w));
      std::vector<Vec3> n(s.positions.size());
      const nk::Diagnostics d = nk::vertex_normals(s.view(), n, with(w));
      std::size_t zeros = 0;
      for (std::size_t v = 0; v < n.size(); ++v) {
        ASSERT_TRUE(std::isfinite(n[v].x) && std::isfinite(n[v].y) && std::isfinite(n[v].z))
            << "scale " << scale << " " << weighting_label(w) << " vertex " << v;
        if (n[v] == Vec3{}) {
          ++zeros;
          continue;
        }
        EXPECT_NEAR(nk::reference::length(nk::reference::to_d(n[v])), 1.0, 1e-6) << "scale " << scale;
        EXPECT_LT(nk::test::angle_degrees(n[v], unscaled[v]), 1.0) << "scale " << scale << " " << weighting_label(w);
      }
      EXPECT_EQ(d.isolated_vertices, zeros) << "scale " << scale << " " << weighting_label(w);
    }
    std::vector<Vec3> f(s.face_count());
    const nk::Diagnostics fd = nk::face_normals(s.view(), f);
    std::size_t zero_faces = 0;
    for (const Vec3& n : f) {
      ASSERT_TRUE(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z)) << "scale " << scale;
      if (n == Vec3{}) ++zero_faces;
    }
    EXPECT_EQ(fd.degenerate_faces, zero_faces) << "scale " << scale;
  }
}

}  // namespace

// Hand-computed face and vertex normals with exact expected values, for every weighting.
//
// Expected values are closed forms worked out in the comments (triangle, quads, polygons,
// tetrahedron, cube as quads and as triangles); the asymmetric fan, where the seven weightings
// all disagree, is checked against the double reference of reference_normals.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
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
constexpr double pi = std::numbers::pi;
const double sqrt2 = std::sqrt(2.0), sqrt3 = std::sqrt(3.0);

NormalOptions with(Weighting w) {
  NormalOptions options;
  options.weighting = w;
  return options;
}

Mesh make_mesh(std::vector<Vec3> positions, std::vector<std::uint32_t> indices,
               std::vector<std::uint32_t> face_offsets = {}) {
  Mesh m;
  m.positions = std::move(positions);
  m.indices = std::move(indices);
  m.face_offsets = std::move(face_offsets);
  return m;
}

// Component-wise comparison of a float result with an expected direction (normalised here).
void expect_direction(const Vec3& actual, D3 expected, double tolerance, const std::string& what) {
  const D3 e = nk::reference::normalized(expected);
  EXPECT_NEAR(actual.x, e.x, tolerance) << what;
  EXPECT_NEAR(actual.y, e.y, tolerance) << what;
  EXPECT_NEAR(actual.z, e.z, tolerance) << what;
}

std::string label(Weighting w, std::size_t vertex) {
  return std::string(weighting_label(w)) + " vertex " + std::to_string(vertex);
}

// ---- face normals ------------------------------------------------------------------------------

TEST(FaceNormals, TriangleIsNormalisedCrossProduct) {
  // (1,2,3) (4,-1,2) (0,0,5): e1 = (3,-3,-1), e2 = (-1,-2,2), e1 x e2 = (-8,-5,-9), |.| = sqrt(170).
  // (0,0,0) (1,0,0) (0,1,1): (1,0,0) x (0,1,1) = (0,-1,1).
  // (0,0,0) (2,0,0) (0,3,0): (0,0,6), exactly +z.
  const Mesh m = make_mesh({{1, 2, 3}, {4, -1, 2}, {0, 0, 5}, {0, 0, 0}, {1, 0, 0}, {0, 1, 1}, {2, 0, 0}, {0, 3, 0}},
                           {0, 1, 2, 3, 4, 5, 3, 6, 7});
  std::vector<Vec3> n(3);
  const nk::Diagnostics d = nk::face_normals(m.view(), n);
  expect_direction(n[0], {-8, -5, -9}, 1e-7, "face 0");
  expect_direction(n[1], {0, -1, 1}, 1e-7, "face 1");
  EXPECT_EQ(n[2], (Vec3{0, 0, 1}));
  EXPECT_EQ(d.degenerate_faces, 0u);
  // The vector overload gives the same.
  EXPECT_EQ(nk::face_normals(m.view()), n);
}

TEST(FaceNormals, NonPlanarQuadUsesNewell) {
  // (0,0,0) (1,0,0) (1,1,1/2) (0,1,0). Newell: N = (-1/2, -1/2, 2) (also the cross product of
  // the diagonals (1,1,1/2) x (-1,1,0)), unit (-1,-1,4)/sqrt(18). The cross product at any one
  // corner would be tilted differently (at corner 0 it is +z).
  const Mesh m = make_mesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0.5f}, {0, 1, 0}}, {0, 1, 2, 3}, {0, 4});
  const std::vector<Vec3> n = nk::face_normals(m.view());
  ASSERT_EQ(n.size(), 1u);
  expect_direction(n[0], {-1, -1, 4}, 1e-7, "non-planar quad");
}

TEST(FaceNormals, ConcaveAndCollinearPolygonsUseNewell) {
  // Polygons in the tilted plane (x, y) -> (x, 0.6 y, 0.8 y), whose normal is (0, -0.8, 0.6):
  //  - L-shaped hexagon (0,0) (2,0) (2,1) (1,1) (1,2) (0,2), reflex at (1,1);
  //  - dart (0,0) (2,1) (0,2) (0.5,1), reflex at (0.5,1) (the corner-3 cross product points the
  //    wrong way);
  //  - quad (0,0) (1,0) (2,0) (1,1) whose first three corners are collinear (the corner-1
  //    cross product is zero).
  // And the L traversed backwards: the opposite normal.
  auto tilt = [](float x, float y) { return Vec3{x, 0.6f * y, 0.8f * y}; };
  const Mesh m =
      make_mesh({tilt(0, 0), tilt(2, 0), tilt(2, 1), tilt(1, 1), tilt(1, 2), tilt(0, 2),  // 0..5
                 tilt(2, 1), tilt(0, 2), tilt(0.5f, 1),                                   // 6..8
                 tilt(1, 0), tilt(1, 1)},                                                 // 9..10
                {0, 1, 2, 3, 4, 5, /**/ 0, 6, 7, 8, /**/ 0, 9, 1, 10, /**/ 5, 4, 3, 2, 1, 0}, {0, 6, 10, 14, 20});
  std::vector<Vec3> n(4);
  const nk::Diagnostics d = nk::face_normals(m.view(), n);
  expect_direction(n[0], {0, -0.8, 0.6}, 1e-6, "L hexagon");
  expect_direction(n[1], {0, -0.8, 0.6}, 1e-6, "dart");
  expect_direction(n[2], {0, -0.8, 0.6}, 1e-6, "collinear start");
  expect_direction(n[3], {0, 0.8, -0.6}, 1e-6, "reversed L");
  EXPECT_EQ(d.degenerate_faces, 0u);
}

TEST(FaceNormals, ZeroAreaFacesAreZeroAndCounted) {
  // Triangle with a repeated index, triangle with exactly collinear corners, a bow-tie quad whose
  // two lobes cancel (Newell sum exactly 0), a quad on a line; one good triangle among them.
  const Mesh m =
      make_mesh({{0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}},
                {0, 0, 1, /**/ 0, 1, 2, /**/ 0, 3, 1, 4, /**/ 0, 1, 5, 2, /**/ 0, 1, 3}, {0, 3, 6, 10, 14, 17});
  std::vector<Vec3> n(5, Vec3{9, 9, 9});
  const nk::Diagnostics d = nk::face_normals(m.view(), n);
  for (int f = 0; f < 4; ++f) EXPECT_EQ(n[f], (Vec3{0, 0, 0})) << "face " << f;
  EXPECT_EQ(n[4], (Vec3{0, 0, 1}));
  EXPECT_EQ(d.degenerate_faces, 4u);
  EXPECT_EQ(d.isolated_vertices, 0u);
  EXPECT_EQ(d.cancelled_vertices, 0u);
}

TEST(FaceNormals, TriangleMeshesGiveThePolygonPathsBits) {
  // Triangle meshes take a batched path (64 faces at a time, normalised in SIMD); the same faces
  // given face offsets take the per-face polygon path. Bitwise the same, +0 included: besides
  // 1280 sphere faces (batches of 64, and a last partial one), a repeated index, collinear
  // corners, and a face whose cross product (x about -4e-33 after the mesh's scale) squares to
  // zero in float, so its length is 0 and its normal must be +0, not -0.
  Mesh m = nk::icosphere(3);
  const std::uint32_t base = std::uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {{2, 0, 0}, {3, 0, 0}, {4, 0, 0}, {2, 1e-15f, 0}, {2, 0, 1e-15f}});
  m.indices.insert(m.indices.end(), {base, base, base + 1, base, base + 1, base + 2, base, base + 4, base + 3});
  Mesh polygons = m;
  for (std::uint32_t c = 0; c <= polygons.indices.size(); c += 3) polygons.face_offsets.push_back(c);
  std::vector<Vec3> triangles_out(m.face_count()), polygons_out(m.face_count());
  const nk::Diagnostics t = nk::face_normals(m.view(), triangles_out);
  const nk::Diagnostics p = nk::face_normals(polygons.view(), polygons_out);
  EXPECT_EQ(nk::reference::first_difference(triangles_out, polygons_out), triangles_out.size());
  EXPECT_EQ(t.degenerate_faces, 3u);
  EXPECT_EQ(p.degenerate_faces, 3u);
  EXPECT_EQ(std::signbit(triangles_out.back().x), false);
  EXPECT_EQ(triangles_out.back(), (Vec3{0, 0, 0}));
}

// ---- vertex normals: every vertex of one flat face has the face normal -------------------------

TEST(VertexNormals, SingleTriangleEveryWeighting) {
  const Mesh m = make_mesh({{1, 2, 3}, {4, -1, 2}, {0, 0, 5}}, {0, 1, 2});
  for (Weighting w : all_weightings) {
    std::vector<Vec3> n(3);
    const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
    for (std::size_t v = 0; v < 3; ++v) expect_direction(n[v], {-8, -5, -9}, 1e-6, label(w, v));
    EXPECT_EQ(d.total(), 0u) << weighting_label(w);
  }
}

TEST(VertexNormals, SinglePolygonsEveryWeighting) {
  // Convex trapezoid, L-shaped hexagon (reflex corner at vertex 3 must not flip its vertex
  // normal: every weight is non-negative), and the non-planar quad (Newell normal everywhere).
  const Mesh trapezoid = make_mesh({{0, 0, 0}, {2, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, 3}, {0, 4});
  const Mesh hexagon =
      make_mesh({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}}, {0, 1, 2, 3, 4, 5}, {0, 6});
  const Mesh warped = make_mesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0.5f}, {0, 1, 0}}, {0, 1, 2, 3}, {0, 4});
  for (Weighting w : all_weightings) {
    for (const auto& [m, expected, name] :
         {std::tuple{&trapezoid, D3{0, 0, 1}, "trapezoid"}, std::tuple{&hexagon, D3{0, 0, 1}, "L hexagon"},
          std::tuple{&warped, D3{-1, -1, 4}, "warped quad"}}) {
      const std::vector<Vec3> n = nk::vertex_normals(m->view(), with(w));
      ASSERT_EQ(n.size(), m->positions.size());
      for (std::size_t v = 0; v < n.size(); ++v)
        expect_direction(n[v], expected, 1e-6, std::string(name) + " " + label(w, v));
    }
  }
}

// ---- tetrahedron --------------------------------------------------------------------------------

TEST(VertexNormals, CornerTetrahedronEveryWeighting) {
  // Vertices O=(0,0,0), X=(1,0,0), Y=(0,1,0), Z=(0,0,1); faces outward: -z, -y, -x, slanted
  // (1,1,1)/sqrt3. At O three right isosceles corners (90 deg, legs 1, area 1/2): every weighting
  // gives (-1,-1,-1)/sqrt3. At X: two axis faces with a 45-degree corner (edges 1 and sqrt2, area
  // 1/2) and the equilateral slanted face (60 deg, edges sqrt2, area sqrt3/2). Weights (axis face,
  // slanted face):
  //   Uniform 1, 1       Angle pi/4, pi/3       Area 1/2, sqrt3/2  (sum exactly along +x)
  //   Max sin45/(1 sqrt2) = 1/2, sin60/2 = sqrt3/4  (sum (1,-1,-1)/4)
  //   InverseEdge 1/sqrt2, 1/2    InverseSqrtEdge 2^-1/4, 2^-1/2    AreaAngle pi/8, sqrt3 pi/6
  // Y and Z by symmetry.
  const Mesh m = make_mesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
  struct Pair {
    Weighting w;
    double axis, slanted;
  };
  const Pair weights[] = {{Weighting::Uniform, 1, 1},
                          {Weighting::Angle, pi / 4, pi / 3},
                          {Weighting::Area, 0.5, sqrt3 / 2},
                          {Weighting::Max, 0.5, sqrt3 / 4},
                          {Weighting::InverseEdgeLength, 1 / sqrt2, 0.5},
                          {Weighting::InverseSqrtEdgeLength, std::pow(2.0, -0.25), std::pow(2.0, -0.5)},
                          {Weighting::AreaAngle, pi / 8, sqrt3 * pi / 6}};
  for (const Pair& p : weights) {
    std::vector<Vec3> n(4);
    const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(p.w));
    EXPECT_EQ(d.total(), 0u);
    const D3 s = (p.slanted / sqrt3) * D3{1, 1, 1};
    expect_direction(n[0], {-1, -1, -1}, 1e-6, label(p.w, 0));
    expect_direction(n[1], s + p.axis * D3{0, -1, -1}, 1e-6, label(p.w, 1));
    expect_direction(n[2], s + p.axis * D3{-1, 0, -1}, 1e-6, label(p.w, 2));
    expect_direction(n[3], s + p.axis * D3{-1, -1, 0}, 1e-6, label(p.w, 3));
  }
  // The two closed forms worth seeing: Area gives +x exactly, Max (1,-1,-1)/sqrt3.
  expect_direction(nk::vertex_normals(m.view(), with(Weighting::Area))[1], {1, 0, 0}, 1e-6, "Area at X");
  expect_direction(nk::vertex_normals(m.view(), with(Weighting::Max))[1], {1, -1, -1}, 1e-6, "Max at X");
}

// ---- unit cube -----------------------------------------------------------------------------------

const D3 cube_face_normal[6] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}};

D3 corner_direction(std::size_t v) { return {(v & 1) ? 1.0 : -1.0, (v & 2) ? 1.0 : -1.0, (v & 4) ? 1.0 : -1.0}; }

TEST(VertexNormals, CubeQuadsEveryWeighting) {
  // Every corner of every quad is 90 degrees with unit edges and unit face area, so every
  // weighting gives the diagonal (+-1,+-1,+-1)/sqrt3; face normals are the axes.
  const Mesh m = nk::reference::cube_quads();
  const std::vector<Vec3> f = nk::face_normals(m.view());
  for (int i = 0; i < 6; ++i) expect_direction(f[i], cube_face_normal[i], 0, "face " + std::to_string(i));
  for (Weighting w : all_weightings) {
    const std::vector<Vec3> n = nk::vertex_normals(m.view(), with(w));
    for (std::size_t v = 0; v < 8; ++v) expect_direction(n[v], corner_direction(v), 1e-6, label(w, v));
  }
}

TEST(VertexNormals, CubeTrianglesEveryWeighting) {
  // Each square split into two right triangles (area 1/2). A cube corner on the split diagonal
  // of a square has two 45-degree corners there (edges 1 and sqrt2), otherwise one 90-degree
  // corner (edges 1, 1). Weight of the square's normal at the corner, for k = 1 or 2 triangles:
  //   Uniform k   Area k/2   Angle pi/2   Max 1 (k=2: 2 sin45/sqrt2 = 1)   AreaAngle pi/4
  //   InverseEdge 1 or sqrt2   InverseSqrtEdge 1 or 2^(3/4)
  const bool split_ac[6] = {true, false, false, true, true, false};
  const Mesh m = nk::reference::cube_triangles(split_ac);
  const Mesh quads = nk::reference::cube_quads();
  auto face_weight = [](Weighting w, int k) -> double {
    switch (w) {
      case Weighting::Uniform: return k;
      case Weighting::Area: return k / 2.0;
      case Weighting::Angle: return pi / 2;
      case Weighting::Max: return 1;
      case Weighting::InverseEdgeLength: return k == 1 ? 1 : sqrt2;
      case Weighting::InverseSqrtEdgeLength: return k == 1 ? 1 : std::pow(2.0, 0.75);
      case Weighting::AreaAngle: return pi / 4;
    }
    return 0;
  };
  int corners_off_diagonal = 0;
  for (Weighting w : all_weightings) {
    std::vector<Vec3> n(8);
    const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
    EXPECT_EQ(d.total(), 0u);
    for (std::uint32_t v = 0; v < 8; ++v) {
      D3 expected;
      for (int f = 0; f < 6; ++f) {
        const std::uint32_t* c = &quads.indices[4 * f];
        for (int i = 0; i < 4; ++i) {
          if (c[i] != v) continue;
          const bool on_diagonal = split_ac[f] ? (i == 0 || i == 2) : (i == 1 || i == 3);
          expected = expected + face_weight(w, on_diagonal ? 2 : 1) * cube_face_normal[f];
        }
      }
      if (nk::reference::angle_deg(expected, corner_direction(v)) > 1) ++corners_off_diagonal;
      expect_direction(n[v], expected, 1e-6, label(w, v));
    }
  }
  EXPECT_GT(corners_off_diagonal, 8);  // the expectation is not just the diagonal everywhere
}

// ---- polygons sharing a vertex with a triangle ---------------------------------------------------

TEST(VertexNormals, ConvexQuadCornerEveryWeighting) {
  // Trapezoid Q = (0,0,0) (2,0,0) (1,1,0) (0,1,0): normal +z, area 3/2. Its corner at the origin
  // uses its own edges (2,0,0) and (0,1,0): 90 degrees, lengths 2 and 1 (not a diagonal).
  // Triangle T = (2,0,0) (0,0,0) (1/2,-1,-1) across the edge: (-2,0,0) x (-3/2,-1,-1) = (0,-2,2),
  // normal (0,-1,1)/sqrt2, area sqrt2; at the origin edges (1/2,-1,-1) (length 3/2) and (2,0,0):
  // cos = 1/3, angle acos(1/3), sin = 2 sqrt2/3.
  // Weights at the origin (Q, T):
  //   Uniform 1, 1                 Angle pi/2, acos(1/3)       Area 3/2, sqrt2
  //   Max 1/2, (2sqrt2/3)/3        InverseEdge 1/2, 1/3        InverseSqrtEdge 1/sqrt2, 1/sqrt3
  //   AreaAngle 3pi/4, sqrt2 acos(1/3)
  // Area uses the face area 3/2, not the corner triangle's 1.
  const Mesh m =
      make_mesh({{0, 0, 0}, {2, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, -1, -1}}, {0, 1, 2, 3, 1, 0, 4}, {0, 4, 7});
  const double a = std::acos(1.0 / 3.0);
  struct Pair {
    Weighting w;
    double q, t;
  };
  const Pair weights[] = {{Weighting::Uniform, 1, 1},
                          {Weighting::Angle, pi / 2, a},
                          {Weighting::Area, 1.5, sqrt2},
                          {Weighting::Max, 0.5, 2 * sqrt2 / 9},
                          {Weighting::InverseEdgeLength, 0.5, 1.0 / 3},
                          {Weighting::InverseSqrtEdgeLength, 1 / sqrt2, 1 / sqrt3},
                          {Weighting::AreaAngle, 0.75 * pi, sqrt2 * a}};
  const D3 nq{0, 0, 1}, nt = (1 / sqrt2) * D3{0, -1, 1};
  for (const Pair& p : weights) {
    std::vector<Vec3> n(5);
    nk::vertex_normals(m.view(), n, with(p.w));
    expect_direction(n[0], p.q * nq + p.t * nt, 1e-6, label(p.w, 0));
    // Every other vertex against the double reference of the same definition.
    const auto ref = nk::reference::vertex_normals(m.view(), p.w);
    for (std::size_t v = 0; v < 5; ++v) expect_direction(n[v], ref.normals[v], 1e-6, label(p.w, v));
  }
}

TEST(VertexNormals, LHexagonReflexCornerEveryWeighting) {
  // L hexagon H = (0,0) (2,0) (2,1) (1,1) (1,2) (0,2) in z = 0: normal +z, area 3. At its reflex
  // vertex 3 = (1,1) the edges are (0,1) and (1,0): atan2 gives 90 degrees, the interior angle is
  // 270 = 3pi/2. Triangle T = (1,1,0) (2,1,0) (1.6,1.7,0.8) rises over the notch:
  // (1,0,0) x (0.6,0.7,0.8) = (0,-0.8,0.7), area sqrt(1.13)/2; at vertex 3 edges (1,0,0) and
  // (0.6,0.7,0.8), |.| = sqrt(1.49), angle atan2(sqrt(1.13), 0.6).
  // Weights at vertex 3 (H, T):
  //   Uniform 1, 1     Angle 3pi/2, beta     Area 3, sqrt(1.13)/2     AreaAngle 9pi/2, beta sqrt(1.13)/2
  //   InverseEdge 1, 1/sqrt(1.49)     InverseSqrtEdge 1, 1.49^-1/4
  //   Max |e1 x e2|/(|e1|^2|e2|^2) = 1 for H (non-negative, see SinglePolygonsEveryWeighting),
  //       sqrt(1.13)/1.49 for T.
  const Mesh m = make_mesh({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}, {1.6f, 1.7f, 0.8f}},
                           {0, 1, 2, 3, 4, 5, 3, 2, 6}, {0, 6, 9});
  // Use the float-rounded apex in the closed forms, so only nk's rounding is measured.
  const D3 apex = nk::reference::to_d(m.positions[6]) - D3{1, 1, 0};
  const D3 ct = nk::reference::cross(D3{1, 0, 0}, apex);
  const double st = nk::reference::length(ct), lt = nk::reference::length(apex);
  const double beta = std::atan2(st, apex.x), area_t = st / 2;
  struct Pair {
    Weighting w;
    double h, t;
  };
  const Pair weights[] = {{Weighting::Uniform, 1, 1},
                          {Weighting::Angle, 1.5 * pi, beta},
                          {Weighting::Area, 3, area_t},
                          {Weighting::Max, 1, st / (lt * lt)},
                          {Weighting::InverseEdgeLength, 1, 1 / lt},
                          {Weighting::InverseSqrtEdgeLength, 1, 1 / std::sqrt(lt)},
                          {Weighting::AreaAngle, 4.5 * pi, beta * area_t}};
  const D3 nh{0, 0, 1}, nt = nk::reference::normalized(ct);
  for (const Pair& p : weights) {
    std::vector<Vec3> n(7);
    nk::vertex_normals(m.view(), n, with(p.w));
    expect_direction(n[3], p.h * nh + p.t * nt, 1e-6, label(p.w, 3));
    const auto ref = nk::reference::vertex_normals(m.view(), p.w);
    for (std::size_t v = 0; v < 7; ++v) expect_direction(n[v], ref.normals[v], 1e-6, label(p.w, v));
  }
  // The reflex angle matters: with 90 instead of 270 degrees the Angle normal would differ by
  // several degrees.
  const D3 wrong = (0.5 * pi) * nh + beta * nt, right = (1.5 * pi) * nh + beta * nt;
  EXPECT_GT(nk::reference::angle_deg(wrong, right), 5.0);
}

// ---- an irregular fan where the seven weightings all disagree ------------------------------------

TEST(VertexNormals, AsymmetricFanEveryWeighting) {
  // Centre vertex 0 with a closed ring of six neighbours at irregular azimuths, distances and
  // heights: face angles, areas and edge lengths all differ, so each weighting gives its own normal.
  const Mesh m = make_mesh({{0, 0, 0.1f},
                            {1.0f, 0.0f, 0.0f},
                            {0.3f, 0.8f, 0.35f},
                            {-0.4f, 1.9f, -0.2f},
                            {-1.2f, -0.1f, 0.25f},
                            {-0.2f, -0.6f, -0.1f},
                            {0.9f, -1.5f, 0.5f}},
                           {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5, 0, 5, 6, 0, 6, 1});
  std::vector<D3> centre;
  for (Weighting w : all_weightings) {
    const auto ref = nk::reference::vertex_normals(m.view(), w);
    std::vector<Vec3> n(7);
    const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
    EXPECT_EQ(d.total(), 0u);
    for (std::size_t v = 0; v < 7; ++v) expect_direction(n[v], ref.normals[v], 1e-6, label(w, v));
    centre.push_back(ref.normals[0]);
  }
  // The fan discriminates: at the centre every pair of weightings is more than 0.5 degrees apart.
  for (std::size_t i = 0; i < centre.size(); ++i)
    for (std::size_t j = i + 1; j < centre.size(); ++j)
      EXPECT_GT(nk::reference::angle_deg(centre[i], centre[j]), 0.5)
          << weighting_label(all_weightings[i]) << " vs " << weighting_label(all_weightings[j]);
}

TEST(VertexNormals, WarpedPolygonMeshMatchesReference) {
  // A 6 x 6 grid of non-planar quads (random heights), with every fourth quad merged with its
  // right neighbour into a hexagon and one L-shaped (concave) hexagon in a flat corner: each
  // corner uses its own polygon's two edges and Newell normal; checked against the double
  // reference of that definition for every weighting.
  std::mt19937_64 random(17);
  std::uniform_real_distribution<double> height(-0.25, 0.25);
  Mesh m;
  const int n = 6;
  auto id = [](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.push_back(
          {float(i), float(j) + 0.1f * float(i % 3), (i <= 2 && j <= 2) ? 0.0f : float(height(random))});
  m.face_offsets = {0};
  auto add = [&m](std::initializer_list<std::uint32_t> face) {
    m.indices.insert(m.indices.end(), face);
    m.face_offsets.push_back(std::uint32_t(m.indices.size()));
  };
  // The flat 2 x 2 corner as an L hexagon plus the quad in its notch.
  add({id(0, 0), id(2, 0), id(2, 1), id(1, 1), id(1, 2), id(0, 2)});
  add({id(1, 1), id(2, 1), id(2, 2), id(1, 2)});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (i < 2 && j < 2) continue;
      if ((i + 2 * j) % 4 == 0 && i + 1 < n && !(i + 1 < 2 && j < 2)) {
        add({id(i, j), id(i + 1, j), id(i + 2, j), id(i + 2, j + 1), id(i + 1, j + 1), id(i, j + 1)});
        ++i;
        continue;
      }
      add({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  nk::validate(m.view());
  for (Weighting w : all_weightings) {
    const auto ref = nk::reference::vertex_normals(m.view(), w);
    std::vector<Vec3> out(m.positions.size());
    const nk::Diagnostics d = nk::vertex_normals(m.view(), out, with(w));
    // The grid points (1,0) and (0,1) lie on the hexagon's sides but are not its corners: unused.
    EXPECT_EQ(d.isolated_vertices, 2u);
    EXPECT_EQ(out[id(1, 0)], (Vec3{0, 0, 0}));
    EXPECT_EQ(d.degenerate_faces + d.cancelled_vertices, 0u);
    for (std::size_t v = 0; v < out.size(); ++v) expect_direction(out[v], ref.normals[v], 1e-6, label(w, v));
  }
  const std::vector<Vec3> faces = nk::face_normals(m.view());
  for (std::size_t f = 0; f < faces.size(); ++f)
    expect_direction(faces[f], nk::reference::face_normal(m.view(), f), 1e-6, "face " + std::to_string(f));
}

TEST(VertexNormals, DefaultIsAngleAndOverloadsAgree) {
  EXPECT_EQ(NormalOptions{}.weighting, Weighting::Angle);
  EXPECT_FALSE(NormalOptions{}.weld);
  EXPECT_FALSE(NormalOptions{}.strict);
  const bool split_ac[6] = {true, true, false, true, false, false};
  const Mesh m = nk::reference::cube_triangles(split_ac);
  std::vector<Vec3> span_out(8);
  nk::vertex_normals(m.view(), span_out);
  EXPECT_EQ(nk::vertex_normals(m.view()), span_out);
  EXPECT_EQ(nk::vertex_normals(m.view(), with(Weighting::Angle)), span_out);
  for (std::size_t v = 0; v < 8; ++v)
    expect_direction(span_out[v], corner_direction(v), 1e-6, label(Weighting::Angle, v));
}

}  // namespace

// Vertex normals against surfaces whose true normal is known in closed form.
//
//  - Icospheres and icospheres jittered along the sphere: every vertex is on the unit sphere,
//    so the true normal at p is p/|p|. Each weighting has its own discretisation error; the
//    bounds below were measured (double reference of the same definition, and nk) and are set
//    about 10% above, so a change of definition or a loss of precision shows. The error must
//    also shrink with subdivision (first order: about halving per level).
//  - Max's weighting is exact when the one-ring lies on a sphere through the vertex (Max 1999).
//  - Angle weighting does not depend on how the faces around a vertex are triangulated
//    (Thuermer & Wuethrich 1998); Uniform and Area do: at a cube corner whose three squares
//    contribute 2, 1 and 1 triangles, the Uniform normal is (2,1,1)/sqrt6, 19.47 degrees
//    (acos(2 sqrt2 / 3)) from the true diagonal.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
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

NormalOptions with(Weighting w) {
  NormalOptions options;
  options.weighting = w;
  return options;
}

struct SphereError {
  double max = 0, mean = 0;
};

// Angle (degrees) between nk's vertex normal and p/|p| (in double, on the stored float p).
SphereError sphere_error(const Mesh& m, Weighting w) {
  std::vector<Vec3> n(m.positions.size());
  const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
  EXPECT_EQ(d.total(), 0u) << weighting_label(w);
  SphereError e;
  for (std::size_t v = 0; v < n.size(); ++v) {
    const double a = nk::reference::angle_deg(n[v], nk::reference::normalized(nk::reference::to_d(m.positions[v])));
    e.max = std::max(e.max, a);
    e.mean += a;
  }
  e.mean /= double(n.size());
  return e;
}

double edge_length(const Mesh& m) {
  return nk::reference::length(nk::reference::to_d(m.positions[m.indices[0]]) -
                               nk::reference::to_d(m.positions[m.indices[1]]));
}

// Maximum error in degrees for subdivision levels 3, 4, 5, in all_weightings order
// (Uniform, Angle, Area, Max, InverseEdgeLength, InverseSqrtEdgeLength, AreaAngle).
// Bounds are about 10% above the measured maximum (nk and the double reference agree to 1e-5
// degrees); Max's error is float rounding of positions that are not exactly on the sphere.
// Icosphere, measured max error (deg):
//   s=3: .474 .299 .677 1.2e-5 .242 .359 .606
//   s=4: .249 .149 .338 2.3e-5 .127 .188 .304
//   s=5: .126 .0747 .169 4.9e-5 .0642 .0953 .152
const double icosphere_bound[3][7] = {{0.52, 0.33, 0.75, 3e-5, 0.27, 0.40, 0.67},
                                      {0.28, 0.17, 0.38, 4e-5, 0.14, 0.21, 0.34},
                                      {0.14, 0.083, 0.19, 8e-5, 0.071, 0.105, 0.17}};

TEST(SphereAccuracy, IcosphereErrorBoundsShrinkWithSubdivision) {
  double previous[7] = {};
  for (int s = 3; s <= 5; ++s) {
    const Mesh m = nk::icosphere(s);
    for (std::size_t i = 0; i < std::size(all_weightings); ++i) {
      const Weighting w = all_weightings[i];
      const SphereError e = sphere_error(m, w);
      EXPECT_LT(e.max, icosphere_bound[s - 3][i]) << weighting_label(w) << " s=" << s;
      // Two-sided: this is the definition's own discretisation error, so a much smaller one
      // means a different definition is being computed.
      if (w != Weighting::Max) {
        EXPECT_GT(e.max, 0.85 * icosphere_bound[s - 3][i]) << weighting_label(w) << " s=" << s;
      }
      EXPECT_LT(e.mean, e.max + 1e-12);
      if (w != Weighting::Max && s > 3) {
        EXPECT_LT(e.max, 0.6 * previous[i]) << weighting_label(w) << " s=" << s << " does not converge";
      }
      previous[i] = e.max;
    }
  }
}

// Jittered icosphere (each vertex moved along the sphere by up to a quarter edge, seed 42+s),
// measured max error (deg):
//   s=3: 2.44 1.58 3.57 2.0e-5 .741 1.49 3.07
//   s=4: 1.08 .784 1.72 4.8e-5 .336 .634 1.57
//   s=5: .616 .426 .977 1.0e-4 .170 .366 .836
const double jitter_bound[3][7] = {{2.7, 1.75, 3.95, 4e-5, 0.82, 1.65, 3.4},
                                   {1.2, 0.87, 1.9, 8e-5, 0.37, 0.70, 1.73},
                                   {0.68, 0.47, 1.08, 1.5e-4, 0.19, 0.41, 0.92}};

TEST(SphereAccuracy, JitteredSphereErrorBoundsAndMaxIsExact) {
  double previous[7] = {};
  for (int s = 3; s <= 5; ++s) {
    const Mesh ico = nk::icosphere(s);
    const Mesh m = nk::reference::jitter_on_sphere(ico, 0.25 * edge_length(ico), 42 + std::uint64_t(s));
    for (std::size_t i = 0; i < std::size(all_weightings); ++i) {
      const Weighting w = all_weightings[i];
      const SphereError e = sphere_error(m, w);
      EXPECT_LT(e.max, jitter_bound[s - 3][i]) << weighting_label(w) << " s=" << s;
      if (w != Weighting::Max) {
        EXPECT_GT(e.max, 0.85 * jitter_bound[s - 3][i]) << weighting_label(w) << " s=" << s;
      }
      if (w != Weighting::Max && s > 3) {
        EXPECT_LT(e.max, 0.65 * previous[i]) << weighting_label(w) << " s=" << s << " does not converge";
      }
      previous[i] = e.max;
      // The jitter makes the rings irregular: every weighting but Max is visibly off.
      if (w != Weighting::Max) {
        EXPECT_GT(e.max, 0.1) << weighting_label(w) << " s=" << s;
      }
    }
  }
}

// One vertex on the unit sphere with an irregular ring of k neighbours, also on the sphere, at
// irregular azimuths and geodesic distances 0.15..0.45 rad: a closed fan of k triangles.
Mesh spherical_fan(int k, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const D3 c = nk::reference::sphere_point(0.9, 0.4);
  const D3 t1 = nk::reference::normalized(nk::reference::cross(c, D3{0, 0, 1}));
  const D3 t2 = nk::reference::cross(c, t1);
  Mesh m;
  m.positions.push_back(nk::reference::to_f(c));
  double azimuth = 0;
  for (int i = 0; i < k; ++i) {
    const double d = 0.15 + 0.3 * u(random);
    const D3 dir = std::cos(azimuth) * t1 + std::sin(azimuth) * t2;
    m.positions.push_back(nk::reference::to_f(std::cos(d) * c + std::sin(d) * dir));
    azimuth += 2 * std::numbers::pi / k * (0.55 + 0.9 * u(random));
    if (i == k - 2) azimuth = std::min(azimuth, 2 * std::numbers::pi - 0.3);
  }
  for (int i = 0; i < k; ++i)
    m.indices.insert(m.indices.end(), {0u, std::uint32_t(1 + i), std::uint32_t(1 + (i + 1) % k)});
  return m;
}

TEST(SphereAccuracy, MaxIsExactWhenTheRingLiesOnASphere) {
  for (int k = 5; k <= 7; ++k) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const Mesh m = spherical_fan(k, seed * 97 + std::uint64_t(k));
      const D3 truth = nk::reference::normalized(nk::reference::to_d(m.positions[0]));
      // Orientation sanity: the fan faces outwards.
      ASSERT_GT(nk::reference::dot(nk::reference::face_normal(m.view(), 0), truth), 0.9);
      const Vec3 max = nk::vertex_normals(m.view(), with(Weighting::Max))[0];
      EXPECT_LT(nk::reference::angle_deg(max, truth), 1e-4) << "k=" << k << " seed=" << seed;
      // The ring is irregular enough that the other weightings miss by far more.
      for (Weighting w : {Weighting::Uniform, Weighting::Area, Weighting::InverseSqrtEdgeLength}) {
        const Vec3 other = nk::vertex_normals(m.view(), with(w))[0];
        EXPECT_GT(nk::reference::angle_deg(other, truth), 0.05) << weighting_label(w) << " k=" << k << " seed=" << seed;
      }
    }
  }
}

// ---- triangulation (in)dependence at a cube corner ------------------------------------------------

// Unit cube as triangles with per-square diagonals; quad order as in cube_quads():
// -z, +z, -y, +y, -x, +x. Vertex 7 = (1,1,1) is corner c (index 2) of the +z, +y and +x squares,
// so split_ac on those squares puts two triangles at vertex 7.
Mesh cube(bool mz, bool pz, bool my, bool py, bool mx, bool px) {
  const bool split[6] = {mz, pz, my, py, mx, px};
  return nk::reference::cube_triangles(split);
}

// The same cube with the +x square (1,3,7,5) replaced by a fan of four triangles around its
// centre (1, 1/2, 1/2): vertex 7 then has two 45-degree triangles of area 1/4 on +x.
Mesh cube_with_centre_on_px(bool mz, bool pz, bool my, bool py, bool mx) {
  Mesh m = cube(mz, pz, my, py, mx, true);
  m.indices.resize(m.indices.size() - 6);
  const std::uint32_t centre = std::uint32_t(m.positions.size());
  m.positions.push_back({1, 0.5f, 0.5f});
  const std::uint32_t ring[4] = {1, 3, 7, 5};
  for (int i = 0; i < 4; ++i) m.indices.insert(m.indices.end(), {centre, ring[i], ring[(i + 1) % 4]});
  return m;
}

TEST(TriangulationIndependence, AngleIsUnchangedAtACubeCornerUniformAndAreaAreNot) {
  const double diagonal_deviation = std::acos(2 * std::sqrt(2.0) / 3) * 180 / std::numbers::pi;  // 19.4712
  const D3 diagonal{1, 1, 1};
  // Vertex 7 has (on +x, +y, +z): a: 1,1,1 triangles; b: 2,1,1; c: 1,2,1; d: 2,1,1 via the centre
  // fan on +x (areas 1/4 + 1/4 there); quads: one corner per square.
  const Mesh a = cube(false, false, true, false, false, false);
  const Mesh b = cube(false, false, true, false, false, true);
  const Mesh c = cube(false, false, true, true, false, false);
  const Mesh d = cube_with_centre_on_px(false, false, true, false, false);
  const Mesh q = nk::reference::cube_quads();

  auto at7 = [](const Mesh& m, Weighting w) { return nk::vertex_normals(m.view(), with(w))[7]; };
  for (const Mesh* m : {&a, &b, &c, &d, &q}) {
    EXPECT_LT(nk::reference::angle_deg(at7(*m, Weighting::Angle), diagonal), 1e-4);
    EXPECT_LT(nk::test::angle_degrees(at7(*m, Weighting::Angle), at7(a, Weighting::Angle)), 1e-4);
  }
  // Uniform: (1,1,1) -> exact, (2,1,1) -> 19.47 degrees off the diagonal, and between b and c
  // (2,1,1) vs (1,2,1): acos(5/6) = 33.56 degrees.
  EXPECT_LT(nk::reference::angle_deg(at7(a, Weighting::Uniform), diagonal), 1e-4);
  EXPECT_NEAR(nk::reference::angle_deg(at7(b, Weighting::Uniform), diagonal), diagonal_deviation, 0.01);
  EXPECT_NEAR(nk::reference::angle_deg(at7(d, Weighting::Uniform), diagonal), diagonal_deviation, 0.01);
  EXPECT_NEAR(nk::test::angle_degrees(at7(a, Weighting::Uniform), at7(b, Weighting::Uniform)), diagonal_deviation,
              0.01);
  EXPECT_NEAR(nk::test::angle_degrees(at7(b, Weighting::Uniform), at7(c, Weighting::Uniform)),
              std::acos(5.0 / 6.0) * 180 / std::numbers::pi, 0.01);
  EXPECT_NEAR(nk::reference::angle_deg(at7(b, Weighting::Uniform), D3{2, 1, 1}), 0, 1e-4);
  // Area: two triangles of area 1/2 on +x weigh (1, 1/2, 1/2): also 19.47 degrees; the centre
  // fan keeps the total area 1/2 per square at the corner, so Area is right again there.
  EXPECT_NEAR(nk::reference::angle_deg(at7(b, Weighting::Area), diagonal), diagonal_deviation, 0.01);
  EXPECT_LT(nk::reference::angle_deg(at7(d, Weighting::Area), diagonal), 1e-4);
  // AreaAngle and Max are also independent of the diagonals (pi/4 and 1 per square), though not
  // of the added centre vertex (there the +x square weighs pi/8 and 2).
  for (const Mesh* m : {&a, &b, &c}) {
    EXPECT_LT(nk::reference::angle_deg(at7(*m, Weighting::AreaAngle), diagonal), 1e-4);
    EXPECT_LT(nk::reference::angle_deg(at7(*m, Weighting::Max), diagonal), 1e-4);
  }
  EXPECT_GT(nk::reference::angle_deg(at7(d, Weighting::Max), diagonal), 10.0);
  EXPECT_GT(nk::reference::angle_deg(at7(d, Weighting::AreaAngle), diagonal), 10.0);
}

}  // namespace

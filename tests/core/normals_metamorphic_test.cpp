// Metamorphic relations: transformations of the input with a known effect on the normals.
//
// Rotation rotates them; uniform scale and translation leave them unchanged (up to the rounding
// of the transformed float positions, or exactly when the transformed positions are exact);
// renumbering vertices changes nothing at all; reordering faces changes only the order of sums;
// flipping the winding negates them exactly; the thread count changes nothing at all; a welded
// soup is the indexed mesh; a Topology reused for new positions gives what a fresh call gives.
//
// FlippedWindingNegatesTriangleNormalsExactly also guards the build: with -march=native, g++
// contracts a*b - c*d into fma(a, b, -c*d) by default, which is not antisymmetric, and the flip
// then negated only within 1-2 ulps (60% of the faces of a jittered icosphere(4), max 1.8e-7)
// until -ffp-contract=off was added to CMakeLists.txt.
#include <gtest/gtest.h>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "normalkit/generate.hpp"
#include "normalkit/huge_pages.hpp"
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
using nk::reference::first_difference;
using nk::reference::permute_vertices;
using nk::reference::random_permutation;
using nk::reference::weighting_label;

NormalOptions with(Weighting w) {
  NormalOptions options;
  options.weighting = w;
  return options;
}

double max_angle(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, nk::test::angle_degrees(a[i], b[i]));
  return m;
}

double max_component_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    m = std::max(
        {m, std::abs(double(a[i].x) - b[i].x), std::abs(double(a[i].y) - b[i].y), std::abs(double(a[i].z) - b[i].z)});
  return m;
}

// A closed, irregular, non-spherical triangle mesh: jittered icosphere(4) with bumps.
Mesh bumpy_triangles() {
  const Mesh ico = nk::icosphere(4);
  Mesh m = nk::reference::jitter_on_sphere(ico, 0.02, 5);
  for (Vec3& p : m.positions) {
    const double r = 1 + 0.15 * std::sin(3 * p.x) * std::cos(2 * p.y) + 0.05 * std::sin(5 * p.z);
    p = nk::reference::to_f(r * nk::reference::to_d(p));
  }
  return m;
}

// A height field of n x n non-planar quads over a jittered grid, every third quad split into two
// triangles: a mixed polygon mesh.
Mesh bumpy_polygons(int n, std::uint64_t seed = 3) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Mesh m;
  const double h = 2.0 / n;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -1 + h * (i + u(random)), y = -1 + h * (j + u(random));
      m.positions.push_back(nk::reference::to_f({x, y, 0.3 * std::sin(2 * x) * std::cos(3 * y) + 0.2 * x * y}));
    }
  m.face_offsets.push_back(0);
  auto id = [n](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const std::uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 3 == 0) {
        m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
        m.face_offsets.push_back(std::uint32_t(m.indices.size() - 3));
      } else {
        m.indices.insert(m.indices.end(), {a, b, c, d});
      }
      m.face_offsets.push_back(std::uint32_t(m.indices.size()));
    }
  return m;
}

// Positions rounded to multiples of 2^-12, so that adding integers up to 1024 is exact in float.
Mesh snapped(Mesh m) {
  for (Vec3& p : m.positions) {
    p.x = std::ldexp(std::round(std::ldexp(p.x, 12)), -12);
    p.y = std::ldexp(std::round(std::ldexp(p.y, 12)), -12);
    p.z = std::ldexp(std::round(std::ldexp(p.z, 12)), -12);
  }
  return m;
}

struct Rotation {
  double r[3][3];
  D3 operator()(D3 v) const {
    return {r[0][0] * v.x + r[0][1] * v.y + r[0][2] * v.z, r[1][0] * v.x + r[1][1] * v.y + r[1][2] * v.z,
            r[2][0] * v.x + r[2][1] * v.y + r[2][2] * v.z};
  }
};

Rotation rotation(D3 axis, double angle) {
  const D3 k = nk::reference::normalized(axis);
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  return {{{t * k.x * k.x + c, t * k.x * k.y - s * k.z, t * k.x * k.z + s * k.y},
           {t * k.x * k.y + s * k.z, t * k.y * k.y + c, t * k.y * k.z - s * k.x},
           {t * k.x * k.z - s * k.y, t * k.y * k.z + s * k.x, t * k.z * k.z + c}}};
}

// ---- rotation, scale, translation ----------------------------------------------------------------

TEST(Metamorphic, RotationRotatesNormals) {
  // Tolerance: the rotated positions are rounded to float, which moves each normal by about
  // 1e-7 / (edge length ~0.05) rad; measured max 7.7e-5 deg.
  const Rotation rot = rotation({1, 2, 3}, 0.7);
  for (const Mesh& m : {bumpy_triangles(), bumpy_polygons(24)}) {
    Mesh r = m;
    for (Vec3& p : r.positions) p = nk::reference::to_f(rot(nk::reference::to_d(p)));
    for (Weighting w : all_weightings) {
      const std::vector<Vec3> n = nk::vertex_normals(m.view(), with(w)), nr = nk::vertex_normals(r.view(), with(w));
      std::vector<Vec3> rotated(n.size());
      for (std::size_t v = 0; v < n.size(); ++v) rotated[v] = nk::reference::to_f(rot(nk::reference::to_d(n[v])));
      EXPECT_LT(max_angle(nr, rotated), 3e-4) << weighting_label(w);
    }
    const std::vector<Vec3> f = nk::face_normals(m.view()), fr = nk::face_normals(r.view());
    std::vector<Vec3> rotated(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) rotated[i] = nk::reference::to_f(rot(nk::reference::to_d(f[i])));
    EXPECT_LT(max_angle(fr, rotated), 3e-4);
  }
}

TEST(Metamorphic, UniformScaleLeavesNormalsUnchanged) {
  for (const Mesh& m : {bumpy_triangles(), bumpy_polygons(24)}) {
    for (double s : {std::ldexp(1.0, 7), std::ldexp(1.0, -9), 0.37, 1000.0, 1e-3}) {
      Mesh scaled = m;
      for (Vec3& p : scaled.positions) p = nk::reference::to_f(s * nk::reference::to_d(p));
      // Powers of two scale exactly: only nk's own arithmetic may differ (measured: bitwise
      // equal); other factors round the positions (measured max 8.5e-5 deg).
      const double tolerance = (s == std::ldexp(1.0, 7) || s == std::ldexp(1.0, -9)) ? 1e-5 : 3e-4;
      for (Weighting w : all_weightings) {
        std::vector<Vec3> n(m.positions.size()), ns(m.positions.size());
        const nk::Diagnostics d = nk::vertex_normals(m.view(), n, with(w));
        const nk::Diagnostics ds = nk::vertex_normals(scaled.view(), ns, with(w));
        EXPECT_LT(max_angle(n, ns), tolerance) << weighting_label(w) << " scale " << s;
        EXPECT_EQ(d.total(), ds.total());
      }
    }
  }
}

TEST(Metamorphic, TranslationLeavesNormalsUnchanged) {
  // On positions that translate exactly (multiples of 2^-12 moved by integers up to 1000), the
  // edge vectors are bitwise the same, so normals computed from edge vectors are unchanged
  // (measured: exactly); computing from absolute coordinates far from the origin (naive Newell
  // sums, for example) loses about 0.1 degree here.
  for (const Mesh& m : {snapped(bumpy_triangles()), snapped(bumpy_polygons(24))}) {
    for (D3 t : {D3{1000, -700, 300}, D3{-3, 5, 17}}) {
      Mesh moved = m;
      for (Vec3& p : moved.positions) p = nk::reference::to_f(nk::reference::to_d(p) + t);
      for (std::size_t v = 0; v < m.positions.size(); ++v)
        ASSERT_EQ(double(moved.positions[v].x) - t.x, double(m.positions[v].x)) << "translation not exact";
      for (Weighting w : all_weightings) {
        EXPECT_LT(max_angle(nk::vertex_normals(m.view(), with(w)), nk::vertex_normals(moved.view(), with(w))), 1e-4)
            << weighting_label(w) << " by " << t.x << "," << t.y << "," << t.z;
      }
      EXPECT_LT(max_angle(nk::face_normals(m.view()), nk::face_normals(moved.view())), 1e-4);
    }
  }
}

// ---- renumbering ----------------------------------------------------------------------------------

TEST(Metamorphic, VertexPermutationGivesTheSameNormalsBitwise) {
  // Each vertex still sums the same corners in the same (ascending corner) order.
  for (const Mesh& m : {bumpy_triangles(), bumpy_polygons(24)}) {
    const std::vector<std::uint32_t> new_of_old = random_permutation(m.positions.size(), 11);
    const Mesh p = permute_vertices(m, new_of_old);
    for (Weighting w : all_weightings) {
      const std::vector<Vec3> n = nk::vertex_normals(m.view(), with(w)), np = nk::vertex_normals(p.view(), with(w));
      std::vector<Vec3> mapped(n.size());
      for (std::size_t v = 0; v < n.size(); ++v) mapped[v] = np[new_of_old[v]];
      EXPECT_EQ(first_difference(n, mapped), n.size()) << weighting_label(w);
    }
  }
}

TEST(Metamorphic, FaceAndCornerPermutationGiveTheSameNormals) {
  // Reordering faces, and rotating the corners within each face, changes the order of the sums
  // and the corner a triangle's cross product starts from: equal within rounding (1e-5;
  // measured 2.4e-7).
  for (const Mesh& m : {bumpy_triangles(), bumpy_polygons(24)}) {
    const nk::MeshView view = m.view();
    const std::vector<std::uint32_t> order = random_permutation(view.face_count(), 13);
    Mesh p = m;
    p.indices.clear();
    if (!m.face_offsets.empty()) p.face_offsets = {0};
    std::vector<std::uint32_t> face_of_new(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      const std::size_t f = order[k];
      const std::size_t b = view.face_begin(f), size = view.face_size(f), shift = k % size;
      for (std::size_t i = 0; i < size; ++i) p.indices.push_back(m.indices[b + (i + shift) % size]);
      if (!m.face_offsets.empty()) p.face_offsets.push_back(std::uint32_t(p.indices.size()));
      face_of_new[k] = std::uint32_t(f);
    }
    for (Weighting w : all_weightings) {
      EXPECT_LT(max_component_difference(nk::vertex_normals(m.view(), with(w)), nk::vertex_normals(p.view(), with(w))),
                1e-5)
          << weighting_label(w);
    }
    const std::vector<Vec3> f = nk::face_normals(m.view()), fp = nk::face_normals(p.view());
    std::vector<Vec3> mapped(f.size());
    for (std::size_t k = 0; k < f.size(); ++k) mapped[k] = f[face_of_new[k]];
    EXPECT_LT(max_component_difference(fp, mapped), 1e-5);
  }
}

// How many entries of `flipped` are not exactly -original, and the largest component difference.
struct Negation {
  std::size_t inexact = 0;
  double max_difference = 0;
};
Negation compare_negated(const std::vector<Vec3>& original, const std::vector<Vec3>& flipped) {
  Negation r;
  for (std::size_t i = 0; i < original.size(); ++i) {
    const Vec3 negated{-original[i].x, -original[i].y, -original[i].z};
    if (!(flipped[i] == negated)) ++r.inexact;
    r.max_difference =
        std::max({r.max_difference, std::abs(double(flipped[i].x) - negated.x),
                  std::abs(double(flipped[i].y) - negated.y), std::abs(double(flipped[i].z) - negated.z)});
  }
  return r;
}

TEST(Metamorphic, FlippedWindingNegatesNormalsWithinRounding) {
  const Mesh t = bumpy_triangles();
  Mesh tf = t;
  for (std::size_t c = 0; c < tf.indices.size(); c += 3) std::swap(tf.indices[c + 1], tf.indices[c + 2]);
  const Mesh p = bumpy_polygons(24);
  Mesh pf = p;
  for (std::size_t f = 0; f + 1 < p.face_offsets.size(); ++f)
    std::reverse(pf.indices.begin() + p.face_offsets[f] + 1, pf.indices.begin() + p.face_offsets[f + 1]);
  for (const auto& [m, flipped] : {std::pair{&t, &tf}, std::pair{&p, &pf}}) {
    for (Weighting w : all_weightings) {
      const Negation r =
          compare_negated(nk::vertex_normals(m->view(), with(w)), nk::vertex_normals(flipped->view(), with(w)));
      EXPECT_LT(r.max_difference, 1e-6) << weighting_label(w);
    }
    EXPECT_LT(compare_negated(nk::face_normals(m->view()), nk::face_normals(flipped->view())).max_difference, 1e-6);
  }
}

TEST(Metamorphic, FlippedWindingNegatesTriangleNormalsExactly) {
  // Triangles (a,b,c) -> (a,c,b): the same two edge vectors from a, swapped, so the cross
  // product, its length and every corner weight are bitwise the same up to sign, and IEEE
  // rounding is symmetric: the normals must be exactly negated (-0 == +0 here).
  const Mesh t = bumpy_triangles();
  Mesh tf = t;
  for (std::size_t c = 0; c < tf.indices.size(); c += 3) std::swap(tf.indices[c + 1], tf.indices[c + 2]);
  const Negation faces = compare_negated(nk::face_normals(t.view()), nk::face_normals(tf.view()));
  EXPECT_EQ(faces.inexact, 0u) << "of " << t.face_count() << " face normals are not exactly negated (max difference "
                               << faces.max_difference << ")";
  for (Weighting w : all_weightings) {
    const Negation r = compare_negated(nk::vertex_normals(t.view(), with(w)), nk::vertex_normals(tf.view(), with(w)));
    EXPECT_EQ(r.inexact, 0u) << weighting_label(w) << ": of " << t.positions.size()
                             << " vertex normals are not exactly negated (max difference " << r.max_difference << ")";
  }
}

// The triangle kernels evaluate 64 faces at a time in SIMD (triangle_batch.hpp) for most
// weightings; the polygon path evaluates each triangle alone. Same function, same operation
// order: a triangle mesh given with face offsets must give the same bits, for every weighting
// (seven faces dropped, so that the last batch is a partial one).
TEST(Metamorphic, BatchedTriangleTermsEqualOneAtATimeBitwise) {
  Mesh t = bumpy_triangles();
  t.indices.resize(t.indices.size() - 3 * 7);
  ASSERT_NE(t.face_count() % 64, 0u);
  Mesh as_polygons = t;
  as_polygons.face_offsets.resize(t.face_count() + 1);
  for (std::size_t f = 0; f <= t.face_count(); ++f) as_polygons.face_offsets[f] = std::uint32_t(3 * f);
  for (Weighting w : all_weightings) {
    const auto batched = nk::vertex_normals(t.view(), with(w)),
               single = nk::vertex_normals(as_polygons.view(), with(w));
    EXPECT_EQ(first_difference(batched, single), batched.size()) << weighting_label(w);
  }
}

// ---- thread count ------------------------------------------------------------------------------------

const Mesh& big_sphere() {
  static const Mesh m = nk::icosphere(8);  // 1,310,720 triangles, 655,362 vertices
  return m;
}
const Mesh& big_shuffled_sphere() {
  static const Mesh m = nk::shuffle_vertices(big_sphere(), 2024);
  return m;
}

template <class F>
auto with_threads(int threads, F&& f) {
  // max_allowed_parallelism caps the workers; the arena asks for exactly `threads` (more than
  // this machine's cores is fine: the split of work then differs even more).
  tbb::global_control control(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  tbb::task_arena arena(threads);
  return arena.execute(f);
}

TEST(Metamorphic, ThreadCountDoesNotChangeAnyBit) {
  for (const Mesh* m : {&big_sphere(), &big_shuffled_sphere()}) {
    ASSERT_GE(m->face_count(), 500000u);
    // Every weighting: Area and Uniform take the one-face-at-a-time loop, the others the batched
    // one; on 2 and 7 threads both skip the groups of faces a vertex range does not own, on 1 none.
    for (Weighting w : all_weightings) {
      std::vector<Vec3> results[3];
      nk::Diagnostics diagnostics[3];
      const int threads[3] = {1, 2, 7};
      for (int k = 0; k < 3; ++k) {
        results[k].resize(m->positions.size());
        diagnostics[k] = with_threads(threads[k], [&] { return nk::vertex_normals(m->view(), results[k], with(w)); });
      }
      EXPECT_EQ(first_difference(results[0], results[1]), results[0].size()) << weighting_label(w) << " 1 vs 2 threads";
      EXPECT_EQ(first_difference(results[0], results[2]), results[0].size()) << weighting_label(w) << " 1 vs 7 threads";
      EXPECT_EQ(diagnostics[0].total(), diagnostics[2].total());
      // And the result is the right one (not merely the same wrong one).
      EXPECT_LT(nk::test::angle_degrees(results[2][m->indices[12345]], m->positions[m->indices[12345]]), 0.05);
    }
    std::vector<Vec3> f1(m->face_count()), f7(m->face_count());
    with_threads(1, [&] { return nk::face_normals(m->view(), f1); });
    with_threads(7, [&] { return nk::face_normals(m->view(), f7); });
    EXPECT_EQ(first_difference(f1, f7), f1.size());
  }
  // The polygon path: 512 x 512 mixed quads and triangles (over 500k triangles' worth).
  const Mesh p = bumpy_polygons(512);
  std::vector<Vec3> p1(p.positions.size()), p2(p.positions.size()), p7(p.positions.size());
  with_threads(1, [&] { return nk::vertex_normals(p.view(), p1, with(Weighting::AreaAngle)); });
  with_threads(2, [&] { return nk::vertex_normals(p.view(), p2, with(Weighting::AreaAngle)); });
  with_threads(7, [&] { return nk::vertex_normals(p.view(), p7, with(Weighting::AreaAngle)); });
  EXPECT_EQ(first_difference(p1, p2), p1.size());
  EXPECT_EQ(first_difference(p1, p7), p1.size());
}

// A vertex range's task rescans the blocks that reach into it and skips, 16 faces (or one
// batch of 64) at a time, the groups with no corner of its own. Here a grid of 2 x 300 x 300
// triangles, vertices numbered row by row, has a few faces replaced by triangles reaching back
// to vertex 0 (the first range's), one at each place a group can have it: its first, a middle
// and its last face, a batch's last, and the mesh's very last face (a partial group). On two or
// seven threads each must still reach vertex 0 (and its new neighbours), bit for bit as on one
// thread, where a single range owns everything and nothing is skipped.
TEST(Metamorphic, FacesReachingBackIntoAnotherRangeAreAddedWhereverTheySit) {
  constexpr std::uint32_t n = 301;  // vertices per row
  Mesh m;
  for (std::uint32_t y = 0; y < n; ++y)
    for (std::uint32_t x = 0; x < n; ++x)
      m.positions.push_back({float(x), float(y), 0.01f * float((x * 7 + y * 13) % 11)});
  for (std::uint32_t y = 0; y + 1 < n; ++y)
    for (std::uint32_t x = 0; x + 1 < n; ++x) {
      const std::uint32_t a = y * n + x;
      m.indices.insert(m.indices.end(), {a, a + 1, a + n, a + 1, a + n + 1, a + n});
    }
  const std::size_t faces = m.indices.size() / 3;
  ASSERT_GT(faces, 100000u);
  for (const std::size_t f : {std::size_t(40960), std::size_t(60007), std::size_t(80015), std::size_t(100031),
                              std::size_t(122943), faces - 1}) {
    const std::uint32_t far = m.indices[3 * f];  // a vertex of the face it replaces
    m.indices[3 * f] = 0, m.indices[3 * f + 1] = far, m.indices[3 * f + 2] = far + 1;
  }
  for (Weighting w : {Weighting::Area, Weighting::Angle}) {
    std::vector<Vec3> results[3];
    const int threads[3] = {1, 2, 7};
    for (int k = 0; k < 3; ++k) {
      results[k].resize(m.positions.size());
      with_threads(threads[k], [&] { return nk::vertex_normals(m.view(), results[k], with(w)); });
    }
    EXPECT_EQ(first_difference(results[0], results[1]), results[0].size()) << weighting_label(w) << " 1 vs 2 threads";
    EXPECT_EQ(first_difference(results[0], results[2]), results[0].size()) << weighting_label(w) << " 1 vs 7 threads";
  }
}

TEST(Metamorphic, TopologyPathIsThreadCountIndependentToo) {
  const Mesh& m = big_shuffled_sphere();
  const nk::Topology topology = nk::Topology::build(m.view());
  std::vector<Vec3> a(m.positions.size()), b(m.positions.size());
  with_threads(1, [&] { return nk::vertex_normals(topology, m.positions, a, with(Weighting::Area)); });
  with_threads(7, [&] { return nk::vertex_normals(topology, m.positions, b, with(Weighting::Area)); });
  EXPECT_EQ(first_difference(a, b), a.size());
}

// ---- earlier calls --------------------------------------------------------------------------------

// A height field on a 513 x 519 grid, two triangles per cell: 266,247 vertices, 7 more than a
// multiple of 16, so the records of a one-thread call (4.26 MB, pooled scratch) are finished 16
// at a time, then 4, then 3 one by one (record_sums.cpp).
Mesh height_field(float phase) {
  constexpr std::uint32_t nx = 513, ny = 519;
  Mesh m;
  for (std::uint32_t j = 0; j < ny; ++j)
    for (std::uint32_t i = 0; i < nx; ++i) {
      const float x = float(i) / (nx - 1), y = float(j) / (ny - 1);
      m.positions.push_back({x, y, 0.1f * std::sin(7 * x + phase) * std::cos(5 * y - phase)});
    }
  for (std::uint32_t j = 0; j + 1 < ny; ++j)
    for (std::uint32_t i = 0; i + 1 < nx; ++i) {
      const std::uint32_t a = j * nx + i;
      m.indices.insert(m.indices.end(), {a, a + 1, a + nx + 1, a, a + nx + 1, a + nx});
    }
  return m;
}

// The record sums take their zeroed scratch from the pool without clearing it, because each
// call zeroes every record again as it finishes it (normalkit/huge_pages.hpp,
// make_zeroed_buffer): a call after another one on other positions must give what it gives
// alone, from scratch and over a Topology.
TEST(Metamorphic, AnEarlierCallLeavesNoTraceInTheNext) {
  const Mesh first = height_field(0), second = height_field(1);
  ASSERT_EQ(second.positions.size() % 16, 7u);
  const nk::Topology topology = nk::Topology::build(second.view());
  with_threads(1, [&] {
    nk::release_scratch_memory();
    const std::vector<Vec3> alone = nk::vertex_normals(second.view(), with(Weighting::Area));
    EXPECT_GE(nk::scratch_memory_held(), second.positions.size() * 16);  // the records' block came back
    (void)nk::vertex_normals(first.view(), with(Weighting::Area));
    EXPECT_TRUE(nk::scratch_zero_claims_hold());
    EXPECT_EQ(first_difference(nk::vertex_normals(second.view(), with(Weighting::Area)), alone), alone.size());
    std::vector<Vec3> reused(second.positions.size());
    for (const Mesh* frame : {&first, &second})
      nk::vertex_normals(topology, frame->positions, reused, with(Weighting::Area));
    EXPECT_EQ(first_difference(reused, alone), alone.size());
    return 0;
  });
}

// ---- soup vs indexed, topology reuse, weld ------------------------------------------------------------

TEST(Metamorphic, WeldedSoupEqualsIndexedMesh) {
  // De-index (three vertices per triangle), weld back by position: corner c of the soup is
  // corner c of the mesh, so every copy gets bitwise the indexed mesh's normal of its vertex.
  for (const Mesh& m : {bumpy_triangles(), bumpy_polygons(24)}) {
    const Mesh soup = nk::reference::deindex(m);
    for (Weighting w : all_weightings) {
      NormalOptions options = with(w);
      const std::vector<Vec3> indexed = nk::vertex_normals(m.view(), options);
      options.weld = true;
      std::vector<Vec3> welded(soup.positions.size());
      const nk::Diagnostics d = nk::vertex_normals(soup.view(), welded, options);
      EXPECT_EQ(d.welded_vertices, soup.positions.size() - m.positions.size()) << weighting_label(w);
      std::vector<Vec3> mapped(soup.positions.size());
      for (std::size_t c = 0; c < m.indices.size(); ++c) mapped[c] = indexed[m.indices[c]];
      EXPECT_EQ(first_difference(welded, mapped), welded.size()) << weighting_label(w);
      // Unwelded, each soup vertex has one face: its normal is that face's normal.
      options.weld = false;
      const std::vector<Vec3> alone = nk::vertex_normals(soup.view(), options);
      const std::vector<Vec3> faces = nk::face_normals(m.view());
      const nk::MeshView view = m.view();
      std::vector<Vec3> face_of_vertex(soup.positions.size());
      for (std::size_t f = 0; f < view.face_count(); ++f)
        for (std::size_t c = view.face_begin(f); c < view.face_end(f); ++c) face_of_vertex[c] = faces[f];
      EXPECT_LT(max_component_difference(alone, face_of_vertex), 1e-6) << weighting_label(w);
    }
  }
}

TEST(Metamorphic, TopologyReuseEqualsFreshCallBitwise) {
  for (const Mesh& m : {bumpy_triangles(), bumpy_polygons(24)}) {
    const nk::Topology topology = nk::Topology::build(m.view());
    // New positions for the same connectivity (an animation frame): a twist about z.
    std::vector<Vec3> frame = m.positions;
    for (Vec3& p : frame) {
      const double a = 0.8 * p.z, c = std::cos(a), s = std::sin(a);
      p = nk::reference::to_f({c * p.x - s * p.y, s * p.x + c * p.y, 1.1 * p.z});
    }
    const nk::MeshView fresh{frame, m.indices, m.face_offsets};
    for (Weighting w : all_weightings) {
      std::vector<Vec3> reused(frame.size()), direct(frame.size());
      const nk::Diagnostics dr = nk::vertex_normals(topology, frame, reused, with(w));
      const nk::Diagnostics dd = nk::vertex_normals(fresh, direct, with(w));
      EXPECT_EQ(first_difference(reused, direct), direct.size()) << weighting_label(w);
      EXPECT_EQ(dr.total(), dd.total());
      // The frame really differs from the rest pose.
      EXPECT_GT(max_angle(direct, nk::vertex_normals(m.view(), with(w))), 1.0);
      // And the original positions through the topology give the original normals.
      std::vector<Vec3> rest(frame.size());
      nk::vertex_normals(topology, m.positions, rest, with(w));
      EXPECT_EQ(first_difference(rest, nk::vertex_normals(m.view(), with(w))), rest.size());
    }
  }
}

// Unit cube with its 24 UV-seam vertices: four own copies of the corners per square.
Mesh cube_24(bool as_quads) {
  const Mesh q = nk::reference::cube_quads();
  Mesh m;
  for (std::size_t f = 0; f < 6; ++f) {
    const std::uint32_t base = std::uint32_t(m.positions.size());
    for (int i = 0; i < 4; ++i) m.positions.push_back(q.positions[q.indices[4 * f + i]]);
    if (as_quads) {
      m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base + 3});
    } else {
      m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
  }
  if (as_quads) m.face_offsets = {0, 4, 8, 12, 16, 20, 24};
  return m;
}

TEST(Metamorphic, WeldGivesSeamVerticesTheSharedNormal) {
  const D3 axes[6] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}};
  for (bool as_quads : {true, false}) {
    const Mesh m = cube_24(as_quads);
    ASSERT_EQ(m.positions.size(), 24u);
    for (Weighting w : {Weighting::Uniform, Weighting::Angle, Weighting::Max, Weighting::AreaAngle}) {
      NormalOptions options = with(w);
      options.weld = true;
      std::vector<Vec3> n(24);
      const nk::Diagnostics d = nk::vertex_normals(m.view(), n, options);
      EXPECT_EQ(d.welded_vertices, 16u);
      EXPECT_EQ(d.total(), 0u);
      for (std::size_t v = 0; v < 24; ++v) {
        const Vec3 p = m.positions[v];
        const D3 diagonal{2.0 * p.x - 1, 2.0 * p.y - 1, 2.0 * p.z - 1};
        // Angle, Max and AreaAngle give the diagonal whatever the diagonals; Uniform only for quads.
        if (as_quads || w != Weighting::Uniform) {
          EXPECT_LT(nk::reference::angle_deg(n[v], diagonal), 1e-4) << weighting_label(w) << " vertex " << v;
        }
        // All copies of a corner carry bitwise the same normal.
        for (std::size_t u = 0; u < v; ++u)
          if (m.positions[u] == p) {
            EXPECT_EQ(n[u], n[v]) << u << " and " << v;
          }
      }
      // Welding equals the 8-vertex cube.
      const bool split_ac[6] = {true, true, true, true, true, true};
      const Mesh eight = as_quads ? nk::reference::cube_quads() : nk::reference::cube_triangles(split_ac);
      const std::vector<Vec3> n8 = nk::vertex_normals(eight.view(), with(w));
      for (std::size_t v = 0; v < 24; ++v) {
        const Vec3 p = m.positions[v];
        EXPECT_LT(nk::test::angle_degrees(n[v], n8[std::size_t(p.x) + 2 * std::size_t(p.y) + 4 * std::size_t(p.z)]),
                  1e-5);
      }
      // Without weld each copy has its own square's normal.
      options.weld = false;
      std::vector<Vec3> apart(24);
      EXPECT_EQ(nk::vertex_normals(m.view(), apart, options).welded_vertices, 0u);
      for (std::size_t v = 0; v < 24; ++v) EXPECT_LT(nk::reference::angle_deg(apart[v], axes[v / 4]), 1e-5) << v;
    }
    // The topology path: weld is a property of the Topology; options.weld is ignored there.
    const nk::Topology welded = nk::Topology::build(m.view(), {.weld = true});
    const nk::Topology plain = nk::Topology::build(m.view());
    NormalOptions weld_on;
    weld_on.weld = true;
    std::vector<Vec3> a(24), b(24), c(24);
    nk::vertex_normals(welded, m.positions, a, {});
    nk::vertex_normals(m.view(), b, weld_on);
    nk::vertex_normals(plain, m.positions, c, weld_on);
    EXPECT_EQ(first_difference(a, b), 24u);
    for (std::size_t v = 0; v < 24; ++v) EXPECT_LT(nk::reference::angle_deg(c[v], axes[v / 4]), 1e-5) << v;
  }
}

}  // namespace

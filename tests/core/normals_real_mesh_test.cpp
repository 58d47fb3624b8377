// Normals of real meshes from ../shared/data/meshes (OBJ, PLY, STL, OFF), read with nk::read_mesh.
//
// For every file and weighting: every output is finite and either unit length or exactly zero,
// and the zeros are what Diagnostics counts; face normals of triangles and planar polygons are
// perpendicular to their edges.
// On bunny, armadillo, fandisk and the bunny moved to (1e4, 1e4, 1e4) (positions rounded to
// float after the move, where a float ulp is an eighth of the mean edge): the accuracy bar of
// DESIGN.md against the double reference of the same definition on the same float positions:
// 99.99% of vertex normals within 0.01 degrees and all within 1 degree, apart from vertices
// whose sum nearly cancels (|sum| < 1e-3 of the sum of |terms|; none on these meshes).
// Measured (nk at the time of writing): the largest difference on all four is 1e-5 degrees.
// Skipped, with a message, when ../shared/data is absent.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <string>
#include <vector>

#include "normalkit/io.hpp"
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

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool is_zero(const Vec3& v) { return v.x == 0 && v.y == 0 && v.z == 0; }
double norm(const Vec3& v) { return nk::reference::length(nk::reference::to_d(v)); }

class RealMesh : public ::testing::TestWithParam<const char*> {};

TEST_P(RealMesh, NormalsAreFiniteUnitOrCountedZeroAndPerpendicular) {
  const std::string relative = std::string("meshes/") + GetParam();
  NK_REQUIRE_DATA(relative);
  const Mesh m = nk::read_mesh(nk::test::shared_data(relative));
  const nk::MeshView view = m.view();
  ASSERT_GT(view.face_count(), 0u);

  std::vector<Vec3> faces(view.face_count());
  const nk::Diagnostics fd = nk::face_normals(view, faces);
  std::size_t zero_faces = 0, checked_edges = 0, planar_polygons = 0;
  double worst_perpendicular = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    ASSERT_TRUE(finite(faces[f])) << "face " << f;
    if (is_zero(faces[f])) {
      ++zero_faces;
      continue;
    }
    ASSERT_NEAR(norm(faces[f]), 1.0, 1e-6) << "face " << f;
    // A polygon's (Newell) normal is perpendicular to its edges only when it is planar: check
    // the planar ones (every corner within 1e-6 of the longest edge from the plane through the
    // first corner), triangles always.
    const std::size_t begin = view.face_begin(f), size = view.face_size(f);
    auto corner = [&](std::size_t i) { return nk::reference::to_d(m.positions[m.indices[begin + i % size]]); };
    const D3 normal = nk::reference::to_d(faces[f]);
    double longest = 0, off_plane = 0;
    for (std::size_t i = 0; i < size; ++i) {
      longest = std::max(longest, nk::reference::length(corner(i + 1) - corner(i)));
      off_plane = std::max(off_plane, std::abs(nk::reference::dot(normal, corner(i) - corner(0))));
    }
    if (size > 3 && off_plane > 1e-6 * longest) continue;
    planar_polygons += size > 3;
    for (std::size_t i = 0; i < size; ++i) {
      const D3 a = corner(i), b = corner(i + 1);
      const double l = nk::reference::length(b - a);
      if (l == 0) continue;
      worst_perpendicular = std::max(worst_perpendicular, std::abs(nk::reference::dot(normal, b - a)) / l);
      ++checked_edges;
    }
  }
  EXPECT_EQ(fd.degenerate_faces, zero_faces);
  EXPECT_LT(worst_perpendicular, 1e-5) << "over " << checked_edges << " edges";
  // The polygon files are planar polygons: the check above must have covered them.
  if (std::string(GetParam()) == "box.obj") {
    EXPECT_EQ(planar_polygons, 6u);
  }
  if (std::string(GetParam()) == "concave_polygon.obj") {
    EXPECT_EQ(planar_polygons, view.face_count());
  }

  for (Weighting w : all_weightings) {
    std::vector<Vec3> n(m.positions.size());
    const nk::Diagnostics d = nk::vertex_normals(view, n, with(w));
    std::size_t zero = 0;
    for (std::size_t v = 0; v < n.size(); ++v) {
      ASSERT_TRUE(finite(n[v])) << weighting_label(w) << " vertex " << v;
      if (is_zero(n[v])) {
        ++zero;
      } else {
        ASSERT_NEAR(norm(n[v]), 1.0, 1e-6) << weighting_label(w) << " vertex " << v;
      }
    }
    EXPECT_EQ(d.isolated_vertices, zero) << weighting_label(w);
    EXPECT_EQ(d.degenerate_faces, zero_faces) << weighting_label(w);
  }
}

INSTANTIATE_TEST_SUITE_P(Files, RealMesh,
                         ::testing::Values("box.obj", "concave_polygon.obj", "spider.obj", "WusonOBJ.obj",
                                           "cube_usemtl.obj", "Wuson.ply", "cube_uv.ply", "cube_binary.ply",
                                           "float-color.ply", "pig.stl", "Spider_ascii.stl", "Spider_binary.stl",
                                           "sphereWithHole.stl", "bunny00.off", "armadillo.off", "fandisk.off",
                                           "polygon_mesh.off", "Wuson.off", "cow.off", "camel.off",
                                           "refined_elephant.off"),
                         [](const ::testing::TestParamInfo<const char*>& param) {
                           std::string name = param.param;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

// ---- known shapes among the files ------------------------------------------------------------

TEST(RealMeshShapes, BoxObjQuadsGiveOutwardDiagonals) {
  NK_REQUIRE_DATA("meshes/box.obj");
  const Mesh m = nk::read_mesh(nk::test::shared_data("meshes/box.obj"));
  ASSERT_EQ(m.positions.size(), 8u);
  // Each corner of the cube [-1/2, 1/2]^3 meets three squares at right angles: the Angle normal
  // is the outward diagonal (the file's faces wind outwards).
  const std::vector<Vec3> n = nk::vertex_normals(m.view(), with(Weighting::Angle));
  for (std::size_t v = 0; v < 8; ++v) {
    const Vec3 p = m.positions[v];
    EXPECT_LT(nk::reference::angle_deg(n[v], D3{p.x, p.y, p.z}), 1e-4) << "vertex " << v;
  }
}

TEST(RealMeshShapes, ConcavePolygonIsFlatAlongX) {
  NK_REQUIRE_DATA("meshes/concave_polygon.obj");
  const Mesh m = nk::read_mesh(nk::test::shared_data("meshes/concave_polygon.obj"));
  // One concave 64-gon in the plane x = -1.146: its (Newell) normal is +-x, and so is every
  // vertex normal, with the same sign, for every weighting.
  const std::vector<Vec3> f = nk::face_normals(m.view());
  ASSERT_FALSE(f.empty());
  const float sign = f[0].x > 0 ? 1.0f : -1.0f;
  for (const Vec3& n : f) EXPECT_LT(nk::reference::angle_deg(n, D3{sign, 0, 0}), 1e-4);
  for (Weighting w : all_weightings) {
    const std::vector<Vec3> n = nk::vertex_normals(m.view(), with(w));
    for (std::size_t v = 0; v < n.size(); ++v)
      EXPECT_LT(nk::reference::angle_deg(n[v], D3{sign, 0, 0}), 1e-4) << weighting_label(w) << " vertex " << v;
  }
}

TEST(RealMeshShapes, FloatColorTriangleIsExactlyUp) {
  NK_REQUIRE_DATA("meshes/float-color.ply");
  const Mesh m = nk::read_mesh(nk::test::shared_data("meshes/float-color.ply"));
  // (0,0,0) (100,0,0) (200,200,0): cross product (0,0,20000), normal exactly +z.
  ASSERT_EQ(m.face_count(), 1u);
  EXPECT_EQ(nk::face_normals(m.view())[0], (Vec3{0, 0, 1}));
  for (const Vec3& n : nk::vertex_normals(m.view())) EXPECT_EQ(n, (Vec3{0, 0, 1}));
}

TEST(RealMeshShapes, UnweldedStlSoupGivesFaceNormals) {
  NK_REQUIRE_DATA("meshes/Spider_binary.stl");
  nk::ReadOptions options;
  options.weld_stl = false;
  const Mesh m = nk::read_mesh(nk::test::shared_data("meshes/Spider_binary.stl"), options);
  ASSERT_EQ(m.positions.size(), m.indices.size());
  const std::vector<Vec3> f = nk::face_normals(m.view());
  for (Weighting w : {Weighting::Angle, Weighting::Area}) {
    const std::vector<Vec3> n = nk::vertex_normals(m.view(), with(w));
    for (std::size_t c = 0; c < m.indices.size(); ++c) {
      const Vec3 a = n[m.indices[c]], b = f[c / 3];
      EXPECT_NEAR(a.x, b.x, 1e-6);
      EXPECT_NEAR(a.y, b.y, 1e-6);
      EXPECT_NEAR(a.z, b.z, 1e-6);
    }
  }
}

// ---- the accuracy bar --------------------------------------------------------------------------

struct Accuracy {
  std::size_t compared = 0, over_001 = 0, excluded = 0;
  double max = 0;
};

Accuracy accuracy(const Mesh& m, Weighting w) {
  std::vector<Vec3> n(m.positions.size());
  nk::vertex_normals(m.view(), n, with(w));
  const nk::reference::VertexResult r = nk::reference::vertex_normals(m.view(), w);
  Accuracy a;
  for (std::size_t v = 0; v < n.size(); ++v) {
    if (r.agreement[v] < 1e-3) {  // isolated, cancelled or nearly so
      ++a.excluded;
      continue;
    }
    const double e = nk::reference::angle_deg(n[v], r.normals[v]);  // 90 if nk gave zero
    ++a.compared;
    if (e > 0.01) ++a.over_001;
    a.max = std::max(a.max, e);
  }
  return a;
}

void expect_accuracy_bar(const Mesh& m, const std::string& name) {
  for (Weighting w : all_weightings) {
    const Accuracy a = accuracy(m, w);
    EXPECT_GT(a.compared, 0.999 * double(m.positions.size())) << name << " " << weighting_label(w);
    EXPECT_LE(double(a.over_001), 1e-4 * double(a.compared))
        << name << " " << weighting_label(w) << ": " << a.over_001 << " of " << a.compared << " beyond 0.01 deg";
    EXPECT_LT(a.max, 1.0) << name << " " << weighting_label(w);
    ::testing::Test::RecordProperty(name + "_" + weighting_label(w) + "_max_deg", std::to_string(a.max));
  }
}

TEST(AccuracyBar, Bunny) {
  NK_REQUIRE_DATA("meshes/bunny00.off");
  expect_accuracy_bar(nk::read_mesh(nk::test::shared_data("meshes/bunny00.off")), "bunny00");
}

TEST(AccuracyBar, Armadillo) {
  NK_REQUIRE_DATA("meshes/armadillo.off");
  expect_accuracy_bar(nk::read_mesh(nk::test::shared_data("meshes/armadillo.off")), "armadillo");
}

TEST(AccuracyBar, Fandisk) {
  NK_REQUIRE_DATA("meshes/fandisk.off");
  expect_accuracy_bar(nk::read_mesh(nk::test::shared_data("meshes/fandisk.off")), "fandisk");
}

TEST(AccuracyBar, BunnyFarFromOrigin) {
  NK_REQUIRE_DATA("meshes/bunny00.off");
  Mesh m = nk::read_mesh(nk::test::shared_data("meshes/bunny00.off"));
  for (Vec3& p : m.positions) {
    p.x += 1e4f;
    p.y += 1e4f;
    p.z += 1e4f;
  }
  expect_accuracy_bar(m, "bunny_at_1e4");
}

}  // namespace

// Corner normals against OpenMesh 9's halfedge normals, where the two definitions coincide.
//
// OpenMesh (PolyMeshT::calc_halfedge_normal) gives the halfedge h pointing at vertex v the
// normalised sum of the unit normals of the faces reached around v from face(h), walking both
// ways until a boundary or a feature edge, an edge whose face normals have
// dot < cos(feature_angle). That is our fan (transitive, stopped by sharp edges) under
// Weighting::Uniform with crease_angle_degrees = feature_angle, on manifold meshes: the sums
// only run in a different order, so the normals agree to float rounding, and the sharp edges
// agree except for an edge within rounding of the threshold (none in these cases).
#include <gtest/gtest.h>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <cmath>
#include <numbers>
#include <vector>

#include "normalkit/corners.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace {

using nk::Mesh;
using nk::Vec3;
using OpenMeshTriangles = OpenMesh::TriMesh_ArrayKernelT<>;

// Copies a triangle mesh into OpenMesh, keeping vertex and face numbers.
OpenMeshTriangles to_openmesh(const Mesh& mesh) {
  OpenMeshTriangles om;
  std::vector<OpenMeshTriangles::VertexHandle> vertices;
  for (const Vec3& p : mesh.positions) vertices.push_back(om.add_vertex({p.x, p.y, p.z}));
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const auto face = om.add_face(vertices[mesh.indices[3 * f]], vertices[mesh.indices[3 * f + 1]],
                                  vertices[mesh.indices[3 * f + 2]]);
    EXPECT_TRUE(face.is_valid()) << "OpenMesh refused face " << f;
  }
  return om;
}

// OpenMesh's normal for each corner: the halfedge of face f that points at the corner's vertex.
std::vector<Vec3> openmesh_corner_normals(const Mesh& mesh, double feature_degrees) {
  OpenMeshTriangles om = to_openmesh(mesh);
  om.request_face_normals();
  om.request_halfedge_normals();
  om.update_face_normals();
  om.update_halfedge_normals(feature_degrees * std::numbers::pi / 180);
  std::vector<Vec3> out(mesh.indices.size());
  for (const auto fh : om.faces()) {
    for (const auto heh : om.fh_range(fh)) {
      const std::uint32_t v = std::uint32_t(om.to_vertex_handle(heh).idx());
      const std::size_t f = std::size_t(fh.idx());
      for (std::size_t c = 3 * f; c < 3 * f + 3; ++c)
        if (mesh.indices[c] == v) {
          const auto n = om.normal(heh);
          out[c] = {n[0], n[1], n[2]};
        }
    }
  }
  return out;
}

void expect_agreement(const Mesh& mesh, float feature_degrees, double tolerance_degrees) {
  nk::CornerOptions options;
  options.weighting = nk::Weighting::Uniform;
  options.sharp.crease_angle_degrees = feature_degrees;
  const std::vector<Vec3> ours = nk::corner_normals(mesh.view(), options);
  const std::vector<Vec3> theirs = openmesh_corner_normals(mesh, feature_degrees);
  double worst = 0;
  for (std::size_t c = 0; c < ours.size(); ++c) worst = std::max(worst, nk::test::angle_degrees(ours[c], theirs[c]));
  EXPECT_LT(worst, tolerance_degrees) << "at " << feature_degrees << " degrees";
}

TEST(OpenMeshCrossCheck, Cube) {
  const bool split[6] = {true, false, true, false, false, true};
  const Mesh cube = nk::reference::cube_triangles(split);
  for (float degrees : {30.0f, 60.0f, 100.0f}) expect_agreement(cube, degrees, 1e-4);
}

TEST(OpenMeshCrossCheck, Cylinder) {
  Mesh m;
  const std::uint32_t segments = 32;
  for (float z : {0.0f, 2.0f})
    for (std::uint32_t i = 0; i < segments; ++i) {
      const double a = 2 * std::numbers::pi * i / segments;
      m.positions.push_back({float(std::cos(a)), float(std::sin(a)), z});
    }
  m.positions.push_back({0, 0, 0});
  m.positions.push_back({0, 0, 2});
  for (std::uint32_t i = 0; i < segments; ++i) {
    const std::uint32_t j = (i + 1) % segments;
    m.indices.insert(m.indices.end(), {i, j, segments + j, i, segments + j, segments + i});
    m.indices.insert(m.indices.end(), {2 * segments, j, i, 2 * segments + 1, segments + i, segments + j});
  }
  for (float degrees : {5.0f, 30.0f, 95.0f}) expect_agreement(m, degrees, 1e-4);
}

TEST(OpenMeshCrossCheck, Icosphere) { expect_agreement(nk::icosphere(3), 10, 1e-4); }

TEST(OpenMeshCrossCheck, Fandisk) {
  NK_REQUIRE_DATA("meshes/fandisk.off");
  const Mesh m = nk::read_mesh(nk::test::shared_data("meshes/fandisk.off"));
  for (float degrees : {30.0f, 60.0f}) expect_agreement(m, degrees, 1e-3);
}

}  // namespace

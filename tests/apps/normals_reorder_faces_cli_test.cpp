// `normalkit normals --reorder-faces[=cpu|gpu]`: the faces come out in vertex-cache order for
// the target (the library's order; the flag alone is =cpu), the same faces with the same corners
// and normals, materials switched as often as in the input, glTF primitives
// keeping their faces, and the per-face list files (--flat-faces) still naming the faces they
// named in the input.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_run.hpp"
#include "normalkit/face_order.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace {

using nk::test::CliRun;
using nk::test::read_text;
using nk::test::write_text;
using ::testing::HasSubstr;

// A face by its corner positions (x, y, z of each corner), rotated to start at the smallest
// (faces keep their corner order up to where they start, so this names a face across
// renumberings).
using Corners = std::array<float, 9>;

Corners corners_of(const nk::Mesh& mesh, std::size_t f) {
  std::array<std::array<float, 3>, 3> c;
  for (int k = 0; k < 3; ++k) {
    const nk::Vec3& p = mesh.positions[mesh.indices[3 * f + k]];
    c[k] = {p.x, p.y, p.z};
  }
  std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
  Corners flat;
  for (int k = 0; k < 9; ++k) flat[k] = c[k / 3][k % 3];
  return flat;
}

// Faces of `mesh` in a random order, from a sphere: the layout a scan's faces can have.
nk::Mesh scattered_sphere(int subdivisions) {
  nk::Mesh sphere = nk::icosphere(subdivisions);
  std::vector<std::uint32_t> order(sphere.face_count());
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 random(17);
  std::shuffle(order.begin(), order.end(), random);
  return nk::renumber_faces(std::move(sphere), order);
}

class ReorderFacesCli : public nk::test::CliFilesTest {
 protected:
  ReorderFacesCli() : CliFilesTest("reorder-faces-cli") {}
};

TEST_F(ReorderFacesCli, SameFacesAndNormalsInVertexCacheOrder) {
  const nk::Mesh input = scattered_sphere(3);
  nk::write_mesh(path("in.ply"), input);
  ASSERT_EQ(normals("in.ply", "plain.ply", "--weighting area").exit_code, 0);
  const CliRun run = normals("in.ply", "out.ply", "--weighting area --reorder-faces --stats");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_THAT(run.out, HasSubstr("time reorder"));
  const nk::Mesh plain = nk::read_mesh(path("plain.ply")), out = nk::read_mesh(path("out.ply"));
  ASSERT_EQ(out.face_count(), input.face_count());
  ASSERT_EQ(out.vertex_count(), input.vertex_count());
  // The same faces, corners in the same cyclic order, each once.
  std::map<Corners, std::size_t> in_faces;
  for (std::size_t f = 0; f < input.face_count(); ++f) ++in_faces[corners_of(input, f)];
  std::size_t moved = 0;
  for (std::size_t f = 0; f < out.face_count(); ++f) {
    const auto it = in_faces.find(corners_of(out, f));
    ASSERT_NE(it, in_faces.end()) << "output face " << f << " is none of the input's";
    ASSERT_GT(it->second, 0u) << "output face " << f << " twice";
    --it->second;
    moved += corners_of(out, f) != corners_of(input, f);
  }
  EXPECT_GT(moved, out.face_count() / 2);  // reordered, not kept
  // Vertices in order of first use by the new faces.
  std::uint32_t next = 0;
  for (const std::uint32_t v : out.indices) {
    ASSERT_LE(v, next);
    if (v == next) ++next;
  }
  // The normal at each position is the plain run's, up to the rounding of another summation order.
  std::map<std::array<float, 3>, nk::Vec3> plain_normal;
  for (std::size_t v = 0; v < plain.vertex_count(); ++v)
    plain_normal[{plain.positions[v].x, plain.positions[v].y, plain.positions[v].z}] = plain.normals[v];
  for (std::size_t v = 0; v < out.vertex_count(); ++v) {
    const nk::Vec3 expected = plain_normal.at({out.positions[v].x, out.positions[v].y, out.positions[v].z});
    ASSERT_LT(nk::test::angle_degrees(out.normals[v], expected), 1e-3) << "vertex " << v;
  }
}

// The output's faces by their corner positions, in output order.
std::vector<Corners> faces_by_corners(const nk::Mesh& mesh) {
  std::vector<Corners> faces;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) faces.push_back(corners_of(mesh, f));
  return faces;
}

TEST_F(ReorderFacesCli, CpuAndGpuOrdersAreTheLibrarysAndTheFlagAloneIsCpu) {
  const nk::Mesh input = scattered_sphere(3);
  nk::write_mesh(path("in.ply"), input);
  for (const char* flag : {"--reorder-faces", "--reorder-faces=cpu", "--reorder-faces=gpu"}) {
    const std::string output = std::string(flag).substr(2) + ".ply";
    const CliRun run = normals("in.ply", output, flag);
    ASSERT_EQ(run.exit_code, 0) << flag << "\n" << run.out;
  }
  EXPECT_EQ(read_text(path("reorder-faces.ply")), read_text(path("reorder-faces=cpu.ply")));
  // Each output has the faces in the order vertex_cache_face_order gives for its target.
  for (const auto& [file, target] : {std::pair{"reorder-faces=cpu.ply", nk::FaceOrderFor::CpuPasses},
                                     std::pair{"reorder-faces=gpu.ply", nk::FaceOrderFor::Gpu}}) {
    const std::vector<std::uint32_t> order = nk::vertex_cache_face_order(input, target);
    std::vector<Corners> expected;
    for (const std::uint32_t f : order) expected.push_back(corners_of(input, f));
    EXPECT_EQ(faces_by_corners(nk::read_mesh(path(file))), expected) << file;
  }
  EXPECT_NE(read_text(path("reorder-faces=cpu.ply")), read_text(path("reorder-faces=gpu.ply")));
}

TEST_F(ReorderFacesCli, AnUnknownTargetIsAUsageError) {
  nk::write_mesh(path("in.ply"), scattered_sphere(1));
  const CliRun run = normals("in.ply", "out.ply", "--reorder-faces=gpus");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.out, HasSubstr("--reorder-faces: gpus not in {cpu,gpu}"));
  EXPECT_FALSE(std::filesystem::exists(path("out.ply")));
  // The value goes after '=': given apart, it is a stray argument.
  const CliRun apart = normals("in.ply", "out.ply", "--reorder-faces gpu");
  EXPECT_EQ(apart.exit_code, 1);
  EXPECT_THAT(apart.out, HasSubstr("not expected: gpu"));
  EXPECT_FALSE(std::filesystem::exists(path("out.ply")));
}

TEST_F(ReorderFacesCli, MaterialsSwitchAsOftenAsInTheInput) {
  // Two materials, each on one consecutive half of the (scattered) faces.
  nk::Mesh input = scattered_sphere(3);
  input.material_names = {"red", "blue"};
  input.face_materials.assign(input.face_count(), 0);
  std::fill(input.face_materials.begin() + std::ptrdiff_t(input.face_count() / 2), input.face_materials.end(), 1);
  nk::write_mesh(path("in.obj"), input);
  const CliRun run = normals("in.obj", "out.obj", "--reorder-faces");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const std::string text = read_text(path("out.obj"));
  std::size_t usemtl = 0;
  for (std::size_t at = text.find("usemtl "); at != std::string::npos; at = text.find("usemtl ", at + 1)) ++usemtl;
  EXPECT_EQ(usemtl, 2u);
  const nk::Mesh out = nk::read_mesh(path("out.obj"));
  ASSERT_EQ(out.face_materials.size(), input.face_count());
  std::map<Corners, std::int32_t> material_of;
  for (std::size_t f = 0; f < input.face_count(); ++f) material_of[corners_of(input, f)] = input.face_materials[f];
  for (std::size_t f = 0; f < out.face_count(); ++f)
    ASSERT_EQ(out.face_materials[f], material_of.at(corners_of(out, f))) << "face " << f;
}

TEST_F(ReorderFacesCli, FlatFacesFollowTheirFaces) {
  const nk::Mesh input = scattered_sphere(3);
  nk::write_mesh(path("in.ply"), input);
  write_text(path("flat.txt"), "0\n5\n17\n");
  const CliRun run = normals("in.ply", "out.ply", "--reorder-faces --flat-faces " + path("flat.txt"));
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nk::Mesh out = nk::read_mesh(path("out.ply"));
  std::map<Corners, bool> flat;
  for (const std::size_t f : {0u, 5u, 17u}) flat[corners_of(input, f)] = true;
  std::size_t found = 0;
  for (std::size_t f = 0; f < out.face_count(); ++f) {
    const nk::Vec3 &a = out.positions[out.indices[3 * f]], &b = out.positions[out.indices[3 * f + 1]],
                   &c = out.positions[out.indices[3 * f + 2]];
    const nk::Vec3 e1{b.x - a.x, b.y - a.y, b.z - a.z}, e2{c.x - a.x, c.y - a.y, c.z - a.z};
    const nk::Vec3 face{e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x};
    const bool is_flat = flat.count(corners_of(out, f)) > 0;
    found += is_flat;
    for (int k = 0; k < 3; ++k) {
      const double angle = nk::test::angle_degrees(out.normals[out.indices[3 * f + k]], face);
      if (is_flat)
        ASSERT_LT(angle, 1e-3) << "flat face " << f << " corner " << k;
      else
        ASSERT_GT(angle, 1e-2) << "smooth face " << f << " corner " << k;  // a sphere's vertex normal is no face's
    }
  }
  EXPECT_EQ(found, 3u);
}

// A face of a glTF-read mesh: its primitive, its corners' positions, then their normals, the
// corners rotated to start at the smallest position.
using PrimitiveFace = std::array<float, 19>;

std::vector<PrimitiveFace> primitive_faces(const nk::Mesh& mesh) {
  const auto primitive = std::find_if(mesh.face_properties.begin(), mesh.face_properties.end(),
                                      [](const nk::Property& p) { return p.name == "gltf_primitive"; });
  std::vector<PrimitiveFace> faces;
  if (primitive == mesh.face_properties.end()) return faces;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    std::array<std::array<float, 6>, 3> corners;
    for (int k = 0; k < 3; ++k) {
      const nk::Vec3 &p = mesh.positions[mesh.indices[3 * f + k]], &n = mesh.normals[mesh.indices[3 * f + k]];
      corners[k] = {p.x, p.y, p.z, n.x, n.y, n.z};
    }
    std::rotate(corners.begin(), std::min_element(corners.begin(), corners.end()), corners.end());
    PrimitiveFace face;
    face[0] = float(primitive->values[f]);
    for (int k = 0; k < 9; ++k) face[1 + k] = corners[k / 3][k % 3], face[10 + k] = corners[k / 3][3 + k % 3];
    faces.push_back(face);
  }
  return faces;
}

TEST_F(ReorderFacesCli, GltfPrimitivesKeepTheirFacesAndNormals) {
  NK_REQUIRE_DATA("gltf-with-tangents/NormalTangentMirrorTest.glb");
  const std::string input = nk::test::shared_data("gltf-with-tangents/NormalTangentMirrorTest.glb").string();
  ASSERT_EQ(nk::test::run_cli("normals " + input + " -o " + path("plain.glb")).exit_code, 0);
  const CliRun run = nk::test::run_cli("normals " + input + " -o " + path("reordered.glb") + " --reorder-faces");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  std::vector<PrimitiveFace> plain = primitive_faces(nk::read_mesh(path("plain.glb")));
  std::vector<PrimitiveFace> reordered = primitive_faces(nk::read_mesh(path("reordered.glb")));
  ASSERT_EQ(reordered.size(), plain.size());
  ASSERT_GT(plain.size(), 5000u);
  EXPECT_NE(reordered, plain);  // the order changed
  // The same faces in the same primitives, with the same corner normals up to the rounding of
  // another summation order: sorted, they agree entry by entry.
  std::sort(plain.begin(), plain.end());
  std::sort(reordered.begin(), reordered.end());
  for (std::size_t i = 0; i < plain.size(); ++i) {
    for (int k = 0; k < 10; ++k) ASSERT_EQ(reordered[i][k], plain[i][k]) << "face " << i;  // primitive, positions
    for (int k = 10; k < 19; ++k) ASSERT_NEAR(reordered[i][k], plain[i][k], 1e-5) << "face " << i;
  }
}

}  // namespace

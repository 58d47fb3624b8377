// Tests of nk::orient_faces, nk::flip_faces and nk::orient: random flips on closed meshes
// (generated and real) are undone exactly, an inside-out cube turns outward, an open
// hemisphere faces out of its convex side, flat patches keep their majority, a Möbius strip is
// reported non-orientable, a non-manifold edge is reported and not crossed, and the flip
// permutation reaches every per-corner array.
#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "normalkit/analysis.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/orient.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Indices = std::vector<std::uint32_t>;
using Flags = std::vector<std::uint8_t>;
using Edge = std::array<std::uint32_t, 2>;

using nk::test::error_of;

// Unit cube as 6 quads, counter-clockwise seen from outside.
Mesh cube_quads() {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  mesh.indices = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  mesh.face_offsets = {0, 4, 8, 12, 16, 20, 24};
  return mesh;
}

Mesh cube_triangles() {
  const Mesh quads = cube_quads();
  Mesh mesh;
  mesh.positions = quads.positions;
  for (std::size_t f = 0; f < 6; ++f) {
    const std::uint32_t* q = quads.indices.data() + 4 * f;
    mesh.indices.insert(mesh.indices.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  }
  return mesh;
}

// Each face flipped with probability `fraction`; returns the flags.
Flags random_flags(std::size_t faces, double fraction, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::bernoulli_distribution flip(fraction);
  Flags flags(faces);
  for (auto& flag : flags) flag = flip(random) ? 1 : 0;
  return flags;
}

std::size_t count(const Flags& flags) { return std::size_t(std::count(flags.begin(), flags.end(), 1)); }

// Damages a copy of `mesh` with random flips, repairs it, and checks that the repair undid
// exactly the damage: the indices are the original ones again.
void expect_repaired(const Mesh& mesh, double fraction, std::uint32_t seed, FacingRule rule) {
  Mesh damaged = mesh;
  const Flags damage = random_flags(mesh.face_count(), fraction, seed);
  flip_faces(damaged, damage);
  ASSERT_NE(damaged.indices, mesh.indices);
  const Orientation orientation = orient_faces(damaged.view());
  EXPECT_EQ(orientation.flip, damage);
  EXPECT_EQ(orientation.report.flipped_faces, count(damage));
  ASSERT_EQ(orientation.report.components.size(), 1u);
  EXPECT_EQ(orientation.report.components[0].decided_by, rule);
  EXPECT_EQ(orientation.report.components[0].flipped_faces, count(damage));
  const OrientReport report = orient(damaged);
  EXPECT_EQ(damaged.indices, mesh.indices);
  EXPECT_EQ(report.flipped_faces, count(damage));
}

// The faces of an icosphere whose centroid is above z = 0: an open cap of about half the sphere.
Mesh upper_hemisphere(int subdivisions) {
  const Mesh sphere = icosphere(subdivisions);
  Mesh cap;
  cap.positions = sphere.positions;
  for (std::size_t c = 0; c < sphere.indices.size(); c += 3) {
    const float z = sphere.positions[sphere.indices[c]].z + sphere.positions[sphere.indices[c + 1]].z +
                    sphere.positions[sphere.indices[c + 2]].z;
    if (z > 0)
      cap.indices.insert(cap.indices.end(), sphere.indices.begin() + long(c), sphere.indices.begin() + long(c) + 3);
  }
  return cap;
}

// A Möbius strip of `segments` quads, each split into two triangles.
Mesh moebius_strip(std::uint32_t segments) {
  Mesh strip;
  for (std::uint32_t i = 0; i < segments; ++i) {
    const double angle = 2 * std::numbers::pi * i / segments;
    for (const double side : {-0.5, 0.5}) {
      const double radius = 2 + side * std::cos(angle / 2);
      strip.positions.push_back(
          {float(radius * std::cos(angle)), float(radius * std::sin(angle)), float(side * std::sin(angle / 2))});
    }
  }
  auto a = [](std::uint32_t i) { return 2 * i; };
  auto b = [](std::uint32_t i) { return 2 * i + 1; };
  for (std::uint32_t i = 0; i < segments; ++i) {
    const bool last = i + 1 == segments;
    // The half twist: after a full turn, side -0.5 arrives where side +0.5 started.
    const std::uint32_t next_a = last ? b(0) : a(i + 1), next_b = last ? a(0) : b(i + 1);
    strip.indices.insert(strip.indices.end(), {a(i), next_a, next_b, a(i), next_b, b(i)});
  }
  return strip;
}

// ---- closed meshes --------------------------------------------------------------------------

TEST(Orient, ConsistentIcosphereIsLeftAlone) {
  const Mesh sphere = icosphere(3);
  const Orientation orientation = orient_faces(sphere.view());
  EXPECT_EQ(orientation.flip, Flags(sphere.face_count(), 0));
  const OrientReport& report = orientation.report;
  EXPECT_EQ(report.flipped_faces, 0u);
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_TRUE(report.non_manifold_edges.empty());
  EXPECT_TRUE(report.conflict_edges.empty());
  ASSERT_EQ(report.components.size(), 1u);
  const OrientedComponent& component = report.components[0];
  EXPECT_EQ(component.face_count, 1280u);
  EXPECT_TRUE(component.closed);
  EXPECT_TRUE(component.orientable);
  EXPECT_EQ(component.decided_by, FacingRule::EnclosedVolume);
  // An inscribed polyhedron: a little less than 4/3 pi, a little more than 0.98 of it.
  EXPECT_LT(component.volume, 4.0 / 3.0 * std::numbers::pi);
  EXPECT_GT(component.volume, 0.98 * 4.0 / 3.0 * std::numbers::pi);
  EXPECT_NEAR(component.score, 1.0, 0.02);
  EXPECT_NEAR(component.centroid[0], 0.0, 1e-6);
  EXPECT_NEAR(component.centroid[2], 0.0, 1e-6);
}

TEST(Orient, RandomFlipsOnIcosphereAreUndone) {
  const Mesh sphere = icosphere(3);
  expect_repaired(sphere, 0.3, 1, FacingRule::EnclosedVolume);
  expect_repaired(sphere, 0.7, 2, FacingRule::EnclosedVolume);  // most faces wrong: still outward
}

TEST(Orient, FarFromTheOriginStillWorks) {
  // float spacing near 4000 is 2.4e-4: the unit sphere survives, but products of absolute
  // coordinates would not. The volume is taken relative to the centroid.
  Mesh sphere = icosphere(3);
  for (Vec3& p : sphere.positions) p = {p.x + 4000.0f, p.y - 3000.0f, p.z + 2000.0f};
  expect_repaired(sphere, 0.4, 3, FacingRule::EnclosedVolume);
  const OrientReport report = orient_faces(sphere.view()).report;
  EXPECT_NEAR(report.components[0].volume, 4.0 / 3.0 * std::numbers::pi, 0.1);
  EXPECT_NEAR(report.components[0].centroid[0], 4000.0, 1e-3);
}

TEST(Orient, SameResultForOneAndTwoThreads) {
  // icosphere(6) has 40,962 vertices: three blocks of the parallel edge pass.
  Mesh sphere = icosphere(6);
  flip_faces(sphere, random_flags(sphere.face_count(), 0.5, 8));
  auto run = [&](std::size_t threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    return orient_faces(sphere.view());
  };
  const Orientation one = run(1), two = run(2);
  EXPECT_EQ(one.flip, two.flip);
  EXPECT_EQ(one.report.face_component, two.report.face_component);
  EXPECT_EQ(one.report.flipped_faces, two.report.flipped_faces);
  EXPECT_EQ(one.report.components[0].volume, two.report.components[0].volume);
}

TEST(Orient, InsideOutCubeTurnsOutward) {
  for (const Mesh& cube : {cube_quads(), cube_triangles()}) {
    Mesh inside_out = cube;
    flip_faces(inside_out, Flags(cube.face_count(), 1));
    const OrientReport report = orient(inside_out);
    EXPECT_EQ(inside_out.indices, cube.indices);
    EXPECT_EQ(report.flipped_faces, cube.face_count());
    ASSERT_EQ(report.components.size(), 1u);
    const OrientedComponent& component = report.components[0];
    EXPECT_TRUE(component.closed);
    EXPECT_EQ(component.decided_by, FacingRule::EnclosedVolume);
    EXPECT_NEAR(component.volume, 1.0, 1e-14);
    EXPECT_EQ(component.area, 6.0);
    for (const double c : component.centroid) EXPECT_NEAR(c, 0.5, 1e-15);
    EXPECT_NEAR(component.score, 3.0 / (6.0 * std::sqrt(0.75)), 1e-12);
  }
}

TEST(Orient, RandomFlipsOnCubeQuadsAreUndone) { expect_repaired(cube_quads(), 0.5, 4, FacingRule::EnclosedVolume); }

TEST(Orient, RandomFlipsOnARealClosedMeshAreUndone) {
  NK_REQUIRE_DATA("meshes/cow.off");
  const Mesh cow = read_mesh(test::shared_data("meshes/cow.off"));
  const MeshReport shape = analyze(cow.view());
  ASSERT_EQ(shape.boundary_edges, 0u);
  ASSERT_EQ(shape.non_manifold_edges, 0u);
  ASSERT_EQ(shape.inconsistent_edges, 0u);
  ASSERT_EQ(shape.components, 1u);
  const Orientation as_read = orient_faces(cow.view());
  EXPECT_EQ(as_read.report.flipped_faces, 0u);  // the file is outward already
  expect_repaired(cow, 0.25, 5, FacingRule::EnclosedVolume);
}

TEST(Orient, TwoComponentsAreOrientedEachOnItsOwn) {
  Mesh mesh = icosphere(1);
  const std::size_t sphere_faces = mesh.face_count();
  const Mesh cube = cube_triangles();
  const auto offset = std::uint32_t(mesh.positions.size());
  for (const Vec3& p : cube.positions) mesh.positions.push_back({p.x + 5, p.y, p.z});
  for (const std::uint32_t v : cube.indices) mesh.indices.push_back(v + offset);
  Flags damage(mesh.face_count(), 0);
  std::fill(damage.begin() + long(sphere_faces), damage.end(), 1);  // the cube inside out
  damage[3] = 1;                                                    // one sphere face
  Mesh damaged = mesh;
  flip_faces(damaged, damage);
  const OrientReport report = orient(damaged);
  EXPECT_EQ(damaged.indices, mesh.indices);
  ASSERT_EQ(report.components.size(), 2u);
  EXPECT_EQ(report.components[0].first_face, 0u);
  EXPECT_EQ(report.components[0].flipped_faces, 1u);
  EXPECT_EQ(report.components[1].first_face, sphere_faces);
  EXPECT_EQ(report.components[1].flipped_faces, 12u);
  EXPECT_EQ(report.face_component[sphere_faces - 1], 0u);
  EXPECT_EQ(report.face_component[sphere_faces], 1u);
}

// ---- open meshes ----------------------------------------------------------------------------

TEST(Orient, HemisphereFacesOutOfItsConvexSide) {
  const Mesh cap = upper_hemisphere(3);
  const Orientation as_is = orient_faces(cap.view());
  EXPECT_EQ(as_is.report.flipped_faces, 0u);
  ASSERT_EQ(as_is.report.components.size(), 1u);
  const OrientedComponent& component = as_is.report.components[0];
  EXPECT_FALSE(component.closed);
  EXPECT_EQ(component.decided_by, FacingRule::ConeVolume);
  EXPECT_GT(component.score, 0.5);
  EXPECT_GT(as_is.report.boundary_edges, 0u);

  Mesh inside_out = cap;
  flip_faces(inside_out, Flags(cap.face_count(), 1));
  const OrientReport report = orient(inside_out);
  EXPECT_EQ(report.flipped_faces, cap.face_count());
  EXPECT_EQ(inside_out.indices, cap.indices);
  expect_repaired(cap, 0.3, 6, FacingRule::ConeVolume);
}

TEST(Orient, KeepMajorityLeavesAnInsideOutHemisphereInsideOut) {
  Mesh inside_out = upper_hemisphere(2);
  flip_faces(inside_out, Flags(inside_out.face_count(), 1));
  Flags damage(inside_out.face_count(), 0);
  damage[0] = damage[7] = 1;
  flip_faces(inside_out, damage);
  const Orientation orientation = orient_faces(inside_out.view(), {.facing = Facing::KeepMajority});
  EXPECT_EQ(orientation.flip, damage);
  EXPECT_EQ(orientation.report.components[0].decided_by, FacingRule::Majority);
  EXPECT_LT(orientation.report.components[0].score, -0.5);
}

// A 4 x 4 grid of unit squares in z = 0, counter-clockwise seen from +z.
Mesh flat_grid() {
  Mesh grid;
  for (std::uint32_t y = 0; y <= 4; ++y)
    for (std::uint32_t x = 0; x <= 4; ++x) grid.positions.push_back({float(x), float(y), 0});
  for (std::uint32_t y = 0; y < 4; ++y)
    for (std::uint32_t x = 0; x < 4; ++x) {
      const std::uint32_t v = 5 * y + x;
      grid.indices.insert(grid.indices.end(), {v, v + 1, v + 6, v + 5});
      grid.face_offsets.push_back(std::uint32_t(grid.face_offsets.size() * 4));
    }
  grid.face_offsets.push_back(64);
  return grid;
}

TEST(Orient, FlatPatchKeepsItsMajority) {
  const Mesh grid = flat_grid();
  Flags minority(16, 0);
  minority[1] = minority[6] = minority[11] = 1;
  Mesh damaged = grid;
  flip_faces(damaged, minority);
  const Orientation orientation = orient_faces(damaged.view());
  EXPECT_EQ(orientation.flip, minority);
  EXPECT_EQ(orientation.report.components[0].decided_by, FacingRule::Majority);
  EXPECT_EQ(orientation.report.components[0].score, 0.0);
  EXPECT_EQ(orientation.report.boundary_edges, 16u);

  // Ten of sixteen reversed: the other six follow them.
  Flags majority(16, 1);
  for (const std::size_t f : {0, 3, 5, 9, 12, 15}) majority[f] = 0;
  damaged = grid;
  flip_faces(damaged, majority);
  Flags expected(16, 0);
  for (const std::size_t f : {0, 3, 5, 9, 12, 15}) expected[f] = 1;
  EXPECT_EQ(orient_faces(damaged.view()).flip, expected);
}

// ---- what cannot be repaired ----------------------------------------------------------------

TEST(Orient, MoebiusStripIsReportedNonOrientable) {
  const Mesh strip = moebius_strip(24);
  const MeshReport shape = analyze(strip.view());
  ASSERT_EQ(shape.non_manifold_edges, 0u);
  const Orientation orientation = orient_faces(strip.view());
  const OrientReport& report = orientation.report;
  ASSERT_EQ(report.components.size(), 1u);
  EXPECT_FALSE(report.components[0].orientable);
  EXPECT_FALSE(report.components[0].closed);
  EXPECT_EQ(report.components[0].decided_by, FacingRule::Majority);
  // The faces form one ring; the search goes round both ways and meets on the far side.
  ASSERT_EQ(report.conflict_edges.size(), 1u);
  EXPECT_EQ(report.boundary_edges, 48u);  // one boundary curve, twice around
  // Every other edge now agrees: the repaired strip has exactly one inconsistent edge.
  Mesh repaired = strip;
  flip_faces(repaired, orientation.flip);
  EXPECT_EQ(analyze(repaired.view()).inconsistent_edges, 1u);
}

TEST(Orient, NonManifoldEdgeIsReportedAndNotCrossed) {
  // An inside-out cube with a fin on its edge 0-1: that edge has three faces.
  Mesh mesh = cube_triangles();
  flip_faces(mesh, Flags(12, 1));
  mesh.positions.push_back({0.5f, -1, -1});
  mesh.indices.insert(mesh.indices.end(), {0, 1, 8});
  const Orientation orientation = orient_faces(mesh.view());
  const OrientReport& report = orientation.report;
  EXPECT_EQ(report.non_manifold_edges, (std::vector<Edge>{{0, 1}}));
  ASSERT_EQ(report.components.size(), 2u);
  // The cube, still connected around the edge, is open now, and faces outward by its cone volume.
  EXPECT_EQ(report.components[0].face_count, 12u);
  EXPECT_FALSE(report.components[0].closed);
  EXPECT_EQ(report.components[0].decided_by, FacingRule::ConeVolume);
  EXPECT_EQ(report.components[0].flipped_faces, 12u);
  // The fin alone: flat, kept.
  EXPECT_EQ(report.components[1].first_face, 12u);
  EXPECT_EQ(report.components[1].decided_by, FacingRule::Majority);
  EXPECT_EQ(orientation.flip[12], 0u);
  EXPECT_EQ(report.boundary_edges, 2u);
}

TEST(Orient, CollapsedFaceDoesNotLinkItsNeighbours) {
  // Triangle 2 repeats vertex 1: its edge {1, 2} is used twice by itself and drops out, so
  // the edge links faces 0 and 1 only.
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 0.5f, 0}};
  mesh.indices = {0, 1, 2, 1, 3, 2, 1, 2, 1};
  const OrientReport report = orient_faces(mesh.view()).report;
  EXPECT_TRUE(report.non_manifold_edges.empty());
  ASSERT_EQ(report.components.size(), 2u);
  EXPECT_EQ(report.components[0].face_count, 2u);
  EXPECT_EQ(report.components[1].face_count, 1u);
  EXPECT_FALSE(report.components[1].closed);
}

// ---- the flip permutation -------------------------------------------------------------------

TEST(FlipFaces, KeepsCornerZeroAndReversesTheRest) {
  Mesh mesh;
  mesh.positions = std::vector<Vec3>(7);
  mesh.indices = {0, 1, 2, 3, 4, 5, 0, 2, 4, 6, 1, 3};
  mesh.face_offsets = {0, 5, 8, 12};  // a pentagon, a triangle, a quad
  mesh.texcoord_indices = {10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21};
  mesh.normal_indices = {20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31};
  mesh.face_properties = {
      Property{.name = "uv", .is_list = true, .values = {}, .list_offsets = {0, 10, 16, 24}},       // 2 per corner
      Property{.name = "tag", .is_list = true, .values = {7, 8, 9}, .list_offsets = {0, 1, 2, 3}},  // not per corner
      Property{.name = "quality", .values = {1, 2, 3}, .list_offsets = {}}};
  for (int k = 0; k < 24; ++k) mesh.face_properties[0].values.push_back(k);
  flip_faces(mesh, Flags{1, 0, 1});
  EXPECT_EQ(mesh.indices, (Indices{0, 4, 3, 2, 1, 5, 0, 2, 4, 3, 1, 6}));
  EXPECT_EQ(mesh.texcoord_indices, (Indices{10, 14, 13, 12, 11, 15, 16, 17, 18, 21, 20, 19}));
  EXPECT_EQ(mesh.normal_indices, (Indices{20, 24, 23, 22, 21, 25, 26, 27, 28, 31, 30, 29}));
  EXPECT_EQ(mesh.face_properties[0].values, (std::vector<double>{0,  1,  8,  9,  6,  7,  4,  5,  2,  3,  10, 11,
                                                                 12, 13, 14, 15, 16, 17, 22, 23, 20, 21, 18, 19}));
  EXPECT_EQ(mesh.face_properties[1].values, (std::vector<double>{7, 8, 9}));
  EXPECT_EQ(mesh.face_properties[2].values, (std::vector<double>{1, 2, 3}));
  // Flipping twice is the identity.
  flip_faces(mesh, Flags{1, 0, 1});
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 3, 4, 5, 0, 2, 4, 6, 1, 3}));
}

TEST(FlipFaces, Errors) {
  Mesh mesh = cube_triangles();
  EXPECT_EQ(error_of([&] { flip_faces(mesh, Flags(11, 0)); }), "flip has 11 entries, but the mesh has 12 faces");
  mesh.texcoord_indices = {1, 2, 3};
  EXPECT_EQ(error_of([&] { flip_faces(mesh, Flags(12, 0)); }),
            "flip_faces: texcoord_indices has 3 entries, but there are 36 corners");
  Indices values(35);
  EXPECT_EQ(error_of([&] { flip_corners(values, {}, Flags(11, 0)); }),
            "flip_corners: 35 values, but the faces have 33 corners");
  EXPECT_EQ(error_of([&] { orient_faces(mesh.view(), {.min_open_score = -1}); }),
            "orient_faces: min_open_score must be >= 0");
}

}  // namespace
}  // namespace nk

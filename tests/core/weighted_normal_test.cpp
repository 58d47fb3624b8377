// Tests of nk::weighted_normals (Blender's Weighted Normal modifier rule): Blender's weight
// mapping, hand-computed vertices for each mode, weight 50 as the plain weighted average,
// weight 100, threshold ties and the leader rule, Keep Sharp, Face Influence, zero-area
// faces, thread counts and the Topology path.
//
// The hand cases use three triangles that meet only at vertex 0 (so the vertex is one group
// with keep_sharp off), each in a coordinate plane, so their unit normals are +z, +x, +y:
//   f0 = 0, (4,0,0), (0,4,0)            area 8,   angle 90 degrees at vertex 0
//   f1 = 0, (0,2,0), (0,2c,2s)  c,s of 45 area 2^0.5, angle 45
//   f2 = 0, (0,0,1), (sin 30, 0, cos 30) area 0.25, angle 30
// and expected normals written as normalise(sum of m * k^-rank * n).
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace {

using nk::Mesh;
using nk::Vec3;
using nk::WeightedNormalMode;
using nk::WeightedNormalOptions;
using nk::reference::D3;
namespace ref = nk::reference;
constexpr double pi = std::numbers::pi;

Mesh three_planes() {
  const double c = std::cos(pi / 4), s = std::sin(pi / 4);
  Mesh m;
  m.positions = {{0, 0, 0},
                 {4, 0, 0},
                 {0, 4, 0},
                 {0, 2, 0},
                 {0, float(2 * c), float(2 * s)},
                 {0, 0, 1},
                 {float(std::sin(pi / 6)), 0, float(std::cos(pi / 6))}};
  m.indices = {0, 1, 2, 0, 3, 4, 0, 5, 6};
  return m;
}
const double area[3] = {8, std::sqrt(2.0), 0.25};
const double angle[3] = {pi / 2, pi / 4, pi / 6};
const D3 normal[3] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};

// normalise(sum of weight[i] * normal[i]).
D3 blend(const double (&weight)[3]) {
  D3 sum;
  for (int i = 0; i < 3; ++i) sum = sum + weight[i] * normal[i];
  return ref::normalized(sum);
}

WeightedNormalOptions mode(WeightedNormalMode m, int weight = 50, float threshold = 0.01f) {
  WeightedNormalOptions options;
  options.mode = m;
  options.weight = weight;
  options.threshold = threshold;
  return options;
}

// All corners at vertex 0 carry the vertex's normal.
Vec3 at_vertex_zero(const Mesh& m, const WeightedNormalOptions& options) {
  const std::vector<Vec3> out = nk::weighted_normals(m.view(), options);
  for (std::size_t c = 3; c < m.indices.size(); c += 3) EXPECT_EQ(out[c], out[0]);
  return out[0];
}

TEST(WeightedNormals, BlenderWeightMapping) {
  EXPECT_EQ(nk::weighted_normal_base(50), 1.0);
  EXPECT_EQ(nk::weighted_normal_base(25), 0.5);
  EXPECT_EQ(nk::weighted_normal_base(51), 1.02);
  EXPECT_EQ(nk::weighted_normal_base(52), 1.04);
  EXPECT_EQ(nk::weighted_normal_base(53), 1.5);
  EXPECT_EQ(nk::weighted_normal_base(60), 5.0);
  EXPECT_EQ(nk::weighted_normal_base(99), 24.5);
  EXPECT_EQ(nk::weighted_normal_base(100), 32767.0);
  EXPECT_EQ(nk::weighted_normal_base(1), 1.0 / 32767);
  EXPECT_THROW(nk::weighted_normal_base(0), nk::Error);
  EXPECT_THROW(nk::weighted_normal_base(101), nk::Error);
}

TEST(WeightedNormals, HandCasesPerMode) {
  const Mesh m = three_planes();
  // Face area: ranks in the order 8, 1.41, 0.25.
  for (int weight : {50, 25, 60, 100}) {
    const double k = nk::weighted_normal_base(weight);
    const double w[3] = {area[0], area[1] / k, area[2] / (k * k)};
    EXPECT_LT(ref::angle_deg(at_vertex_zero(m, mode(WeightedNormalMode::FaceArea, weight)), blend(w)), 1e-5) << weight;
  }
  // Corner angle: 90, 45, 30 degrees.
  for (int weight : {50, 60}) {
    const double k = nk::weighted_normal_base(weight);
    const double w[3] = {angle[0], angle[1] / k, angle[2] / (k * k)};
    EXPECT_LT(ref::angle_deg(at_vertex_zero(m, mode(WeightedNormalMode::CornerAngle, weight)), blend(w)), 1e-5);
  }
  // Area times angle: 12.57, 1.11, 0.13.
  const double k = nk::weighted_normal_base(70);
  const double w[3] = {area[0] * angle[0], area[1] * angle[1] / k, area[2] * angle[2] / (k * k)};
  EXPECT_LT(ref::angle_deg(at_vertex_zero(m, mode(WeightedNormalMode::FaceAreaAndAngle, 70)), blend(w)), 1e-5);
}

// Weight 50 (k = 1) is the plain average weighted by the mode value: nk::vertex_normals with
// Area, Angle and AreaAngle weighting.
TEST(WeightedNormals, Weight50IsThePlainWeightedAverage) {
  const Mesh sphere = ref::jitter_on_sphere(nk::icosphere(3), 0.03, 7);
  const std::pair<WeightedNormalMode, nk::Weighting> pairs[] = {
      {WeightedNormalMode::FaceArea, nk::Weighting::Area},
      {WeightedNormalMode::CornerAngle, nk::Weighting::Angle},
      {WeightedNormalMode::FaceAreaAndAngle, nk::Weighting::AreaAngle}};
  for (const auto& [m, weighting] : pairs) {
    const std::vector<Vec3> vertex = nk::vertex_normals(sphere.view(), {.weighting = weighting});
    const std::vector<Vec3> out = nk::weighted_normals(sphere.view(), mode(m, 50));
    for (std::size_t c = 0; c < out.size(); ++c)
      ASSERT_LT(nk::test::angle_degrees(out[c], vertex[sphere.indices[c]]), 1e-4) << "corner " << c;
  }
}

TEST(WeightedNormals, Weight100LetsTheLargestFaceDominate) {
  // A 1 x 2 x 3 box: at every vertex the 2 x 3 face (normal +-x) has the largest area.
  Mesh box = ref::cube_quads();
  for (Vec3& p : box.positions) p = {p.x, 2 * p.y, 3 * p.z};
  const std::vector<Vec3> out = nk::weighted_normals(box.view(), mode(WeightedNormalMode::FaceArea, 100));
  for (std::size_t c = 0; c < out.size(); ++c) {
    const float x = box.positions[box.indices[c]].x;
    EXPECT_LT(ref::angle_deg(out[c], D3{x > 0.5f ? 1.0 : -1.0, 0, 0}), 0.01) << "corner " << c;
  }
}

TEST(WeightedNormals, ThresholdMakesTiesByTheRankLeader) {
  const Mesh m = three_planes();
  const double k = nk::weighted_normal_base(60);
  // 8 and 1.41 differ by 6.59: within 6.6 they share rank 0; 0.25 is 7.75 below the leader.
  const double tied[3] = {area[0], area[1], area[2] / k};
  EXPECT_LT(ref::angle_deg(at_vertex_zero(m, mode(WeightedNormalMode::FaceArea, 60, 6.6f)), blend(tied)), 1e-5);
  const double all[3] = {area[0], area[1], area[2]};
  EXPECT_LT(ref::angle_deg(at_vertex_zero(m, mode(WeightedNormalMode::FaceArea, 60, 7.8f)), blend(all)), 1e-5);

  // Ranks are measured from the value that opened them (Blender keeps the leader), not from
  // the previous corner: areas 8, 6.5, 5 with threshold 1.6 rank 0, 0, 1 (a chain would say 0, 0, 0).
  Mesh chain;
  chain.positions = {{0, 0, 0}, {4, 0, 0}, {0, 4, 0}, {0, 1, 0}, {0, 0, 13}, {0, 0, 1}, {10, 0, 0}};
  chain.indices = {0, 1, 2, 0, 3, 4, 0, 5, 6};
  const double chained[3] = {8, 6.5, 5 / k};
  EXPECT_LT(ref::angle_deg(at_vertex_zero(chain, mode(WeightedNormalMode::FaceArea, 60, 1.6f)), blend(chained)), 1e-5);

  // Equal values tie at any threshold: a cube's faces are equal, so weight 100 changes nothing.
  const Mesh cube = ref::cube_quads();
  const std::vector<Vec3> out = nk::weighted_normals(cube.view(), mode(WeightedNormalMode::FaceArea, 100, 0));
  const std::vector<Vec3> vertex = nk::vertex_normals(cube.view());
  for (std::size_t c = 0; c < out.size(); ++c)
    EXPECT_LT(nk::test::angle_degrees(out[c], vertex[cube.indices[c]]), 1e-5);
}

TEST(WeightedNormals, KeepSharpUsesTheSmoothFans) {
  const Mesh cube = ref::cube_quads();
  WeightedNormalOptions options = mode(WeightedNormalMode::FaceArea, 50);
  options.keep_sharp = true;
  options.sharp.crease_angle_degrees = 30;
  std::vector<Vec3> out(cube.indices.size());
  const nk::CornerDiagnostics d = nk::weighted_normals(cube.view(), out, options);
  EXPECT_EQ(d.fans, 24u);
  EXPECT_EQ(d.edges.sharp, 12u);
  const std::vector<D3> faces = ref::face_normals(cube.view());
  for (std::size_t c = 0; c < out.size(); ++c) EXPECT_LT(ref::angle_deg(out[c], faces[c / 4]), 1e-6);

  // Keep Sharp off ignores the sharp features: one normal per vertex.
  options.keep_sharp = false;
  const nk::CornerDiagnostics one = nk::weighted_normals(cube.view(), out, options);
  EXPECT_EQ(one.fans, 8u);
  EXPECT_EQ(one.edges.sharp, 0u);
  const std::vector<Vec3> vertex = nk::vertex_normals(cube.view());
  for (std::size_t c = 0; c < out.size(); ++c)
    EXPECT_LT(nk::test::angle_degrees(out[c], vertex[cube.indices[c]]), 1e-5);

  // Top face (z = 1) flat, the rest one fan per vertex: top corners +z, the top vertices'
  // side corners weighted over the two sides only.
  const std::vector<std::uint8_t> flat = {0, 1, 0, 0, 0, 0};
  options.keep_sharp = true;
  options.sharp = {};
  options.sharp.flat_faces = flat;
  nk::weighted_normals(cube.view(), out, options);
  for (std::size_t c = 4; c < 8; ++c) EXPECT_LT(ref::angle_deg(out[c], D3{0, 0, 1}), 1e-6);
  EXPECT_LT(ref::angle_deg(out[10], D3{1, -1, 0}), 1e-5);  // vertex 5 = (1,0,1) on face y = 0
}

TEST(WeightedNormals, FaceInfluenceKeepsTheStrongest) {
  const Mesh m = three_planes();
  WeightedNormalOptions options = mode(WeightedNormalMode::FaceArea, 60);
  const std::vector<std::uint8_t> one_strong = {0, 2, 1};
  options.face_strength = one_strong;
  EXPECT_LT(ref::angle_deg(at_vertex_zero(m, options), normal[1]), 1e-6);
  // Two strong faces: ranks restart among them (the 1.41 face leads, the 0.25 face is rank 1).
  const std::vector<std::uint8_t> two_strong = {1, 2, 2};
  options.face_strength = two_strong;
  const double k = nk::weighted_normal_base(60);
  const double w[3] = {0, area[1], area[2] / k};
  EXPECT_LT(ref::angle_deg(at_vertex_zero(m, options), blend(w)), 1e-5);
  const std::vector<std::uint8_t> wrong_size = {1, 2};
  options.face_strength = wrong_size;
  EXPECT_THROW(nk::weighted_normals(m.view(), options), nk::Error);
}

TEST(WeightedNormals, ZeroAreaFacesTakeNoPartAndNoRank) {
  Mesh m = three_planes();
  m.positions.push_back({2, 0, 0});
  m.indices.insert(m.indices.end(), {0, 1, 7});  // collinear: zero area
  std::vector<Vec3> out(m.indices.size());
  const auto options = mode(WeightedNormalMode::CornerAngle, 60);
  const nk::CornerDiagnostics d = nk::weighted_normals(m.view(), out, options);
  EXPECT_EQ(d.degenerate_faces, 1u);
  const double k = nk::weighted_normal_base(60);
  const double w[3] = {angle[0], angle[1] / k, angle[2] / (k * k)};
  EXPECT_LT(ref::angle_deg(out[0], blend(w)), 1e-5);
  EXPECT_EQ(out[9], out[0]);   // the zero-area corner at vertex 0 takes the vertex's normal
  EXPECT_EQ(out[11], Vec3{});  // vertex 7 has nothing else
  WeightedNormalOptions strict = options;
  strict.strict = true;
  EXPECT_THROW(nk::weighted_normals(m.view(), out, strict), nk::Error);
}

TEST(WeightedNormals, ThreadsAndTopologyPathAreBitwiseEqual) {
  const Mesh sphere = ref::jitter_on_sphere(nk::icosphere(6), 0.004, 11);
  WeightedNormalOptions options = mode(WeightedNormalMode::FaceAreaAndAngle, 70, 1e-7f);
  options.keep_sharp = true;
  options.sharp.crease_angle_degrees = 0.5f;
  std::vector<Vec3> first;
  for (int threads : {1, 2, 0}) {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    std::vector<Vec3> out(sphere.indices.size());
    const nk::CornerDiagnostics d = nk::weighted_normals(sphere.view(), out, options);
    EXPECT_GT(d.edges.sharp, 0u);
    if (first.empty()) first = out;
    EXPECT_TRUE(out == first) << threads << " threads";
  }
  const nk::Topology topology = nk::Topology::build(sphere.view());
  std::vector<Vec3> reused(sphere.indices.size());
  nk::weighted_normals(topology, sphere.positions, reused, options);
  EXPECT_TRUE(reused == first);
}

TEST(WeightedNormals, Errors) {
  const Mesh m = three_planes();
  EXPECT_THROW(nk::weighted_normals(m.view(), mode(WeightedNormalMode::FaceArea, 0)), nk::Error);
  EXPECT_THROW(nk::weighted_normals(m.view(), mode(WeightedNormalMode::FaceArea, 50, -1)), nk::Error);
  std::vector<Vec3> short_out(2);
  EXPECT_THROW(nk::weighted_normals(m.view(), short_out, {}), nk::Error);
}

}  // namespace

// Tests of nk::corner_normals and nk::corner_fans: crease thresholds on exact steps (cube,
// chamfer), transitivity around a vertex, smoothing groups, listed sharp edges, flat faces,
// boundary and non-manifold edges, zero-area faces, weld, the Topology path, thread counts,
// and a real CAD part.
//
// The yardstick is a double-precision reference written from the definition in corners.hpp:
// per vertex, corners are joined across shared edges the rule calls smooth, by breadth-first
// search, and each group's normal is the normalised angle-weighted sum of its faces' normals.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace {

using nk::CornerOptions;
using nk::Mesh;
using nk::Vec3;
using nk::Weighting;
using nk::reference::D3;
namespace ref = nk::reference;
constexpr double pi = std::numbers::pi;

CornerOptions crease(float degrees, Weighting weighting = Weighting::Angle) {
  CornerOptions options;
  options.weighting = weighting;
  options.sharp.crease_angle_degrees = degrees;
  return options;
}

double max_angle(const std::vector<Vec3>& a, const std::vector<D3>& b) {
  double worst = 0;
  for (std::size_t c = 0; c < a.size(); ++c) worst = std::max(worst, ref::angle_deg(a[c], b[c]));
  return worst;
}

// ---- the reference ----------------------------------------------------------------------------

// Whether the edge (v, w) between faces f and g is sharp.
using SharpRule = std::function<bool(std::size_t f, std::size_t g, std::uint32_t v, std::uint32_t w)>;

// Angle-weighted corner normals of a manifold mesh, fans found by breadth-first search.
std::vector<D3> reference_corner_normals(const Mesh& mesh, const SharpRule& sharp) {
  const nk::MeshView view = mesh.view();
  std::vector<D3> normals = ref::face_normals(view);
  std::vector<std::vector<std::size_t>> corners_of(mesh.vertex_count());
  for (std::size_t c = 0; c < mesh.indices.size(); ++c) corners_of[mesh.indices[c]].push_back(c);
  std::vector<std::size_t> face_of(mesh.indices.size());
  for (std::size_t f = 0; f < view.face_count(); ++f)
    for (std::size_t c = view.face_begin(f); c < view.face_end(f); ++c) face_of[c] = f;
  auto neighbour = [&](std::size_t c, int step) {
    const std::size_t f = face_of[c], b = view.face_begin(f), k = view.face_size(f);
    return mesh.indices[b + (c - b + k + std::size_t(step)) % k];
  };
  auto weight = [&](std::size_t c) {
    const D3 p = ref::to_d(mesh.positions[mesh.indices[c]]);
    const D3 e1 = ref::to_d(mesh.positions[neighbour(c, 1)]) - p, e2 = ref::to_d(mesh.positions[neighbour(c, -1)]) - p;
    return std::atan2(ref::length(ref::cross(e1, e2)), ref::dot(e1, e2));
  };
  std::vector<D3> out(mesh.indices.size());
  for (std::uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    const auto& corners = corners_of[v];
    std::vector<int> group(corners.size(), -1);
    for (std::size_t start = 0; start < corners.size(); ++start) {
      if (group[start] >= 0) continue;
      std::vector<std::size_t> members{start}, queue{start};
      group[start] = int(start);
      while (!queue.empty()) {
        const std::size_t i = queue.back();
        queue.pop_back();
        for (std::size_t j = 0; j < corners.size(); ++j) {
          if (group[j] >= 0) continue;
          for (int si : {1, -1})
            for (int sj : {1, -1}) {
              const std::uint32_t w = neighbour(corners[i], si);
              if (group[j] < 0 && w == neighbour(corners[j], sj) &&
                  !sharp(face_of[corners[i]], face_of[corners[j]], v, w)) {
                group[j] = int(start);
                members.push_back(j);
                queue.push_back(j);
              }
            }
        }
      }
      D3 sum;
      for (std::size_t i : members) sum = sum + weight(corners[i]) * normals[face_of[corners[i]]];
      for (std::size_t i : members) out[corners[i]] = ref::normalized(sum);
    }
  }
  return out;
}

SharpRule crease_rule(const Mesh& mesh, double degrees) {
  auto normals = std::make_shared<std::vector<D3>>(ref::face_normals(mesh.view()));
  return [normals, degrees](std::size_t f, std::size_t g, std::uint32_t, std::uint32_t) {
    return ref::angle_deg((*normals)[f], (*normals)[g]) > degrees;
  };
}

// ---- test shapes ------------------------------------------------------------------------------

// A box [0,1]^3 whose edge at y = z = 1 is cut by a 45-degree chamfer: an extruded pentagon
// (0,0) (1,0) (1,c) (c,1) (0,1) in the (y, z) plane, from x = 0 to x = 1. Its 15 edges: 13 of
// 90 degrees and the chamfer's two of 45. Vertex i of the pentagon is i at x = 0, 5 + i at x = 1.
// Faces: polygon p's triangles come out in order; polygon_of_face[f] tells which polygon f is.
struct Prism {
  Mesh mesh;
  std::vector<int> polygon_of_face;
};

Prism chamfered_box(int triangulation) {
  const float c = 0.75f;
  const float section[5][2] = {{0, 0}, {1, 0}, {1, c}, {c, 1}, {0, 1}};
  Prism prism;
  for (float x : {0.0f, 1.0f})
    for (const auto& p : section) prism.mesh.positions.push_back({x, p[0], p[1]});
  std::vector<std::vector<std::uint32_t>> polygons;
  for (std::uint32_t i = 0; i < 5; ++i) {
    const std::uint32_t j = (i + 1) % 5;
    polygons.push_back({i, j, 5 + j, 5 + i});  // outward: the section runs counter-clockwise
  }
  polygons.push_back({5, 6, 7, 8, 9});  // x = 1, normal +x
  polygons.push_back({4, 3, 2, 1, 0});  // x = 0, normal -x
  Mesh& m = prism.mesh;
  for (int p = 0; p < int(polygons.size()); ++p) {
    const auto& poly = polygons[std::size_t(p)];
    const std::size_t k = poly.size();
    if (triangulation == 0) {  // polygons as they are
      m.face_offsets.push_back(std::uint32_t(m.indices.size()));
      m.indices.insert(m.indices.end(), poly.begin(), poly.end());
      prism.polygon_of_face.push_back(p);
      continue;
    }
    // A fan from corner `apex` of the polygon: triangulation 1 from corner 0, 2 from corner 1.
    const std::size_t apex = std::size_t(triangulation - 1) % k;
    for (std::size_t t = 1; t + 1 < k; ++t) {
      m.indices.insert(m.indices.end(), {poly[apex], poly[(apex + t) % k], poly[(apex + t + 1) % k]});
      prism.polygon_of_face.push_back(p);
    }
  }
  if (!m.face_offsets.empty()) m.face_offsets.push_back(std::uint32_t(m.indices.size()));
  return prism;
}

// A closed cylinder of radius 1 and height 1 with `segments` side quads (as two triangles each)
// and triangle-fan caps. Rim vertex i at z = 0 is i, at z = 1 is segments + i; cap centres last.
Mesh cylinder(std::uint32_t segments) {
  Mesh m;
  for (float z : {0.0f, 1.0f})
    for (std::uint32_t i = 0; i < segments; ++i) {
      const double a = 2 * pi * i / segments;
      m.positions.push_back({float(std::cos(a)), float(std::sin(a)), z});
    }
  const std::uint32_t bottom = 2 * segments, top = bottom + 1;
  m.positions.push_back({0, 0, 0});
  m.positions.push_back({0, 0, 1});
  for (std::uint32_t i = 0; i < segments; ++i) {
    const std::uint32_t j = (i + 1) % segments;
    m.indices.insert(m.indices.end(), {i, j, segments + j, i, segments + j, segments + i});
    m.indices.insert(m.indices.end(), {bottom, j, i, top, segments + i, segments + j});
  }
  return m;
}

// Six triangles around an apex with rim points on a circle arc: a steep, open cone fan whose
// neighbouring faces differ by about 10 degrees and whose first and last differ by about 50.
Mesh open_cone_fan() {
  Mesh m;
  m.positions.push_back({0, 0, 3});
  for (int i = 0; i <= 6; ++i) {
    const double a = (10.0 * i) * pi / 180;
    m.positions.push_back({float(std::cos(a)), float(std::sin(a)), 0});
  }
  for (std::uint32_t i = 1; i <= 6; ++i) m.indices.insert(m.indices.end(), {0, i, i + 1});
  return m;
}

// Distinct (vertex, normal) pairs: the vertices a split by normals would make.
std::size_t distinct(const Mesh& mesh, const std::vector<Vec3>& normals) {
  std::set<std::tuple<std::uint32_t, float, float, float>> seen;
  for (std::size_t c = 0; c < normals.size(); ++c)
    seen.insert({mesh.indices[c], normals[c].x, normals[c].y, normals[c].z});
  return seen.size();
}

// ---- crease angle -----------------------------------------------------------------------------

TEST(CornerNormals, CubeAtSmallCreaseGivesFaceNormals) {
  const bool splits[2][6] = {{true, true, true, true, true, true}, {true, false, true, false, false, true}};
  std::vector<Mesh> cubes = {ref::cube_quads(), ref::cube_triangles(splits[0]), ref::cube_triangles(splits[1])};
  for (const Mesh& cube : cubes) {
    const std::vector<D3> faces = ref::face_normals(cube.view());
    for (Weighting w : ref::all_weightings) {
      std::vector<Vec3> out(cube.indices.size());
      const nk::CornerDiagnostics d = nk::corner_normals(cube.view(), out, crease(30, w));
      EXPECT_EQ(d.fans, 24u) << ref::weighting_label(w);
      EXPECT_EQ(d.edges.sharp, 12u);
      EXPECT_EQ(d.edges.by_crease_angle, 12u);
      EXPECT_EQ(d.edges.boundary, 0u);
      for (std::size_t f = 0; f < cube.face_count(); ++f)
        for (std::size_t c = cube.view().face_begin(f); c < cube.view().face_end(f); ++c)
          EXPECT_LT(ref::angle_deg(out[c], faces[f]), 1e-5) << ref::weighting_label(w) << " corner " << c;
      EXPECT_EQ(distinct(cube, out), 24u);
    }
  }
}

TEST(CornerNormals, CubeAtLargeCreaseIsBitwiseVertexNormals) {
  const bool split[6] = {true, false, true, false, false, true};
  for (const Mesh& cube : {ref::cube_quads(), ref::cube_triangles(split)}) {
    for (Weighting w : ref::all_weightings) {
      const std::vector<Vec3> vertex = nk::vertex_normals(cube.view(), {.weighting = w});
      std::vector<Vec3> out(cube.indices.size());
      const nk::CornerDiagnostics d = nk::corner_normals(cube.view(), out, crease(100, w));
      EXPECT_EQ(d.fans, 8u);
      EXPECT_EQ(d.edges.sharp, 0u);
      for (std::size_t c = 0; c < out.size(); ++c)
        EXPECT_EQ(out[c], vertex[cube.indices[c]]) << ref::weighting_label(w);
      EXPECT_EQ(distinct(cube, out), 8u);
    }
  }
}

TEST(CornerNormals, NoSharpFeaturesIsVertexNormals) {
  const Mesh cube = ref::cube_quads();
  const std::vector<Vec3> out = nk::corner_normals(cube.view());
  const std::vector<Vec3> vertex = nk::vertex_normals(cube.view());
  for (std::size_t c = 0; c < out.size(); ++c) EXPECT_EQ(out[c], vertex[cube.indices[c]]);
}

// The threshold is exclusive and stable on exact steps: a cube's 90-degree edges are smooth at
// 90, sharp just below; the chamfer's 45-degree edges likewise at 45.
TEST(CornerNormals, CreaseThresholdOnExactSteps) {
  const bool split[6] = {true, false, true, false, false, true};
  struct Case {
    float degrees;
    std::size_t cube_sharp, prism_sharp;
  };
  const Case cases[] = {{0, 12, 15},  {44, 12, 15},      {44.999f, 12, 15}, {45, 12, 13},    {45.001f, 12, 13},
                        {46, 12, 13}, {89.999f, 12, 13}, {90, 0, 0},        {90.001f, 0, 0}, {180, 0, 0}};
  for (const Case& k : cases) {
    for (const Mesh& cube : {ref::cube_quads(), ref::cube_triangles(split)}) {
      std::vector<std::uint32_t> fans(cube.indices.size());
      EXPECT_EQ(nk::corner_fans(cube.view(), fans, crease(k.degrees)).edges.sharp, k.cube_sharp)
          << "cube at " << k.degrees;
    }
    for (int triangulation : {0, 1, 2}) {
      const Mesh prism = chamfered_box(triangulation).mesh;
      std::vector<Vec3> out(prism.indices.size());
      const nk::CornerDiagnostics d = nk::corner_normals(prism.view(), out, crease(k.degrees));
      EXPECT_EQ(d.edges.sharp, k.prism_sharp) << "prism " << triangulation << " at " << k.degrees;
      EXPECT_EQ(d.edges.by_crease_angle, k.prism_sharp);
    }
  }
}

// Angle weighting does not depend on how a planar polygon is cut into triangles, so every
// triangulation of the chamfered box gives the same normal per (vertex, polygon), and the
// same sharp edges.
TEST(CornerNormals, TriangulationDoesNotChangeTheResult) {
  for (float degrees : {30.0f, 44.0f, 46.0f, 100.0f}) {
    std::map<std::pair<std::uint32_t, int>, Vec3> first;
    std::size_t first_fans = 0;
    for (int triangulation : {0, 1, 2}) {
      const Prism prism = chamfered_box(triangulation);
      const nk::MeshView view = prism.mesh.view();
      std::vector<Vec3> out(view.indices.size());
      const nk::CornerDiagnostics d = nk::corner_normals(view, out, crease(degrees));
      if (triangulation == 0) first_fans = d.fans;
      EXPECT_EQ(d.fans, first_fans) << degrees;
      for (std::size_t f = 0; f < view.face_count(); ++f)
        for (std::size_t c = view.face_begin(f); c < view.face_end(f); ++c) {
          const auto key = std::make_pair(view.indices[c], prism.polygon_of_face[f]);
          if (triangulation == 0)
            first[key] = out[c];
          else
            EXPECT_LT(nk::test::angle_degrees(out[c], first.at(key)), 1e-4) << degrees << " corner " << c;
        }
    }
  }
}

TEST(CornerNormals, ChamferFollowsTheReference) {
  for (float degrees : {44.0f, 46.0f}) {
    const Mesh prism = chamfered_box(1).mesh;
    const std::vector<Vec3> out = nk::corner_normals(prism.view(), crease(degrees));
    EXPECT_LT(max_angle(out, reference_corner_normals(prism, crease_rule(prism, degrees))), 1e-4);
  }
}

TEST(CornerNormals, CylinderCapsSplitSidesSmooth) {
  const std::uint32_t segments = 24;
  const Mesh m = cylinder(segments);
  std::vector<Vec3> out(m.indices.size());
  const nk::CornerDiagnostics d = nk::corner_normals(m.view(), out, crease(30));
  EXPECT_EQ(d.edges.sharp, 2 * segments);
  EXPECT_EQ(d.fans, 4 * segments + 2);
  for (std::size_t c = 0; c < out.size(); ++c) {
    const std::uint32_t v = m.indices[c];
    const bool cap = (c / 3) % 4 >= 2;  // faces come as side, side, bottom, top
    const Vec3 p = m.positions[v];
    const D3 expected = cap ? D3{0, 0, p.z > 0.5f ? 1.0 : -1.0} : D3{p.x, p.y, 0};
    EXPECT_LT(ref::angle_deg(out[c], expected), 1e-4) << "corner " << c;
  }
  EXPECT_LT(max_angle(out, reference_corner_normals(m, crease_rule(m, 30))), 1e-4);
}

// Smoothing is transitive around a vertex: the apex of the fan is one fan although its first
// and last faces differ by far more than the crease angle.
TEST(CornerNormals, FansAreTransitive) {
  const Mesh m = open_cone_fan();
  const std::vector<D3> faces = ref::face_normals(m.view());
  double neighbour = 0;
  for (std::size_t f = 0; f + 1 < faces.size(); ++f)
    neighbour = std::max(neighbour, ref::angle_deg(faces[f], faces[f + 1]));
  const double ends = ref::angle_deg(faces.front(), faces.back());
  ASSERT_LT(neighbour, 12);
  ASSERT_GT(ends, 40);

  std::vector<Vec3> out(m.indices.size());
  const nk::CornerDiagnostics d = nk::corner_normals(m.view(), out, crease(20));
  EXPECT_EQ(d.edges.sharp, 0u);
  EXPECT_EQ(d.edges.boundary, 8u);
  for (std::size_t f = 1; f < 6; ++f) EXPECT_EQ(out[3 * f], out[0]);  // every apex corner alike
  EXPECT_LT(max_angle(out, reference_corner_normals(m, crease_rule(m, 20))), 1e-4);

  // Grouping each corner only with the faces close to its own would give the first apex corner
  // faces 0..2 alone: a different normal, which the transitive rule must not produce.
  D3 own;
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (ref::angle_deg(faces[0], faces[f]) <= 20) own = own + faces[f];
  EXPECT_GT(ref::angle_deg(out[0], own), 5);
}

// ---- other sources ----------------------------------------------------------------------------

TEST(CornerNormals, SmoothingGroupsSeparateFaces) {
  const Mesh sphere = nk::icosphere(2);
  const nk::MeshView view = sphere.view();
  std::vector<std::uint32_t> groups(view.face_count());
  for (std::size_t f = 0; f < groups.size(); ++f) {
    float z = 0;
    for (std::size_t c = 3 * f; c < 3 * f + 3; ++c) z += sphere.positions[sphere.indices[c]].z;
    const float x = sphere.positions[sphere.indices[3 * f]].x;
    groups[f] = z > 0 ? 1 : (x > 0.5f ? 0 : 2);  // north: 1, south: 2 with a patch of "s off"
  }
  CornerOptions options;
  options.sharp.smoothing_groups = groups;
  std::vector<Vec3> out(sphere.indices.size());
  const nk::CornerDiagnostics d = nk::corner_normals(view, out, options);
  EXPECT_GT(d.edges.by_smoothing_group, 0u);
  EXPECT_EQ(d.edges.sharp, d.edges.by_smoothing_group);
  EXPECT_EQ(d.edges.by_crease_angle, 0u);
  const std::vector<D3> expected = reference_corner_normals(sphere, [&](std::size_t f, std::size_t g, auto, auto) {
    return groups[f] == 0 || groups[g] == 0 || groups[f] != groups[g];
  });
  EXPECT_LT(max_angle(out, expected), 1e-4);
  const std::vector<D3> faces = ref::face_normals(view);
  for (std::size_t f = 0; f < groups.size(); ++f)
    if (groups[f] == 0) {
      for (std::size_t c = 3 * f; c < 3 * f + 3; ++c) EXPECT_LT(ref::angle_deg(out[c], faces[f]), 1e-5);
    }

  // One group over a whole cube: smooth across the 90-degree edges, exactly vertex normals.
  const Mesh cube = ref::cube_quads();
  const std::vector<std::uint32_t> one_group(6, 7);
  CornerOptions cube_options = crease(180);
  cube_options.sharp.smoothing_groups = one_group;
  const std::vector<Vec3> cube_out = nk::corner_normals(cube.view(), cube_options);
  const std::vector<Vec3> vertex = nk::vertex_normals(cube.view());
  for (std::size_t c = 0; c < cube_out.size(); ++c) EXPECT_EQ(cube_out[c], vertex[cube.indices[c]]);
}

// Sharp edges given as a list, and flat faces, on the cube's top face (z = 1: vertices 4..7):
// both separate the top from the sides and leave the rest smooth.
TEST(CornerNormals, ListedEdgesAndFlatFaces) {
  const Mesh cube = ref::cube_quads();
  const std::vector<std::array<std::uint32_t, 2>> edges = {{4, 5}, {7, 5}, {6, 7}, {4, 6}, {5, 4}, {0, 7}};
  CornerOptions listed;
  listed.sharp.sharp_edges = edges;
  std::vector<Vec3> by_list(cube.indices.size());
  const nk::CornerDiagnostics d = nk::corner_normals(cube.view(), by_list, listed);
  EXPECT_EQ(d.edges.by_list, 4u);
  EXPECT_EQ(d.edges.sharp, 4u);
  EXPECT_EQ(d.edges.unmatched_listed, 1u);  // {0, 7} is a diagonal; {5, 4} repeats {4, 5}
  EXPECT_EQ(d.fans, 12u);

  const std::vector<std::uint8_t> flat = {0, 1, 0, 0, 0, 0};
  CornerOptions flat_options;
  flat_options.sharp.flat_faces = flat;
  std::vector<Vec3> by_flat(cube.indices.size());
  const nk::CornerDiagnostics f = nk::corner_normals(cube.view(), by_flat, flat_options);
  EXPECT_EQ(f.edges.by_flat_face, 4u);
  EXPECT_EQ(f.edges.sharp, 4u);
  EXPECT_EQ(by_flat, by_list);

  const double s = 1 / std::sqrt(2.0);
  for (std::size_t c = 4; c < 8; ++c) EXPECT_EQ(by_list[c], (Vec3{0, 0, 1}));  // the top face
  // Corner 9 is vertex 1 = (1,0,0) on the y = 0 face, below the top: the vertex normal there.
  const std::vector<Vec3> vertex = nk::vertex_normals(cube.view());
  EXPECT_EQ(by_list[9], vertex[1]);
  // Corner 10 is vertex 5 = (1,0,1) on the y = 0 face: sides y = 0 and x = 1 only.
  EXPECT_LT(ref::angle_deg(by_list[10], D3{s, -s, 0}), 1e-5);
  EXPECT_LT(max_angle(by_list, reference_corner_normals(
                                   cube, [&](std::size_t a, std::size_t b, auto, auto) { return a == 1 || b == 1; })),
            1e-5);
}

// An open box: boundary edges bound a fan and separate nothing; counted, not sharp.
TEST(CornerNormals, BoundaryEdges) {
  Mesh box = ref::cube_quads();
  box.indices.erase(box.indices.begin() + 4, box.indices.begin() + 8);  // drop the top (z = 1)
  box.face_offsets = {0, 4, 8, 12, 16, 20};
  std::vector<Vec3> out(box.indices.size());
  const nk::CornerDiagnostics d = nk::corner_normals(box.view(), out, {});
  EXPECT_EQ(d.edges.boundary, 4u);
  EXPECT_EQ(d.edges.sharp, 0u);
  EXPECT_EQ(d.fans, 8u);
  const std::vector<Vec3> vertex = nk::vertex_normals(box.view());
  for (std::size_t c = 0; c < out.size(); ++c) EXPECT_EQ(out[c], vertex[box.indices[c]]);
}

// Three quads on one edge (a book with three pages): the edge is non-manifold.
TEST(CornerNormals, NonManifoldEdges) {
  Mesh book;
  book.positions = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0.2f}, {-1, 1, 0.2f}, {0, 0, 1}, {0, 1, 1}};
  book.indices = {0, 2, 3, 1, 1, 5, 4, 0, 0, 1, 7, 6};
  book.face_offsets = {0, 4, 8, 12};
  std::vector<Vec3> out(book.indices.size());
  const nk::CornerDiagnostics sharp = nk::corner_normals(book.view(), out, {});
  EXPECT_EQ(sharp.edges.non_manifold, 1u);
  EXPECT_EQ(sharp.edges.sharp, 1u);
  EXPECT_EQ(sharp.edges.boundary, 9u);
  EXPECT_EQ(sharp.fans, 3u + 3u + 6u);  // three fans at each end of the spine, one at each other vertex
  const std::vector<D3> faces = ref::face_normals(book.view());
  for (std::size_t f = 0; f < 3; ++f)
    for (std::size_t c = 4 * f; c < 4 * f + 4; ++c) EXPECT_LT(ref::angle_deg(out[c], faces[f]), 1e-5);

  CornerOptions joined;
  joined.sharp.sharp_non_manifold = false;
  const nk::CornerDiagnostics smooth = nk::corner_normals(book.view(), out, joined);
  EXPECT_EQ(smooth.edges.non_manifold, 1u);
  EXPECT_EQ(smooth.edges.sharp, 0u);
  EXPECT_EQ(smooth.fans, 8u);
  const std::vector<Vec3> vertex = nk::vertex_normals(book.view());
  for (std::size_t c = 0; c < out.size(); ++c) EXPECT_EQ(out[c], vertex[book.indices[c]]);
}

// ---- zero-area faces, weld, errors ------------------------------------------------------------

// A zero-area triangle along a cube edge (a sliver a CAD tessellator leaves) joins a fan for
// its own corners but never bridges the two sides of the sharp edge.
TEST(CornerNormals, ZeroAreaFacesJoinButNeverBridge) {
  const bool split[6] = {true, true, true, true, true, true};
  Mesh cube = ref::cube_triangles(split);
  const std::uint32_t middle = std::uint32_t(cube.positions.size());
  cube.positions.push_back({0.5f, 0, 0});  // on the edge 0-1, which is already there
  cube.indices.insert(cube.indices.end(), {0, middle, 1});
  // The sliver makes edge 0-1 non-manifold; judge its face pairs one by one.
  CornerOptions options = crease(30);
  options.sharp.sharp_non_manifold = false;
  std::vector<Vec3> out(cube.indices.size());
  const nk::CornerDiagnostics d = nk::corner_normals(cube.view(), out, options);
  EXPECT_EQ(d.degenerate_faces, 1u);
  EXPECT_EQ(d.edges.non_manifold, 1u);
  EXPECT_EQ(d.isolated_fans, 1u);  // the middle vertex has only the sliver
  const std::size_t sliver = cube.indices.size() - 3;
  EXPECT_EQ(out[sliver + 1], Vec3{});
  // Vertex 0 keeps its three face fans, and the sliver's corner takes one of them.
  std::set<std::tuple<float, float, float>> at_zero;
  for (std::size_t c = 0; c < sliver; ++c)
    if (cube.indices[c] == 0) at_zero.insert({out[c].x, out[c].y, out[c].z});
  EXPECT_EQ(at_zero.size(), 3u);
  EXPECT_TRUE(at_zero.count({out[sliver].x, out[sliver].y, out[sliver].z}));
  for (const auto& [x, y, z] : at_zero) EXPECT_NEAR(std::abs(x) + std::abs(y) + std::abs(z), 1.0f, 1e-6f);

  CornerOptions strict = options;
  strict.strict = true;
  EXPECT_THROW(nk::corner_normals(cube.view(), out, strict), nk::Error);
}

TEST(CornerNormals, EveryCornerIsWrittenWhateverItHeldBefore) {
  // The CLI hands corner_normals and weighted_normals uninitialised memory: every corner must be
  // written, on the shortcut and on the grouping path, for degenerate, isolated, non-manifold
  // and cancelling corners too. Output filled with NaN first; none may survive.
  const bool split[6] = {true, true, true, true, true, true};
  Mesh m = ref::cube_triangles(split);
  const std::uint32_t middle = std::uint32_t(m.positions.size());
  m.positions.push_back({0.5f, 0, 0});
  m.indices.insert(m.indices.end(), {0, middle, 1});  // a sliver: degenerate, non-manifold edge
  const Mesh sphere = nk::icosphere(3);
  const std::uint32_t base = std::uint32_t(m.positions.size());
  for (const Vec3& p : sphere.positions) m.positions.push_back({p.x + 4, p.y, p.z});
  for (std::uint32_t i : sphere.indices) m.indices.push_back(base + i);
  const std::uint32_t sheet = std::uint32_t(m.positions.size());  // a two-sided triangle: cancels
  m.positions.insert(m.positions.end(), {{8, 0, 0}, {9, 0, 0}, {8, 1, 0}});
  m.indices.insert(m.indices.end(), {sheet, sheet + 1, sheet + 2, sheet, sheet + 2, sheet + 1});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto no_nan = [](const std::vector<Vec3>& out) {
    return std::none_of(out.begin(), out.end(), [](const Vec3& n) { return std::isnan(n.x + n.y + n.z); });
  };
  for (float degrees : {0.5f, 30.0f, 100.0f}) {
    std::vector<Vec3> out(m.indices.size(), Vec3{nan, nan, nan});
    nk::corner_normals(m.view(), out, crease(degrees));
    EXPECT_TRUE(no_nan(out)) << degrees;
    std::vector<Vec3> weighted(m.indices.size(), Vec3{nan, nan, nan});
    nk::WeightedNormalOptions options;
    options.sharp.crease_angle_degrees = degrees;
    options.keep_sharp = degrees > 0;
    nk::weighted_normals(m.view(), weighted, options);
    EXPECT_TRUE(no_nan(weighted)) << degrees;
  }
}

TEST(CornerNormals, WeldJoinsSplitVertices) {
  const Mesh soup = ref::deindex(ref::cube_quads());
  std::vector<Vec3> apart(soup.indices.size()), welded(soup.indices.size());
  EXPECT_EQ(nk::corner_normals(soup.view(), apart, crease(100)).fans, 24u);
  CornerOptions weld = crease(100);
  weld.weld = true;
  const nk::CornerDiagnostics d = nk::corner_normals(soup.view(), welded, weld);
  EXPECT_EQ(d.fans, 8u);
  EXPECT_EQ(d.welded_vertices, 16u);
  const std::vector<Vec3> vertex = nk::vertex_normals(soup.view(), {.weld = true});
  for (std::size_t c = 0; c < welded.size(); ++c) EXPECT_EQ(welded[c], vertex[soup.indices[c]]);
  // Listed edges name input vertices; with weld they apply to the welded edge.
  const std::vector<std::array<std::uint32_t, 2>> edges = {{soup.indices[4], soup.indices[5]}};
  weld.sharp.sharp_edges = edges;
  EXPECT_EQ(nk::corner_normals(soup.view(), welded, weld).edges.by_list, 1u);
}

TEST(CornerNormals, Errors) {
  const Mesh cube = ref::cube_quads();
  std::vector<Vec3> out(cube.indices.size());
  std::vector<Vec3> short_out(3);
  EXPECT_THROW(nk::corner_normals(cube.view(), short_out, {}), nk::Error);
  EXPECT_THROW(nk::corner_normals(cube.view(), out, crease(-1)), nk::Error);
  EXPECT_THROW(nk::corner_normals(cube.view(), out, crease(std::nanf(""))), nk::Error);
  const std::vector<std::uint32_t> groups(5, 1);
  CornerOptions bad_groups;
  bad_groups.sharp.smoothing_groups = groups;
  EXPECT_THROW(nk::corner_normals(cube.view(), out, bad_groups), nk::Error);
  const std::vector<std::uint8_t> flat(7, 0);
  CornerOptions bad_flat;
  bad_flat.sharp.flat_faces = flat;
  EXPECT_THROW(nk::corner_normals(cube.view(), out, bad_flat), nk::Error);
  const std::vector<std::array<std::uint32_t, 2>> edges = {{0, 8}};
  CornerOptions bad_edges;
  bad_edges.sharp.sharp_edges = edges;
  try {
    nk::corner_normals(cube.view(), out, bad_edges);
    ADD_FAILURE() << "no error";
  } catch (const nk::Error& e) {
    EXPECT_EQ(std::string(e.what()), "sharp edge 0 is {0, 8}, but there are 8 vertices");
  }
  const nk::Topology topology = nk::Topology::build(cube.view());
  EXPECT_THROW(nk::corner_normals(topology, std::vector<Vec3>(7), out, {}), nk::Error);
}

// ---- Topology path, fans, threads -------------------------------------------------------------

TEST(CornerNormals, TopologyPathMatchesDirect) {
  Mesh m = cylinder(40);
  const nk::Topology topology = nk::Topology::build(m.view());
  for (int frame = 0; frame < 3; ++frame) {
    for (Vec3& p : m.positions) p = {p.x * 1.1f, p.y + 0.25f * p.z, p.z * 0.9f};  // a shear per frame
    std::vector<Vec3> direct(m.indices.size()), reused(m.indices.size());
    const auto a = nk::corner_normals(m.view(), direct, crease(30, Weighting::Area));
    const auto b = nk::corner_normals(topology, m.positions, reused, crease(30, Weighting::Area));
    EXPECT_EQ(direct, reused);
    EXPECT_EQ(a.fans, b.fans);
    EXPECT_EQ(a.edges.sharp, b.edges.sharp);
  }
}

TEST(CornerNormals, FansNameTheirFirstCorner) {
  const Mesh m = chamfered_box(2).mesh;
  std::vector<std::uint32_t> fans(m.indices.size());
  const nk::CornerDiagnostics d = nk::corner_fans(m.view(), fans, crease(46));
  const std::vector<Vec3> normals = nk::corner_normals(m.view(), crease(46));
  std::set<std::uint32_t> names(fans.begin(), fans.end());
  EXPECT_EQ(names.size(), d.fans);
  for (std::size_t c = 0; c < fans.size(); ++c) {
    EXPECT_LE(fans[c], c);
    EXPECT_EQ(m.indices[fans[c]], m.indices[c]);
    EXPECT_EQ(fans[fans[c]], fans[c]);
    EXPECT_EQ(normals[c], normals[fans[c]]);
  }
  for (std::size_t a = 0; a < fans.size(); ++a)
    for (std::size_t b = a + 1; b < fans.size(); ++b)
      if (m.indices[a] == m.indices[b] && fans[a] != fans[b]) {
        EXPECT_NE(normals[a], normals[b]);
      }
}

// On an icosphere no edge reaches 30 degrees: corner normals are the vertex normals, bitwise,
// and the same for 1, 2 and all threads.
TEST(CornerNormals, ThreadCountsAndVertexNormalsBitwise) {
  const Mesh sphere = nk::icosphere(7);
  const std::vector<Vec3> vertex = nk::vertex_normals(sphere.view());
  std::vector<Vec3> first;
  for (int threads : {1, 2, 0}) {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    std::vector<Vec3> out(sphere.indices.size());
    const nk::CornerDiagnostics d = nk::corner_normals(sphere.view(), out, crease(30));
    EXPECT_EQ(d.edges.sharp, 0u);
    EXPECT_EQ(d.fans, sphere.vertex_count());
    if (first.empty()) {
      first = out;
      for (std::size_t c = 0; c < out.size(); ++c) ASSERT_EQ(out[c], vertex[sphere.indices[c]]) << "corner " << c;
    } else {
      EXPECT_TRUE(out == first) << threads << " threads";
    }
  }
  // Every weighting, on a smaller sphere.
  const Mesh small = nk::icosphere(4);
  for (Weighting w : ref::all_weightings) {
    const std::vector<Vec3> v = nk::vertex_normals(small.view(), {.weighting = w});
    const std::vector<Vec3> c = nk::corner_normals(small.view(), crease(30, w));
    for (std::size_t k = 0; k < c.size(); ++k) ASSERT_EQ(c[k], v[small.indices[k]]) << ref::weighting_label(w);
  }
}

// A real CAD part: the crease count equals a plain double-precision count of edges whose face
// normals differ by more than 30 degrees, does not depend on the thread count, and every
// corner normal is unit and finite.
TEST(CornerNormals, FandiskCreaseCountIsStable) {
  NK_REQUIRE_DATA("meshes/fandisk.off");
  const Mesh m = nk::read_mesh(nk::test::shared_data("meshes/fandisk.off"));
  const std::vector<D3> faces = ref::face_normals(m.view());
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> edge_faces;
  const nk::MeshView view = m.view();
  for (std::size_t f = 0; f < view.face_count(); ++f)
    for (std::size_t k = 0; k < view.face_size(f); ++k) {
      std::uint32_t a = view.indices[view.face_begin(f) + k];
      std::uint32_t b = view.indices[view.face_begin(f) + (k + 1) % view.face_size(f)];
      edge_faces[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  std::size_t expected = 0;
  for (const auto& [edge, around] : edge_faces)
    expected += around.size() == 2 && ref::angle_deg(faces[around[0]], faces[around[1]]) > 30;
  ASSERT_GT(expected, 100u);

  std::vector<Vec3> first;
  for (int threads : {1, 2, 0}) {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    std::vector<Vec3> out(m.indices.size());
    const nk::CornerDiagnostics d = nk::corner_normals(view, out, crease(30));
    EXPECT_EQ(d.edges.by_crease_angle, expected);
    EXPECT_EQ(d.edges.sharp, expected);
    EXPECT_EQ(d.total(), 0u);
    if (first.empty()) first = out;
    EXPECT_TRUE(out == first);
  }
  for (const Vec3& n : first) {
    ASSERT_TRUE(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z));
    ASSERT_NEAR(std::sqrt(double(n.x) * n.x + double(n.y) * n.y + double(n.z) * n.z), 1.0, 1e-6);
  }
  EXPECT_LT(max_angle(first, reference_corner_normals(m, crease_rule(m, 30))), 0.01);
}

}  // namespace

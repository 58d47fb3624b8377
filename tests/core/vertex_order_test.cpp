// Vertex order (src/core/vertex_order.hpp): the first-use renumbering, the test that decides when
// vertex normals compute on a renumbered copy, and that the copy changes no bit of any result.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../../src/core/vertex_order.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"

namespace nk {
namespace {

using reference::all_weightings;
using reference::first_difference;
using reference::permute_vertices;
using reference::random_permutation;
using reference::weighting_label;

TEST(FirstUseOrder, NumbersVerticesByFirstUseThenTheUnusedOnes) {
  const std::vector<std::uint32_t> indices = {3, 1, 3, 0, 1, 5};
  std::vector<std::uint32_t> new_to_old(6), renumbered(indices.size());
  detail::first_use_order(indices, 6, new_to_old, renumbered);
  EXPECT_EQ(new_to_old, (std::vector<std::uint32_t>{3, 1, 0, 5, 2, 4}));
  EXPECT_EQ(renumbered, (std::vector<std::uint32_t>{0, 1, 0, 2, 1, 3}));
  // Without the renumbered indices, the same order.
  std::vector<std::uint32_t> order_only(6);
  detail::first_use_order(indices, 6, order_only, {});
  EXPECT_EQ(order_only, new_to_old);
}

TEST(FirstUseOrder, EmptyIndicesKeepTheInputOrder) {
  std::vector<std::uint32_t> new_to_old(3);
  detail::first_use_order({}, 3, new_to_old, {});
  EXPECT_EQ(new_to_old, (std::vector<std::uint32_t>{0, 1, 2}));
}

// Jittered icosphere(7) (by a fifth of an edge; 327,680 triangles, 163,842 vertices, in first-use order), plus what the
// fallbacks handle: two unused vertices and a triangle doubled with reversed winding at the end
// (its three vertices' sums cancel, so they fall back to their largest face).
const Mesh& ordered_mesh() {
  static const Mesh m = [] {
    Mesh mesh = reference::jitter_on_sphere(icosphere(7), 0.002, 17);
    const auto n = std::uint32_t(mesh.positions.size());
    mesh.positions.push_back({2, 0, 0});
    mesh.positions.push_back({0, 2, 0});
    mesh.positions.push_back({0, 0, 3});
    mesh.positions.push_back({5, 5, 5});
    mesh.positions.push_back({6, 5, 5});
    mesh.indices.insert(mesh.indices.end(), {n, n + 1, n + 2, n, n + 2, n + 1});
    return mesh;
  }();
  return m;
}

TEST(VertexOrder, OrderedMeshesAreComputedInPlaceShuffledOnesRenumbered) {
  const Mesh& ordered = ordered_mesh();
  EXPECT_FALSE(detail::visits_vertices_poorly(ordered.view()));
  const Mesh shuffled = permute_vertices(ordered, random_permutation(ordered.positions.size(), 5));
  EXPECT_TRUE(detail::visits_vertices_poorly(shuffled.view()));
  // Below 2^16 vertices everything stays in the caches: never renumbered.
  const Mesh small = icosphere(5);  // 10,242 vertices
  EXPECT_FALSE(
      detail::visits_vertices_poorly(permute_vertices(small, random_permutation(small.positions.size(), 5)).view()));
  // Polygon meshes are sampled by their own face offsets.
  Mesh quads;
  const int n = 300;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) quads.positions.push_back({float(i), float(j), float((i * j) % 7)});
  quads.face_offsets.push_back(0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const auto a = std::uint32_t(j * (n + 1) + i);
      quads.indices.insert(quads.indices.end(), {a, a + 1, a + n + 2, a + n + 1});
      quads.face_offsets.push_back(std::uint32_t(quads.indices.size()));
    }
  EXPECT_FALSE(detail::visits_vertices_poorly(quads.view()));
  EXPECT_TRUE(
      detail::visits_vertices_poorly(permute_vertices(quads, random_permutation(quads.positions.size(), 9)).view()));
}

TEST(VertexOrder, RenumberedComputationGivesTheSameBitsAndCounts) {
  const Mesh& ordered = ordered_mesh();
  const std::vector<std::uint32_t> new_of_old = random_permutation(ordered.positions.size(), 5);
  const Mesh shuffled = permute_vertices(ordered, new_of_old);
  ASSERT_TRUE(detail::visits_vertices_poorly(shuffled.view()));
  for (Weighting w : all_weightings) {
    NormalOptions options;
    options.weighting = w;
    std::vector<Vec3> direct(ordered.positions.size()), renumbered(shuffled.positions.size());
    const Diagnostics d = vertex_normals(ordered.view(), direct, options);
    const Diagnostics r = vertex_normals(shuffled.view(), renumbered, options);
    std::vector<Vec3> mapped(direct.size());
    for (std::size_t v = 0; v < direct.size(); ++v) mapped[v] = renumbered[new_of_old[v]];
    EXPECT_EQ(first_difference(direct, mapped), direct.size()) << weighting_label(w);
    EXPECT_EQ(d.isolated_vertices, 2u) << weighting_label(w);
    EXPECT_EQ(d.cancelled_vertices, 3u) << weighting_label(w);
    EXPECT_EQ(r.isolated_vertices, d.isolated_vertices);
    EXPECT_EQ(r.cancelled_vertices, d.cancelled_vertices);
    EXPECT_EQ(r.degenerate_faces, d.degenerate_faces);
    // The fallbacks landed on the right vertices: the unused ones zero, the sheet's three its
    // first face's normal, (6, 6, 4) / sqrt(88) (both faces weigh the same; the first wins).
    const std::size_t sheet = ordered.positions.size() - 5;
    for (std::size_t v = sheet; v < sheet + 3; ++v) {
      const Vec3 n = renumbered[new_of_old[v]];
      EXPECT_NEAR(n.x, 6 / std::sqrt(88.0), 1e-6) << weighting_label(w);
      EXPECT_NEAR(n.y, 6 / std::sqrt(88.0), 1e-6) << weighting_label(w);
      EXPECT_NEAR(n.z, 4 / std::sqrt(88.0), 1e-6) << weighting_label(w);
    }
    for (std::size_t v = sheet + 3; v < sheet + 5; ++v) EXPECT_EQ(renumbered[new_of_old[v]], (Vec3{0, 0, 0}));
  }
}

TEST(VertexOrder, TopologyAndWeldPathsRenumberToo) {
  const Mesh& ordered = ordered_mesh();
  const std::vector<std::uint32_t> new_of_old = random_permutation(ordered.positions.size(), 6);
  const Mesh shuffled = permute_vertices(ordered, new_of_old);
  const std::vector<Vec3> direct = vertex_normals(ordered.view());
  std::vector<Vec3> mapped(direct.size());
  const Topology topology = Topology::build(shuffled.view());
  // The renumbering is made once, at build, and only for the shuffled mesh.
  ASSERT_EQ(topology.first_use_order().size(), shuffled.positions.size());
  ASSERT_EQ(topology.first_use_indices().size(), shuffled.indices.size());
  EXPECT_EQ(topology.first_use_indices()[0], 0u);
  EXPECT_EQ(topology.first_use_order()[0], shuffled.indices[0]);
  EXPECT_TRUE(Topology::build(ordered.view()).first_use_order().empty());
  // Its lists, built over the renumbering and moved back, are each vertex's corners, ascending.
  std::vector<std::vector<std::uint32_t>> lists(shuffled.positions.size());
  for (std::size_t c = 0; c < shuffled.indices.size(); ++c) lists[shuffled.indices[c]].push_back(std::uint32_t(c));
  std::size_t wrong = 0;
  for (std::size_t v = 0; v < lists.size(); ++v) {
    const auto got = topology.corners_of(std::uint32_t(v));
    wrong += !std::equal(got.begin(), got.end(), lists[v].begin(), lists[v].end());
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(topology.corner_offsets().back(), shuffled.indices.size());
  // The corner counts in the renumbering are those of each renumbered vertex's original.
  const auto first_use_offsets = topology.first_use_corner_offsets();
  ASSERT_EQ(first_use_offsets.size(), shuffled.positions.size() + 1);
  std::size_t wrong_counts = 0;
  for (std::size_t n = 0; n + 1 < first_use_offsets.size(); ++n)
    wrong_counts +=
        first_use_offsets[n + 1] - first_use_offsets[n] != topology.corners_of(topology.first_use_order()[n]).size();
  EXPECT_EQ(wrong_counts, 0u);
  std::vector<Vec3> reused(direct.size());
  vertex_normals(topology, shuffled.positions, reused);
  for (std::size_t v = 0; v < direct.size(); ++v) mapped[v] = reused[new_of_old[v]];
  EXPECT_EQ(first_difference(direct, mapped), direct.size());
  NormalOptions weld;
  weld.weld = true;
  const std::vector<Vec3> welded = vertex_normals(shuffled.view(), weld);
  for (std::size_t v = 0; v < direct.size(); ++v) mapped[v] = welded[new_of_old[v]];
  EXPECT_EQ(first_difference(vertex_normals(ordered.view(), weld), mapped), direct.size());
}

}  // namespace
}  // namespace nk

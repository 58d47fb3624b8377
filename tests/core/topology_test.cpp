// nk::Topology: vertex -> corner CSR (ascending corner order), corner -> face, weld map, blocks.
// Expected arrays are written out by hand for small meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"
#include "test_support.hpp"

namespace {

using nk::Mesh;
using nk::Topology;
using nk::Vec3;
using U = std::vector<std::uint32_t>;

U to_vector(std::span<const std::uint32_t> s) { return U(s.begin(), s.end()); }

TEST(Topology, TriangleCsrByHand) {
  // Faces (0,1,2) (2,1,3) (0,2,4) (4,2,3); vertex 5 unused.
  // Corners: 0:0 1:1 2:2 | 3:2 4:1 5:3 | 6:0 7:2 8:4 | 9:4 10:2 11:3
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1, 0}, {0, 1, 0}, {5, 5, 5}};
  m.indices = {0, 1, 2, 2, 1, 3, 0, 2, 4, 4, 2, 3};
  const Topology t = Topology::build(m.view());
  EXPECT_EQ(t.vertex_count(), 6u);
  EXPECT_EQ(t.face_count(), 4u);
  EXPECT_EQ(t.corner_count(), 12u);
  EXPECT_EQ(to_vector(t.indices()), m.indices);
  EXPECT_TRUE(t.face_offsets().empty());
  EXPECT_EQ(to_vector(t.corner_offsets()), (U{0, 2, 4, 8, 10, 12, 12}));
  EXPECT_EQ(to_vector(t.vertex_corners()), (U{0, 6, 1, 4, 2, 3, 7, 10, 5, 11, 8, 9}));
  EXPECT_EQ(to_vector(t.corners_of(2)), (U{2, 3, 7, 10}));
  EXPECT_TRUE(t.corners_of(5).empty());
  for (std::uint32_t c = 0; c < 12; ++c) EXPECT_EQ(t.face_of_corner(c), c / 3);
  EXPECT_FALSE(t.welded());
  EXPECT_TRUE(t.canonical().empty());
  EXPECT_EQ(t.welded_vertices(), 0u);
}

TEST(Topology, PolygonCornerFacesByHand) {
  // Quad (0,1,2,3), triangle (1,4,2), pentagon (2,4,5,6,3); offsets 0 4 7 12.
  // Corners: 0:0 1:1 2:2 3:3 | 4:1 5:4 6:2 | 7:2 8:4 9:5 10:6 11:3
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 2, 0}, {1, 2, 0}};
  m.indices = {0, 1, 2, 3, 1, 4, 2, 2, 4, 5, 6, 3};
  m.face_offsets = {0, 4, 7, 12};
  const Topology t = Topology::build(m.view());
  EXPECT_EQ(t.vertex_count(), 7u);
  EXPECT_EQ(t.face_count(), 3u);
  EXPECT_EQ(t.corner_count(), 12u);
  EXPECT_EQ(to_vector(t.face_offsets()), m.face_offsets);
  EXPECT_EQ(to_vector(t.corner_offsets()), (U{0, 1, 3, 6, 8, 10, 11, 12}));
  EXPECT_EQ(to_vector(t.vertex_corners()), (U{0, 1, 4, 2, 6, 7, 3, 11, 5, 8, 9, 10}));
  const U faces = {0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2, 2};
  for (std::uint32_t c = 0; c < 12; ++c) EXPECT_EQ(t.face_of_corner(c), faces[c]) << "corner " << c;
  const nk::MeshView v = t.view(m.positions);
  EXPECT_EQ(v.face_count(), 3u);
  EXPECT_EQ(v.face_size(2), 5u);
}

TEST(Topology, CornerListsAscendOnALargeShuffledMesh) {
  // Every corner appears exactly once, under its own vertex, in ascending order.
  const Mesh m = nk::shuffle_vertices(nk::icosphere(5), 77);
  const Topology t = Topology::build(m.view());
  ASSERT_EQ(t.corner_offsets().size(), m.positions.size() + 1);
  ASSERT_EQ(t.vertex_corners().size(), m.indices.size());
  std::vector<int> seen(m.indices.size(), 0);
  for (std::uint32_t v = 0; v < m.positions.size(); ++v) {
    const auto corners = t.corners_of(v);
    EXPECT_TRUE(std::is_sorted(corners.begin(), corners.end())) << "vertex " << v;
    EXPECT_TRUE(corners.size() == 5 || corners.size() == 6) << "vertex " << v << " valence " << corners.size();
    for (std::uint32_t c : corners) {
      EXPECT_EQ(m.indices[c], v);
      ++seen[c];
    }
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), std::ptrdiff_t(seen.size()));
}

TEST(Topology, OwnsItsArrays) {
  U saved;
  const Topology t = [&] {
    Mesh m = nk::icosphere(1);
    saved = m.indices;
    return Topology::build(m.view());
  }();  // the mesh is gone
  EXPECT_EQ(to_vector(t.indices()), saved);
  EXPECT_EQ(t.vertex_count(), 42u);
}

TEST(Topology, BorrowingRefersToTheCallersIndicesAndBuildsTheSameArrays) {
  const Mesh m = nk::shuffle_vertices(nk::icosphere(7), 3);  // also the first-use renumbering
  const Topology owned = Topology::build(m.view());
  const Topology borrowed = Topology::build_borrowing(m.view());
  EXPECT_EQ(borrowed.indices().data(), m.indices.data());
  EXPECT_NE(owned.indices().data(), m.indices.data());
  const Topology copy = borrowed;  // a copy borrows the same array
  EXPECT_EQ(copy.indices().data(), m.indices.data());
  for (const Topology* t : {&borrowed, &copy}) {
    EXPECT_EQ(t->corner_count(), owned.corner_count());
    EXPECT_EQ(t->face_count(), owned.face_count());
    EXPECT_EQ(to_vector(t->corner_offsets()), to_vector(owned.corner_offsets()));
    EXPECT_EQ(to_vector(t->vertex_corners()), to_vector(owned.vertex_corners()));
    EXPECT_EQ(to_vector(t->block_min_vertex()), to_vector(owned.block_min_vertex()));
    EXPECT_EQ(to_vector(t->first_use_order()), to_vector(owned.first_use_order()));
    EXPECT_EQ(to_vector(t->first_use_indices()), to_vector(owned.first_use_indices()));
  }
  // Welding remaps the indices, so those are the Topology's own even when borrowing.
  const Mesh soup = nk::reference::deindex(nk::icosphere(1));
  const Topology welded = Topology::build_borrowing(soup.view(), {.weld = true});
  EXPECT_NE(welded.indices().data(), soup.indices.data());
  EXPECT_EQ(to_vector(welded.indices()), to_vector(Topology::build(soup.view(), {.weld = true}).indices()));
}
TEST(Topology, WeldCanonicalMap) {
  // The unit cube with 24 vertices (4 copies per square, as UV seams leave them): welding maps
  // the three copies of each corner onto one canonical vertex with the same position.
  const Mesh q = nk::reference::cube_quads();
  Mesh m;
  for (std::size_t f = 0; f < 6; ++f) {
    const std::uint32_t base = std::uint32_t(m.positions.size());
    for (int i = 0; i < 4; ++i) m.positions.push_back(q.positions[q.indices[4 * f + i]]);
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base + 3});
  }
  m.face_offsets = q.face_offsets;
  const Topology t = Topology::build(m.view(), {.weld = true});
  ASSERT_TRUE(t.welded());
  EXPECT_EQ(t.welded_vertices(), 16u);
  EXPECT_EQ(t.vertex_count(), 24u);
  const auto canonical = t.canonical();
  ASSERT_EQ(canonical.size(), 24u);
  std::vector<std::uint32_t> representatives;
  for (std::uint32_t v = 0; v < 24; ++v) {
    const std::uint32_t c = canonical[v];
    ASSERT_LT(c, 24u);
    EXPECT_EQ(m.positions[c], m.positions[v]) << "vertex " << v;
    EXPECT_EQ(canonical[c], c) << "canonical of canonical";
    for (std::uint32_t u = 0; u < 24; ++u)
      if (m.positions[u] == m.positions[v]) {
        EXPECT_EQ(canonical[u], c) << u << " and " << v;
      }
    representatives.push_back(c);
  }
  std::sort(representatives.begin(), representatives.end());
  representatives.erase(std::unique(representatives.begin(), representatives.end()), representatives.end());
  EXPECT_EQ(representatives.size(), 8u);
  // Adjacency follows the canonical vertices: indices remapped, each canonical vertex has the
  // three corners of its position (one per square, ascending), the others none.
  for (std::size_t c = 0; c < 24; ++c) EXPECT_EQ(t.indices()[c], canonical[m.indices[c]]) << "corner " << c;
  for (std::uint32_t v = 0; v < 24; ++v) {
    const auto corners = t.corners_of(v);
    if (canonical[v] != v) {
      EXPECT_TRUE(corners.empty()) << "vertex " << v;
      continue;
    }
    U expected;
    for (std::uint32_t c = 0; c < 24; ++c)
      if (m.positions[m.indices[c]] == m.positions[v]) expected.push_back(c);
    EXPECT_EQ(to_vector(corners), expected) << "vertex " << v;
    EXPECT_EQ(expected.size(), 3u);
  }
  for (std::uint32_t c = 0; c < 24; ++c) EXPECT_EQ(t.face_of_corner(c), c / 4);

  // Weld off: identity, no map.
  const Topology plain = Topology::build(m.view());
  EXPECT_FALSE(plain.welded());
  EXPECT_EQ(plain.welded_vertices(), 0u);
  EXPECT_EQ(to_vector(plain.indices()), m.indices);
}

TEST(Topology, WeldIsBitwiseNotApproximate) {
  // Positions one float ulp apart do not weld; identical ones do.
  Mesh m;
  m.positions = {
      {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, std::nextafter(0.0f, 1.0f)}, {std::nextafter(1.0f, 2.0f), 0, 0},
      {0, 1, 0}};
  m.indices = {0, 1, 2, 3, 4, 5};
  const Topology t = Topology::build(m.view(), {.weld = true});
  EXPECT_EQ(t.welded_vertices(), 1u);  // only vertex 5 = vertex 2
  ASSERT_EQ(t.canonical().size(), 6u);
  EXPECT_EQ(t.canonical()[5], t.canonical()[2]);
  EXPECT_NE(t.canonical()[3], t.canonical()[0]);
  EXPECT_NE(t.canonical()[4], t.canonical()[1]);
}

TEST(Topology, BlockVertexBounds) {
  // Per block of 4096 faces: the smallest and largest vertex index the block's faces use.
  const Mesh m = nk::shuffle_vertices(nk::icosphere(5), 5);  // 20480 faces: 5 blocks
  const Topology t = Topology::build(m.view());
  const std::size_t blocks = (m.face_count() + Topology::block_faces - 1) / Topology::block_faces;
  ASSERT_EQ(t.block_min_vertex().size(), blocks);
  ASSERT_EQ(t.block_max_vertex().size(), blocks);
  for (std::size_t b = 0; b < blocks; ++b) {
    std::uint32_t lo = ~0u, hi = 0;
    for (std::size_t c = 3 * b * Topology::block_faces;
         c < std::min(m.indices.size(), 3 * (b + 1) * Topology::block_faces); ++c) {
      lo = std::min(lo, m.indices[c]);
      hi = std::max(hi, m.indices[c]);
    }
    EXPECT_EQ(t.block_min_vertex()[b], lo) << "block " << b;
    EXPECT_EQ(t.block_max_vertex()[b], hi) << "block " << b;
  }
}

TEST(Topology, BuildValidates) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.indices = {0, 1, 3};
  EXPECT_THROW((void)Topology::build(m.view()), nk::Error);
  m.indices = {0, 1};
  EXPECT_THROW((void)Topology::build(m.view()), nk::Error);
  m.indices = {0, 1, 2};
  m.face_offsets = {0, 2};
  EXPECT_THROW((void)Topology::build(m.view()), nk::Error);
  m.face_offsets = {0, 3};
  EXPECT_EQ(Topology::build(m.view()).face_count(), 1u);
}

}  // namespace

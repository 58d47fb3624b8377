// The block buckets of the index check (src/core/mesh_scan.hpp, BlockBounds::buckets): per block
// of 4096 faces, which of at most 64 equal slices of the vertices its indices fall in. Checked
// against their definition on triangle and polygon meshes of several vertex counts (the vector
// loop and its scalar tail), kept by a Topology, used by block_touches to skip blocks whose
// bounds meet a range that none of their indices lies in, and with the index errors unchanged.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "../../src/core/mesh_scan.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/topology.hpp"
#include "test_support.hpp"

namespace {

using nk::detail::BlockBounds;

constexpr std::size_t block = nk::detail::faces_per_block;

// The smallest shift s that puts every vertex in bucket v >> s below 64.
unsigned shift_by_definition(std::size_t vertex_count) {
  unsigned s = 0;
  while (vertex_count > 0 && ((vertex_count - 1) >> s) >= 64) ++s;
  return s;
}

// Bounds and buckets of each block, one corner at a time.
BlockBounds bounds_by_definition(const nk::MeshView& mesh) {
  BlockBounds bounds;
  bounds.bucket_shift = shift_by_definition(mesh.vertex_count());
  const std::size_t faces = mesh.face_count();
  for (std::size_t first = 0; first < faces; first += block) {
    std::uint32_t lo = UINT32_MAX, hi = 0;
    std::uint64_t used = 0;
    for (std::size_t c = mesh.face_begin(first); c < mesh.face_begin(std::min(faces, first + block)); ++c) {
      const std::uint32_t v = mesh.indices[c];
      lo = std::min(lo, v), hi = std::max(hi, v);
      used |= std::uint64_t(1) << (v >> bounds.bucket_shift);
    }
    bounds.min_vertex.push_back(lo), bounds.max_vertex.push_back(hi), bounds.buckets.push_back(used);
  }
  return bounds;
}

void expect_same_bounds(const BlockBounds& got, const BlockBounds& want, const std::string& what) {
  EXPECT_EQ(got.bucket_shift, want.bucket_shift) << what;
  EXPECT_EQ(got.min_vertex, want.min_vertex) << what;
  EXPECT_EQ(got.max_vertex, want.max_vertex) << what;
  EXPECT_EQ(got.buckets, want.buckets) << what;
}

// A strip of n triangles over n + 2 vertices, whose faces then use vertices far apart: face f is
// (f, f + 1, f + 2) renumbered by `renumber`.
nk::Mesh strip(std::size_t n, std::uint32_t (*renumber)(std::uint32_t, std::size_t)) {
  nk::Mesh mesh;
  for (std::size_t v = 0; v < n + 2; ++v) mesh.positions.push_back({float(v), float(v % 2), 0});
  for (std::size_t f = 0; f < n; ++f)
    for (std::uint32_t k = 0; k < 3; ++k) mesh.indices.push_back(renumber(std::uint32_t(f) + k, n + 2));
  return mesh;
}

TEST(BlockBuckets, ShiftLeavesEveryVertexInOneOfAtMost64Buckets) {
  for (std::size_t n : {0, 1, 2, 63, 64, 65, 127, 128, 129, 1000, 4096, 4097, 2621442}) {
    const unsigned s = nk::detail::bucket_shift_for(n);
    EXPECT_EQ(s, shift_by_definition(n)) << n << " vertices";
    if (n > 0) {
      EXPECT_LT((n - 1) >> s, 64u) << n << " vertices";
    }
    if (s > 0) {
      EXPECT_GE((n - 1) >> (s - 1), 64u) << n << " vertices: a smaller shift would do";
    }
  }
}

TEST(BlockBuckets, AreTheSlicesEachBlockUsesOnTrianglesAndPolygons) {
  const nk::Mesh sphere = nk::icosphere(6);  // 81,920 faces: 20 blocks
  expect_same_bounds(nk::detail::check_indices(sphere.view()), bounds_by_definition(sphere.view()), "sphere");
  const nk::Mesh shuffled = nk::shuffle_vertices(sphere, 7);
  expect_same_bounds(nk::detail::check_indices(shuffled.view()), bounds_by_definition(shuffled.view()),
                     "shuffled sphere");
  // Vertex counts below, at and above a bucket boundary, blocks whose index counts are not
  // multiples of 8 (the vector loop's tail) and a last block shorter than the rest.
  for (std::size_t faces : {1, 5, 62, 63, 64, 4095, 4096, 4097, 10000}) {
    const nk::Mesh reversed = strip(faces, [](std::uint32_t v, std::size_t n) { return std::uint32_t(n - 1 - v); });
    expect_same_bounds(nk::detail::check_indices(reversed.view()), bounds_by_definition(reversed.view()),
                       "strip of " + std::to_string(faces));
  }
  // Polygons of 3 to 7 corners: the blocks hold 4096 faces, not 4096 triangles' worth of indices.
  nk::Mesh polygons;
  const std::size_t vertices = 70001;
  for (std::size_t v = 0; v < vertices; ++v) polygons.positions.push_back({float(v), 0, 0});
  polygons.face_offsets.push_back(0);
  for (std::uint32_t f = 0; f < 9000; ++f) {
    const std::uint32_t corners = 3 + f % 5;
    for (std::uint32_t k = 0; k < corners; ++k)
      polygons.indices.push_back(std::uint32_t((std::uint64_t(f) * 7919 + k * 104729) % vertices));
    polygons.face_offsets.push_back(std::uint32_t(polygons.indices.size()));
  }
  expect_same_bounds(nk::detail::check_indices(polygons.view()), bounds_by_definition(polygons.view()), "polygons");
}

TEST(BlockBuckets, ATopologyKeepsThemForItsIndicesAndItsFirstUseNumbering) {
  const nk::Mesh sphere = nk::icosphere(6);
  const nk::Topology t = nk::Topology::build(sphere.view());
  const BlockBounds want = bounds_by_definition(sphere.view());
  EXPECT_EQ(std::vector<std::uint64_t>(t.block_vertex_buckets().begin(), t.block_vertex_buckets().end()), want.buckets);
  expect_same_bounds(nk::detail::block_bounds(t), want, "the Topology's bounds");

  // Renumbered in first-use order above 2^16 vertices (docs/normals.md, Vertex order).
  const nk::Mesh larger = nk::icosphere(7);
  const nk::Topology shuffled = nk::Topology::build(nk::shuffle_vertices(larger, 3).view());
  ASSERT_FALSE(shuffled.first_use_order().empty()) << "a shuffled sphere is renumbered in first-use order";
  const nk::MeshView renumbered{larger.positions, shuffled.first_use_indices(), {}};
  expect_same_bounds(nk::detail::first_use_block_bounds(shuffled), bounds_by_definition(renumbered),
                     "the first-use numbering");
}

TEST(BlockBuckets, ABlockIsSkippedExactlyWhenNoIndexLiesInABucketTheRangeMeets) {
  // Block 0 uses vertices 0-4097 and, from its last faces, the last vertices: its bounds meet
  // every range, its buckets only the first and the last.
  const std::size_t faces = 2 * block;
  nk::Mesh mesh = strip(faces, [](std::uint32_t v, std::size_t) { return v; });
  const auto n = std::uint32_t(mesh.positions.size());
  for (std::uint32_t k = 0; k < 3; ++k) mesh.indices[3 * (block - 1) + k] = n - 1 - k;
  const BlockBounds bounds = nk::detail::check_indices(mesh.view());
  const unsigned s = bounds.bucket_shift;
  ASSERT_EQ(bounds.min_vertex[0], 0u);
  ASSERT_EQ(bounds.max_vertex[0], n - 1);
  const std::uint32_t middle_first = 5000, middle_end = n - 400;  // between the two
  ASSERT_GT(middle_first >> s, std::uint32_t(block + 1) >> s) << "the range starts past block 0's low bucket";
  ASSERT_LT((middle_end - 1) >> s, (n - 3) >> s) << "and ends before its high one";
  EXPECT_FALSE(nk::detail::block_touches(bounds, 0, middle_first, middle_end));
  EXPECT_TRUE(bounds.max_vertex[0] >= middle_first && bounds.min_vertex[0] < middle_end)
      << "by its bounds alone it would touch the range";
  EXPECT_TRUE(nk::detail::block_touches(bounds, 0, 0, 10));
  EXPECT_TRUE(nk::detail::block_touches(bounds, 0, n - 1, n));
  EXPECT_TRUE(nk::detail::block_touches(bounds, 1, middle_first, middle_end));

  // On every range of several partitions, a skipped block has no index in the range, and one
  // that is not skipped has an index in a bucket the range meets.
  const nk::Mesh sphere = nk::icosphere(6);
  const nk::MeshView view = sphere.view();
  const BlockBounds sphere_bounds = nk::detail::check_indices(view);
  const unsigned t = sphere_bounds.bucket_shift;
  std::size_t skipped_by_buckets = 0;
  for (std::size_t ranges : {1, 3, 8, 13, 64}) {
    const nk::detail::VertexPartition p{view.vertex_count(), ranges};
    for (std::size_t r = 0; r < ranges; ++r) {
      const std::uint32_t first = p.first(r), end = p.end(r);
      for (std::size_t b = 0; b < sphere_bounds.block_count(); ++b) {
        bool in_range = false, in_bucket = false;
        for (std::size_t c = 3 * b * block; c < std::min(view.indices.size(), 3 * (b + 1) * block); ++c) {
          const std::uint32_t v = view.indices[c];
          in_range |= v >= first && v < end;
          in_bucket |= (v >> t) >= (first >> t) && (v >> t) <= ((end - 1) >> t);
        }
        const bool touches = nk::detail::block_touches(sphere_bounds, b, first, end);
        const bool by_bounds = sphere_bounds.max_vertex[b] >= first && sphere_bounds.min_vertex[b] < end;
        EXPECT_EQ(touches, by_bounds && in_bucket) << ranges << " ranges, range " << r << ", block " << b;
        if (!touches) {
          EXPECT_FALSE(in_range) << ranges << " ranges, range " << r << ", block " << b;
        }
        skipped_by_buckets += by_bounds && !touches;
      }
    }
  }
  // The sphere's later blocks reach back to its first vertices: their bounds span ranges they do
  // not use, which is what the buckets are for.
  EXPECT_GT(skipped_by_buckets, 0u);
}

TEST(BlockBuckets, AnIndexOutOfRangeIsStillNamedWhereverItSits) {
  const nk::Mesh sphere = nk::icosphere(3);  // 1280 faces, 642 vertices
  const std::size_t n = sphere.positions.size();
  for (std::size_t c :
       {std::size_t(0), std::size_t(5), std::size_t(7), std::size_t(8), std::size_t(3837), sphere.indices.size() - 1}) {
    for (std::uint32_t bad : {std::uint32_t(n), std::uint32_t(n + 7), UINT32_MAX}) {
      nk::Mesh mesh = sphere;
      mesh.indices[c] = bad;
      EXPECT_EQ(nk::test::error_of([&] { nk::detail::check_indices(mesh.view()); }),
                "index " + std::to_string(c) + " of face " + std::to_string(c / 3) + " is " + std::to_string(bad) +
                    ", but there are " + std::to_string(n) + " vertices");
    }
  }
}

}  // namespace

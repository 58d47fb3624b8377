// Internal to src/core: the one validation pass over a mesh, and what it learns on the way.
//
// Validation reads every index and every position once; the kernels need, from the same data,
// the bounding box (to choose an exact power-of-two scale that keeps every product of edge
// lengths inside float range) and, per block of faces, the range of vertex indices used (so a
// parallel task that owns a range of vertices can skip blocks that never touch it).
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "normalkit/mesh.hpp"

namespace nk {
class Topology;
}

namespace nk::detail {

// Faces per block of the block decomposition. Fixed, so that nothing depends on thread count.
inline constexpr std::size_t faces_per_block = 4096;

// Meshes below this many faces are computed on the calling thread (one size rule for all kernels).
inline constexpr std::size_t parallel_face_threshold = 16384;

struct BlockBounds {
  std::vector<std::uint32_t> min_vertex;  // per block
  std::vector<std::uint32_t> max_vertex;
  // Per block, bit k set when some index v of the block has v >> bucket_shift == k: which of at
  // most 64 equal slices of the vertices the block uses.
  std::vector<std::uint64_t> buckets;
  unsigned bucket_shift = 0;
  std::size_t block_count() const { return min_vertex.size(); }
};

// The bucket_shift that puts vertices [0, vertex_count) in at most 64 buckets.
inline unsigned bucket_shift_for(std::size_t vertex_count) {
  unsigned shift = 0;
  while (vertex_count > (std::size_t(64) << shift)) ++shift;
  return shift;
}

// A copy of a Topology's block bounds and buckets: for its indices, and for their first-use
// renumbering (empty unless it has one).
BlockBounds block_bounds(const Topology& topology);
BlockBounds first_use_block_bounds(const Topology& topology);

// Power of two s such that edge vectors scaled by s have length <= 1 (within a factor 2);
// multiplying by a power of two is exact in float, so results do not depend on it, except that
// huge (1e30) and tiny (1e-30) meshes no longer overflow or underflow.
float position_scale(std::span<const Vec3> positions);

// Throws nk::Error when an output span has `got` entries instead of `want` `what` ("corners").
void check_output_size(std::size_t got, std::size_t want, const char* what);

// Throws nk::Error unless a Topology of `vertices` vertices is given as many positions.
void check_position_count(std::size_t positions, std::size_t vertices);

// Throws nk::Error for the first non-finite coordinate; returns position_scale.
float check_positions(std::span<const Vec3> positions);

// What check_positions learns of positions: their bounding box and the first vertex with a
// non-finite coordinate (when known: record_sums_by_bound's box does not say). Boxes of parts
// join into the box of the whole.
struct PositionBox {
  static constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};
  float hi[3] = {-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                 -std::numeric_limits<float>::infinity()};
  std::size_t first_bad = none;
  void join(const PositionBox& other);
  void add(std::size_t vertex, const Vec3& p);
};

// The scale check_positions returns for positions whose box is `box` (position_scale).
float box_scale(const PositionBox& box);

// Throws nk::Error for bad face offsets (first != 0, face with < 3 corners, last != size) or an
// index count that is not a multiple of 3 for a triangle mesh.
void check_faces(const MeshView& mesh);

// Throws nk::Error for the first out-of-range index; returns the block bounds.
BlockBounds check_indices(const MeshView& mesh);

// Throws nk::Error when the mesh has more corners than a Topology's 32-bit corner ids can hold.
void check_corner_count(const MeshView& mesh);

// Runs body(first, end) over [0, count) in parallel chunks of at least `grain` for a mesh of
// parallel_face_threshold faces or more, else at once on the calling thread.
template <typename Body>
void for_chunks(std::size_t count, std::size_t faces, std::size_t grain, const Body& body);

// A partition of [0, vertex_count) into `ranges` contiguous ranges of (nearly) equal size.
struct VertexPartition {
  std::size_t vertex_count = 0, ranges = 1;
  std::uint32_t first(std::size_t r) const { return std::uint32_t(vertex_count * r / ranges); }
  std::uint32_t end(std::size_t r) const { return std::uint32_t(vertex_count * (r + 1) / ranges); }
  friend bool operator==(const VertexPartition&, const VertexPartition&) = default;
};

// The partition for_vertex_ranges makes for nk::thread_count() threads: one range on one thread or
// below parallel_face_threshold faces, else vertex_range_count's.
VertexPartition vertex_partition(std::size_t vertex_count, std::size_t face_count, const BlockBounds& bounds);

// Runs body(r, first_vertex, end_vertex) for each range r of the partition, in parallel (on the
// calling thread when it has one range). Which partition is chosen may depend on the thread
// count; kernels that use it must give each vertex the same result whatever its range (they sum
// in face order).
template <typename Body>
void for_partition(const VertexPartition& partition, const Body& body);

// for_partition(vertex_partition(...)) with body(first_vertex, end_vertex).
template <typename Body>
void for_vertex_ranges(std::size_t vertex_count, std::size_t face_count, const BlockBounds& bounds, const Body& body);

// How many vertex ranges for_vertex_ranges makes on `threads` threads. A task scans every
// block whose vertex bounds meet its range, so extra ranges cost rescanned blocks; they pay
// when the mesh keeps index locality within blocks, because tasks are then scheduled
// dynamically and a thread slowed down by anything else on the machine no longer holds up the
// whole call (measured on a 2-vCPU VM whose CPU 0 runs at ~60% of CPU 1's speed). So: four
// ranges per thread when that rescans at most one extra pass of blocks, else one per thread.
std::size_t vertex_range_count(std::size_t vertex_count, const BlockBounds& bounds, std::size_t threads);

// Whether block b may have a corner in [first, end): false when its bounds or its buckets show it
// has none; true may still be a block with none, whose indices only share a bucket with the range.
inline bool block_touches(const BlockBounds& bounds, std::size_t block, std::uint32_t first, std::uint32_t end) {
  if (!(bounds.max_vertex[block] >= first && bounds.min_vertex[block] < end)) return false;
  // The buckets [first, end) meets, as a mask (first < end here; both are clamped to the last
  // bucket, which only a range reaching past the vertices would pass).
  const unsigned low = std::min(first >> bounds.bucket_shift, 63u);
  const unsigned high = std::min((end - 1) >> bounds.bucket_shift, 63u);
  const std::uint64_t range_buckets = (~std::uint64_t(0) >> (63 - high)) & (~std::uint64_t(0) << low);
  return (bounds.buckets[block] & range_buckets) != 0;
}

// True when block b lies inside [first, end): every vertex it uses is in the range.
inline bool block_inside(const BlockBounds& bounds, std::size_t block, std::uint32_t first, std::uint32_t end) {
  return bounds.min_vertex[block] >= first && bounds.max_vertex[block] < end;
}

// Calls visit(corner, vertex) for every corner whose vertex lies in [first, end), in ascending
// corner order, skipping blocks that cannot contain one.
template <typename Visit>
void for_corners_in_range(const MeshView& mesh, const BlockBounds& bounds, std::uint32_t first, std::uint32_t end,
                          const Visit& visit) {
  const std::size_t faces = mesh.face_count();
  for (std::size_t b = 0; b < bounds.block_count(); ++b) {
    if (!block_touches(bounds, b, first, end)) continue;
    const std::size_t begin = mesh.face_begin(b * faces_per_block);
    const std::size_t stop = mesh.face_begin(std::min(faces, (b + 1) * faces_per_block));
    for (std::size_t c = begin; c < stop; ++c) {
      const std::uint32_t v = mesh.indices[c];
      if (v >= first && v < end) visit(std::uint32_t(c), v);
    }
  }
}

}  // namespace nk::detail

#include "mesh_scan_impl.hpp"

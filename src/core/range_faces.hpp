// Internal to src/core: what a Topology keeps so that the per-frame sums skip the rescans of
// shared blocks (docs/normals.md, Topology reuse).
//
// A task of the vertex sums owns a range of vertices and walks, in order, the blocks whose
// vertex bounds (and buckets, mesh_scan.hpp) meet its range. A block that lies inside the range
// it adds whole; one that reaches beyond it (a block shared with other ranges) it rescans, 16
// faces at a time, for the few faces with a corner in the range. On the 5.2 M sphere with 8
// ranges, 60% of the block visits were such rescans (1341 of 2234 by bounds; 862 of 1755 since
// the buckets), for 1.6 M faces that touch: 15-20% of the time of a one-thread call made to use
// those ranges. The faces do not change from frame to frame, so a
// Topology lists them once, per range, and the sums then visit exactly those faces, in the same
// order: the same terms in the same order for every vertex, so the same bits.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "mesh_scan.hpp"
#include "normalkit/huge_pages.hpp"

namespace nk::detail {

// A stretch of consecutive faces of one shared block that all have a corner in a range: when
// `whole`, every corner of each is in the range (so none needs a test), else some are not.
struct FaceSpan {
  std::uint32_t begin, end;
  bool whole;
};

// Per range r of a partition into `ranges()` ranges: the faces, ascending, of the blocks that
// meet the range without lying inside it (block_inside) that have a corner in the range, as
// spans. On the 5.2 M sphere with 8 ranges, 96% of the 1.6 M faces listed lie in their range
// whole, in stretches of 73 faces on average: as spans they are summed by the loop of the
// blocks inside a range, with no test and no per-face list entry.
struct RangeFaces {
  VertexPartition partition;           // the partition listed for
  std::vector<std::uint32_t> offsets;  // ranges() + 1 offsets into spans; empty: nothing listed
  std::vector<FaceSpan, FillLaterAllocator<FaceSpan>> spans;

  std::size_t ranges() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::span<const FaceSpan> of(std::size_t r) const {
    return std::span<const FaceSpan>(spans).subspan(offsets[r], offsets[r + 1] - offsets[r]);
  }
};

// The listing for `partition`, of a valid triangle mesh with its block bounds; empty when the
// partition has one range, or when the lists would hold more than max_spans spans (12 bytes
// each; at most one per listed face, and a face is listed once per range it reaches into
// beyond its block's, at most 3 times).
RangeFaces list_range_faces(const MeshView& mesh, const BlockBounds& bounds, const VertexPartition& partition,
                            std::size_t max_spans);

// What a Topology keeps for its per-frame vertex sums: the lists (Topology::range_faces) and
// the vertices no face uses (Topology::unused_vertices), each made once, on the first call, and
// the scale of the positions last given (Topology::scale_hint).
struct FrameCache {
  std::once_flag once, unused_once;
  RangeFaces listed;
  std::vector<std::uint32_t> unused;
  std::atomic<float> scale{0};
};

}  // namespace nk::detail

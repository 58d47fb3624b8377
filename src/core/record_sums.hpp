// Internal to src/core: the weighted vertex sums of a triangle mesh in 16-byte records, with the
// cancellation bound applied as each vertex range is finished (docs/normals.md, Sums in 16-byte
// records).
#pragma once

#include <cstdint>
#include <span>

#include "bounded_sums.hpp"
#include "mesh_scan.hpp"

namespace nk::detail {

struct RangeFaces;

struct BoundedSums {
  std::size_t degenerate_faces = 0;
  BoundCounts bound;
};

// What accumulate_vertex_sums (counting terms) followed by normalise_by_bound<TermCounts::counts>
// leaves, bit for bit: out[v] the unit normal where the bound decides, v's sum where it does not
// (flagged in undecided[v]), zero where v has no term. Each vertex range is bounded by the
// longest term its own task evaluated (at least every term of its vertices), so fewer vertices
// may be left undecided than with the mesh's longest. `mesh` is a valid triangle mesh; out and
// undecided have a slot per vertex. listed: a Topology's RangeFaces of this mesh (range_faces.hpp),
// used when they were made for the partition of this call; the result is the same without them.
// used (area weighting only, else null): joined with the box of the positions the terms read,
// those of every vertex a face uses (first_bad is not set: a caller that has not checked the
// positions learns of a NaN from a degenerate face or an undecided vertex, which every face with
// one leaves; docs/normals.md, Topology reuse). out may then hold what came of bad positions.
BoundedSums record_sums_by_bound(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> out, std::uint8_t* undecided, const RangeFaces* listed = nullptr,
                                 PositionBox* used = nullptr);

// The same for any valid mesh (vertex_normals.cpp): record_sums_by_bound on a triangle mesh,
// else the 12-byte scatter with each vertex's terms counted or, given a Topology's
// corner_offsets, with k its corner count, then normalise_by_bound. listed as for
// record_sums_by_bound (triangle meshes only), and used (triangle meshes only: null else).
BoundedSums sums_by_bound(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                          std::span<Vec3> out, std::uint8_t* undecided, const std::uint32_t* corner_offsets = nullptr,
                          const RangeFaces* listed = nullptr, PositionBox* used = nullptr);

}  // namespace nk::detail

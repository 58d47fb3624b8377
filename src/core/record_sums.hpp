// Internal to src/core: the weighted vertex sums of a triangle mesh in 16-byte records, with the
// cancellation bound applied as each vertex range is finished (docs/normals.md, Sums in 16-byte
// records).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "bounded_sums.hpp"
#include "mesh_scan.hpp"

namespace nk {
class Topology;
}

namespace nk::detail {

struct BoundedSums {
  std::size_t degenerate_faces = 0;
  BoundCounts bound;
};

// What accumulate_vertex_sums (counting terms) followed by normalise_by_bound<TermCounts::counts>
// leaves, bit for bit: out[v] the unit normal where the bound decides, v's sum where it does not
// (flagged in undecided[v]), zero where v has no term. Each vertex range is bounded by the
// longest term its own task evaluated (at least every term of its vertices), so fewer vertices
// may be left undecided than with the mesh's longest. `mesh` is a valid triangle mesh; out and
// undecided have a slot per vertex. On more than one thread the faces are split into face ranges
// where those pay (record_sums.cpp), else the vertices into vertex ranges; lists_of: the Topology
// of this mesh, whose RangeFaces (range_faces.hpp) the vertex ranges use -- made then, on first
// use -- when they were made for the partition of this call. The result is the same either way.
BoundedSums record_sums_by_bound(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> out, std::uint8_t* undecided, const Topology* lists_of = nullptr);

// Whether record_sums_by_bound splits this valid triangle mesh into face ranges on the calling
// thread count (for tests: which partition a result came from).
bool face_ranges_apply(const MeshView& mesh, const BlockBounds& bounds);

// record_sums_by_bound from scratch, with the index check folded into the sums: for a triangle
// mesh whose positions and faces are checked but not its indices, on more than one thread. Each
// face range (record_sums.cpp) checks and bounds its blocks' indices just before it sums them,
// so they are read from memory once instead of twice (docs/normals.md, Face ranges). Returns
// the sums, with `bounds` those check_indices returns, or nothing, with out, undecided and
// bounds unspecified: on one thread, below parallel_face_threshold faces, where the face ranges
// would not pay, or when the indices break the ranges' guess or hold one out of range. The
// caller then checks the indices (check_indices throws for a bad one) and sums as usual.
std::optional<BoundedSums> checking_face_range_sums(const MeshView& mesh, Weighting weighting, float scale,
                                                    std::span<Vec3> out, std::uint8_t* undecided, BlockBounds& bounds);

// The same for any valid mesh (vertex_normals.cpp): record_sums_by_bound on a triangle mesh,
// else the 12-byte scatter with each vertex's terms counted or, given a Topology's
// corner_offsets, with k its corner count, then normalise_by_bound. lists_of as for
// record_sums_by_bound (triangle meshes only).
BoundedSums sums_by_bound(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                          std::span<Vec3> out, std::uint8_t* undecided, const std::uint32_t* corner_offsets = nullptr,
                          const Topology* lists_of = nullptr);

}  // namespace nk::detail

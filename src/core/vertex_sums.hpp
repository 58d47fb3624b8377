// Internal to src/core: the weighted sums behind vertex normals, shared by vertex_normals and
// the Topology path (topology_vertex_normals.cpp).
#pragma once

#include <functional>
#include <span>

#include "mesh_scan.hpp"
#include "normalkit/normals.hpp"

namespace nk::detail {

struct SumResult {
  std::size_t degenerate_faces = 0;
  float largest_term = 0;  // the largest |term| of any corner; only summed when magnitudes is empty
};

// sums[v] = sum of the terms of v's corners, and, when `magnitudes` is not empty,
// magnitudes[v] = sum of their lengths, each in ascending face order (so the result does not
// depend on the thread count). Without magnitudes only their largest is kept, and, when `counts`
// is not empty, counts[v] = how many terms v has (corners of non-degenerate faces). `mesh` is valid.
// Triangle meshes have a scatter of their own only for the sums with magnitudes (their bounded
// sums are record_sums.hpp's); without, they take the polygon walk, with the same bits.
SumResult accumulate_vertex_sums(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> sums, std::span<float> magnitudes,
                                 std::span<std::uint32_t> counts = {});

// Normalises sums in place into unit normals, applying the isolated and cancelled fallbacks,
// and fills the counts of `diagnostics`.
void finish_vertex_normals(const MeshView& mesh, Weighting weighting, float scale, std::span<Vec3> sums,
                           std::span<const float> magnitudes, Diagnostics& diagnostics);

// out[v] = the unit normal of the face with the largest term at v (the first in face order on
// ties), for every v with cancelled[v]: the fallback of a cancelling sum. A sequential pass.
void fall_back_to_largest_face(const MeshView& mesh, Weighting weighting, float scale, std::span<Vec3> out,
                               const std::vector<std::uint8_t>& cancelled);

// Vertex normals computed by `compute` on a copy renumbered into `new_to_old` order
// (vertex_order.hpp), whose indices are `indices` with block bounds `bounds`: positions gathered
// in, normals scattered back, one cache miss per vertex each instead of several per corner.
// Every vertex sums the same terms in the same face order, so the result is bitwise the same.
using OrderedNormals = std::function<Diagnostics(const MeshView&, const BlockBounds&, std::span<Vec3>)>;
Diagnostics normals_on_renumbered_copy(const MeshView& mesh, std::span<const std::uint32_t> new_to_old,
                                       std::span<const std::uint32_t> indices, const BlockBounds& bounds,
                                       std::span<Vec3> out, const OrderedNormals& compute);

// Throws nk::Error listing the counts when options.strict and anything was degenerate.
void enforce_strict(const NormalOptions& options, const Diagnostics& diagnostics);

// How a cancellation test by the bound went (bounded_sums.hpp), for tests:
// vertices the bound left undecided, and whether there were so many that the sums were redone.
struct BoundReport {
  std::size_t undecided = 0;
  bool redone = false;
};

// Vertex normals of a valid mesh in its own vertex order: the sums with their lengths, finished.
Diagnostics normals_with_lengths(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> out);

// The same through term counts and the bound of bounded_sums.hpp (the undecided vertices' length
// sums computed exactly, or everything redone by normals_with_lengths when they are too many):
// bitwise the same result, and what vertex_normals uses (docs/normals.md).
Diagnostics normals_with_counts(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                std::span<Vec3> out, BoundReport* report = nullptr);

// vertex_normals over a Topology, for callers that have checked the positions (size, finite)
// and hold their scale: no second pass over them, and options.strict is the caller's to apply.
Diagnostics vertex_normals_of_checked(const Topology& topology, std::span<const Vec3> positions, float scale,
                                      std::span<Vec3> out, const NormalOptions& options, BoundReport* report = nullptr);

// vertex_normals over a Topology for positions of the right size, not checked otherwise: what
// nk::vertex_normals(topology, ...) does but for options.strict (topology_vertex_normals.cpp).
// scale, when given, receives the positions' scale (check_positions).
Diagnostics per_frame_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                              const NormalOptions& options, float* scale = nullptr);

}  // namespace nk::detail

// Internal to src/core: the weighted sums behind vertex normals, shared by vertex_normals and
// the Topology path.
#pragma once

#include <span>

#include "mesh_scan.hpp"
#include "normalkit/normals.hpp"

namespace nk::detail {

// sums[v] = sum of the terms of v's corners, magnitudes[v] = sum of their lengths, each in
// ascending face order (so the result does not depend on the thread count). `mesh` is valid.
void accumulate_vertex_sums(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                            std::span<Vec3> sums, std::span<float> magnitudes, std::size_t& degenerate_faces);

// Normalises sums in place into unit normals, applying the isolated and cancelled fallbacks,
// and fills the counts of `diagnostics`.
void finish_vertex_normals(const MeshView& mesh, Weighting weighting, float scale, std::span<Vec3> sums,
                           std::span<const float> magnitudes, Diagnostics& diagnostics);

// Throws nk::Error listing the counts when options.strict and anything was degenerate.
void enforce_strict(const NormalOptions& options, const Diagnostics& diagnostics);

// vertex_normals over a Topology, for callers that have checked the positions (size, finite)
// and hold their scale: no second pass over them, and options.strict is the caller's to apply.
Diagnostics vertex_normals_of_checked(const Topology& topology, std::span<const Vec3> positions, float scale,
                                      std::span<Vec3> out, const NormalOptions& options);

}  // namespace nk::detail

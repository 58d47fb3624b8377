// Internal to src/core: the order in which the faces visit the vertices, and a renumbering that
// makes it cache-friendly.
//
// A vertex-normal scatter adds every corner's term into its vertex. When consecutive faces use
// nearby vertex numbers (meshes as generators and mesh optimisers leave them) those adds stay
// in the caches; when the numbers are scattered (a renumbered or shuffled mesh) nearly every
// add is a cache miss, and the scatter becomes ten times slower (docs/normals.md, Vertex order).
// Renumbering the vertices in order of first use by the faces restores the locality, and since
// every vertex sums its own corners in face order whatever its number, it changes no result.
#pragma once

#include <cstdint>
#include <span>

#include "normalkit/mesh.hpp"

namespace nk::detail {

// True when the faces visit the vertices in a cache-hostile order. Sampled: up to 16 evenly
// spaced blocks of faces_per_block faces, counting the distinct runs of 16 consecutive vertex
// numbers (192 bytes of positions) their corners fall in. A 4096-face block of a mesh in
// first-use order touches about 2,100 vertices in ~160 such runs; the same block of a shuffled
// mesh touches ~2,100 runs. Poor means more than faces_per_block / 4 runs per block on average.
// Meshes whose vertices fit in the caches (fewer than 2^16) are never poor. `mesh` is valid.
bool visits_vertices_poorly(const MeshView& mesh);

// new_to_old[n] = the n-th vertex in order of first use by the corners, followed by the vertices
// no corner uses, in input order. When `renumbered` is not empty (it then has indices.size()
// entries), renumbered[c] = the new number of indices[c]. Indices must be < vertex_count.
void first_use_order(std::span<const std::uint32_t> indices, std::size_t vertex_count,
                     std::span<std::uint32_t> new_to_old, std::span<std::uint32_t> renumbered);

}  // namespace nk::detail

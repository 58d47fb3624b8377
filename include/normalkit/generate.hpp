// Generated geometry with exact normals: shapes whose true surface normal is known in closed
// form, for tests, accuracy measurements and benchmarks.
#pragma once

#include <cstdint>

#include "normalkit/mesh.hpp"

namespace nk {

// Unit icosphere: the icosahedron with each triangle split into 4, `subdivisions` times, every
// new vertex projected onto the unit sphere. 20 * 4^s triangles, 10 * 4^s + 2 vertices; the
// exact normal at vertex p is p itself. Vertices are numbered in order of first use by the
// faces (cache-friendly, as mesh optimisers leave real assets).
Mesh icosphere(int subdivisions);

// The same vertices randomly renumbered (faces keep their order): a cache-hostile layout.
Mesh shuffle_vertices(const Mesh& mesh, std::uint64_t seed);

}  // namespace nk

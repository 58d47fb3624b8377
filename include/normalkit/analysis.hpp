// What shape a mesh is in: the checks `normalkit info` prints, available to library users.
#pragma once

#include <cstddef>

#include "normalkit/mesh.hpp"

namespace nk {

struct MeshReport {
  std::size_t triangles = 0;           // faces with 3 corners
  std::size_t degenerate_faces = 0;    // zero area (zero Newell vector)
  std::size_t unused_vertices = 0;     // referenced by no face
  std::size_t edges = 0;               // distinct undirected edges {a, b}, a != b
  std::size_t boundary_edges = 0;      // used by exactly one face corner pair
  std::size_t non_manifold_edges = 0;  // used by more than two
  std::size_t inconsistent_edges = 0;  // two faces traverse it in the same direction (winding flips)
  std::size_t components = 0;          // connected components of faces sharing vertices
  Vec3 bounds_min, bounds_max;         // of all positions (zero for an empty mesh)
};

// Validates the mesh (nk::Error on bad input), then counts. Cost: a sort of the edges.
MeshReport analyze(const MeshView& mesh);

}  // namespace nk

// Splitting vertices for the GPU: one vertex per distinct (vertex, normal, texcoord) tuple;
// and merging them back: one vertex per distinct whole vertex tuple (merge_identical_vertices).
//
// A GPU vertex buffer holds one value of each attribute per vertex, but a mesh with sharp edges
// has corners of one vertex that need different normals (and OBJ-style meshes have corners with
// different texcoords). split_vertices gives every such vertex one copy per distinct tuple of
// its corners' values, and nothing else changes:
//
//   - A vertex is split only where its corners carry more than one distinct tuple, and the
//     corners with identical tuples share one copy. Distinct vertices are never merged, even at
//     equal positions (that is welding, nk::weld_vertices, a separate choice).
//   - "Identical" is exact: the float bits of every component are equal, with +0.0 and -0.0
//     counting as equal. No tolerance: corner normals of one smooth fan are computed by one sum
//     and are bitwise equal, and a tolerance would make the result depend on corner order.
//   - New vertices are numbered by old vertex, and the copies of one old vertex in order of the
//     first corner that uses them. So new_to_old is non-decreasing, the first copy of old vertex
//     v is the lowest new vertex mapping to v, and a mesh that needs no split comes out
//     unchanged (vertices referenced by no face are kept, one copy each).
//   - Faces keep their order and their corner order; only the indices change.
//
// Cost: one pass over the corners with per-vertex arrays (no hash table for vertices whose
// corners agree). Measurements and the comparison with meshoptimizer: docs/gpu-output-and-orientation.md.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "normalkit/mesh.hpp"

namespace nk {

// An indexed per-corner attribute, OBJ style: corner c has values[indices[c]]. Empty indices:
// the attribute is not per corner and takes no part in the split.
struct CornerTexcoords {
  std::span<const Vec2> values;
  std::span<const std::uint32_t> indices;
};

// The split as index arrays, for callers with their own buffers.
struct VertexSplit {
  static constexpr std::uint32_t no_corner = 0xffffffffu;
  std::vector<std::uint32_t> indices;        // per corner of the input: its new vertex
  std::vector<std::uint32_t> new_to_old;     // per new vertex: the input vertex it copies
  std::vector<std::uint32_t> source_corner;  // per new vertex: first corner using it (no_corner if unused)
  std::size_t input_vertices = 0;
  std::size_t added_vertices() const { return new_to_old.size() - input_vertices; }
};

// corner_normals has one entry per corner (mesh.indices order). Validates the mesh, the sizes
// and the texcoord indices (nk::Error naming the first bad element).
VertexSplit split_vertices(const MeshView& mesh, std::span<const Vec3> corner_normals,
                           const CornerTexcoords& texcoords = {});

struct SplitMesh {
  Mesh mesh;
  std::vector<std::uint32_t> new_to_old;  // per vertex of `mesh`: the input vertex it copies
};

// The whole mesh, ready for any writer: normals per vertex (normal_indices empty), texcoords
// per vertex (texcoord_indices empty; per-corner texcoords take part in the split), positions,
// per-vertex texcoords and every vertex property (list properties too) copied to each copy of
// their vertex. The input's own normals and normal_indices are replaced. Face data, names,
// comments and extra elements are kept as they are; note that extra elements and OBJ `l`/`p`
// statements that name vertices keep the input numbering (see new_to_old). Unused vertices get
// the normal (0,0,0). Pass the mesh with std::move to avoid a copy.
SplitMesh split_vertices(Mesh mesh, std::span<const Vec3> corner_normals);

// Renumbering vertices: vertex n of the result is vertex new_to_old[n] of `mesh`, which must be
// a permutation of [0, vertex_count) (nk::Error otherwise). Positions, per-vertex normals and
// texcoords and every vertex property move with their vertex; indices are rewritten; faces,
// their order, their corner order and the per-corner streams (normal_indices, texcoord_indices)
// are unchanged. What names vertices outside the faces (OBJ `l`/`p` statements, a PLY "edge"
// element) follows them too (renumber_vertex_references), as in merge_identical_vertices and
// unlike split_vertices: a renumbering maps every vertex to exactly one. The CLI's --reorder uses
// it with meshoptimizer's vertex-fetch order (vertices in order of first use by the faces), which
// makes every per-vertex pass cache-friendly.
Mesh renumber_vertices(Mesh mesh, std::span<const std::uint32_t> new_to_old);

// Merging identical vertices: the inverse of a split, for meshes that came with more vertices
// than they need (a triangle soup: an STL-like OBJ or PLY with three vertices per triangle).
// Two vertices merge when their whole per-vertex tuple is identical: position, per-vertex
// normal, per-vertex texcoords and every vertex property (list properties compare their whole
// lists, length included). "Identical" is as for split_vertices: the bits of every float and
// double are equal, with +0.0 and -0.0 counting as equal; no tolerance. So UV-seam duplicates
// (different texcoords) and the copies a crease split made (different normals) stay apart.
// Per-corner streams (normal_indices, texcoord_indices) belong to corners, not vertices: they
// take no part and are kept as they are.
//
//   - New vertices are numbered in order of first occurrence in the input order, and each takes
//     the values of its first occurrence (new_to_old[n] = the lowest input vertex merged into n).
//     Vertices no face uses are merged like any other.
//   - Faces keep their order and their corner order; only the indices change.
//   - What names vertices outside the faces follows them (renumber_vertex_references), as in
//     renumber_vertices and unlike split_vertices: a merge maps every input vertex to exactly one.
//
// The search is meshoptimizer's meshopt_generateVertexRemapMulti over the packed tuples (chained
// over several calls when a tuple exceeds its 16 streams of 256 bytes). The CLI's --weld uses
// it after the normals. Validates the mesh and the attribute sizes (nk::Error).
Mesh merge_identical_vertices(Mesh mesh, std::vector<std::uint32_t>* new_to_old = nullptr);

// Vertex references outside the faces, rewritten to new numbers: vertex v becomes old_to_new[v].
// These are the vertex indices of OBJ `l` and `p` statements in mesh.obj_extra_statements (kept
// absolute by the reader; the texcoord part of `l v/t` is left alone) and the vertex1 / vertex2
// properties of a PLY element "edge" (the PLY format's own convention). A reference that names
// no vertex of old_to_new is left as it is. For callers that renumber vertices themselves, as the
// CLI does after a split (each vertex to its first copy) before merging.
void renumber_vertex_references(Mesh& mesh, std::span<const std::uint32_t> old_to_new);

// The vertex-fetch order: vertices in order of first use by the faces' corners, then the
// vertices no face uses, in their input order. As new_to_old, for renumber_vertices. The same
// order as meshopt_optimizeVertexFetchRemap, which only takes triangle lists and drops unused
// vertices (both wrong for us), so it is computed here in one pass. Validates the indices.
std::vector<std::uint32_t> first_use_order(const MeshView& mesh);

}  // namespace nk

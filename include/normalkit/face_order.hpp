// Face order for vertex locality: faces reordered so that consecutive faces share vertices, and
// the mesh renumbered accordingly (docs/gpu-output-and-orientation.md, Face order).
//
// normalkit keeps a mesh's face order unless asked: every computation gives the same result in
// any face order up to the rounding of its sums, and keeping the order keeps the bits. This is
// the asking. A scan whose faces come in an order unrelated to where they lie (the subdivided
// elephant of the benchmarks: a vertex's faces up to a million faces apart) makes every
// per-vertex pass a cache miss per corner; in this order its vertex normals take 55-60% less
// time, which pays for the reordering after some tens of frames over a reused Topology. The
// default order is tuned for such CPU passes; FaceOrderFor::Gpu tunes it for a GPU's vertex
// cache instead, for an index buffer a GPU draws.
//
// Use: new_to_old = vertex_cache_face_order(mesh); mesh = renumber_faces(std::move(mesh),
// new_to_old); then, usually, renumber_vertices(mesh, first_use_order(mesh)) (split.hpp), since
// the old vertex numbering follows the old face order.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "normalkit/mesh.hpp"

namespace nk {

// What a face order is for: the size of the FIFO cache the order is made for.
enum class FaceOrderFor {
  // normalkit's per-vertex passes on a CPU (vertex normals, corner normals, a reused Topology):
  // an 8-entry cache, which makes the order sweep the mesh. It measured fastest for those passes,
  // but a GPU's cache then transforms ~1 vertex per triangle, more than the subdivided elephant
  // of the benchmarks as read (0.91).
  CpuPasses,
  // A GPU drawing the index buffer: a 16-entry cache, ~0.6 vertices per triangle on a FIFO of 16,
  // and the fewest of the orders measured on the NVIDIA-, AMD- and Intel-like models of
  // meshoptimizer's analyzer (docs/gpu-output-and-orientation.md, Face order).
  Gpu,
};

// The faces in meshoptimizer's FIFO vertex-cache order (meshopt_optimizeVertexCacheFifo, the
// Tipsify algorithm of Sander, Nehab and Barczak 2007, with the cache of `target`), as
// new_to_old: face n of the reordered mesh is face new_to_old[n]. Polygons take part as fans of
// triangles and keep their place as one face. Validates the mesh (nk::Error).
std::vector<std::uint32_t> vertex_cache_face_order(const MeshView& mesh, FaceOrderFor target = FaceOrderFor::CpuPasses);

// The same for a whole Mesh, reordering within each run of consecutive faces that share their
// material, group, smoothing group and glTF primitive (face_materials, face_groups,
// face_smoothing_groups, face property "gltf_primitive"), so that an OBJ or glTF written after
// it switches material, group and primitive as often as the input did; the runs are ordered in
// parallel, with the same result on any thread count. Also checks that each of those per-face
// arrays is empty or has one entry per face (nk::Error naming it).
std::vector<std::uint32_t> vertex_cache_face_order(const Mesh& mesh, FaceOrderFor target = FaceOrderFor::CpuPasses);

// Renumbering faces: face n of the result is face new_to_old[n] of `mesh`, which must be a
// permutation of [0, face_count) (nk::Error otherwise). Each face keeps its corners in their
// order, with its per-corner streams (normal_indices, texcoord_indices); face properties (list
// properties too), smoothing groups, materials and groups move with their face. Vertices and
// everything per vertex are unchanged. Validates the mesh and the sizes of every per-face and
// per-corner array (nk::Error naming the first that does not fit).
Mesh renumber_faces(Mesh mesh, std::span<const std::uint32_t> new_to_old);

}  // namespace nk

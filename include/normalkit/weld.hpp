// Welding: merging vertices that sit at the same place into one shared vertex.
//
// A triangle soup (STL, or any exporter that split vertices at seams) has no connectivity: three
// vertices per triangle, each stored again by every neighbour. Welding finds the vertices that
// coincide and numbers them once, so that adjacency, smooth normals and manifold checks can see
// which faces meet.
//
// Two rules, chosen by WeldOptions::tolerance:
//   - tolerance 0 (exact): two vertices merge when their coordinates are equal as floats, with
//     +0.0 and -0.0 counting as equal. This is an equivalence relation, so the result does not
//     depend on the order of the vertices beyond the numbering.
//   - tolerance t > 0: distances are compared with t * (bounding-box diagonal). Each vertex, in
//     input order, merges into the first representative (lowest new index) within that distance,
//     or becomes a new representative. By design this is first come, first served: it is not
//     transitive (a and c may both lie within reach of b yet farther than t from each other) and
//     the result depends on the vertex order. A representative never moves; merged vertices take
//     its position, so no vertex moves farther than the tolerance.
//
// New vertices are numbered in order of first occurrence, so welding an already welded mesh is
// the identity.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "normalkit/mesh.hpp"

namespace nk {

struct WeldOptions {
  // Relative to the bounding-box diagonal of the positions; 0 = equal positions only
  // (+0.0 == -0.0). Must be finite and >= 0.
  double tolerance = 0.0;
};

struct Weld {
  std::vector<std::uint32_t> remap;            // old vertex -> new vertex (size = input vertex count)
  std::vector<std::uint32_t> representatives;  // new vertex -> first old vertex mapped to it
  std::size_t merged() const { return remap.size() - representatives.size(); }
};

// nk::Error when a position is not finite (the message names the vertex) or the tolerance is
// negative or not finite.
Weld weld_vertices(std::span<const Vec3> positions, const WeldOptions& options = {});

// Positions inside larger records, as a binary file lays them out (a mapped file, read in place):
// record r starts at data + r * record_bytes and holds per_record positions of three floats in
// the machine's byte order, the first at byte `offset` of the record and the others right after
// it, with no alignment needed. A binary STL's corners are {file + 84, triangles, 50, 12, 3}.
struct PositionRecords {
  const std::byte* data = nullptr;
  std::size_t records = 0;
  std::size_t record_bytes = 0;
  std::size_t offset = 0;
  std::size_t per_record = 1;
  std::size_t size() const { return records * per_record; }
  // Position i: record i / per_record's position i % per_record.
  Vec3 position(std::size_t i) const {
    Vec3 p;
    std::memcpy(&p, data + (i / per_record) * record_bytes + offset + (i % per_record) * sizeof(Vec3), sizeof(Vec3));
    return p;
  }
};

// weld_vertices of the positions in `records` (position i is record i / per_record's position
// i % per_record), without copying them out first. Also nk::Error when there are records that
// cannot hold their positions (record_bytes < offset + 12 * per_record, or per_record 0).
Weld weld_position_records(const PositionRecords& records, const WeldOptions& options = {});

// Rewrites `mesh` through a weld of its positions: positions become those of the representatives,
// indices are mapped through remap, and every per-vertex attribute (normals, texcoords and
// vertex_properties stored per vertex) keeps the value of the representative. Per-corner
// attribute indices (normal_indices, texcoord_indices) and face data are untouched. Faces that
// become degenerate (two corners welded together) are kept: dropping faces is a separate choice.
// nk::Error when weld.remap does not have one entry per vertex or an index is out of range.
void apply_weld(const Weld& weld, Mesh& mesh);

}  // namespace nk

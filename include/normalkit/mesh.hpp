// Mesh geometry as normalkit sees it: non-owning views for algorithms, an owning Mesh for io.
//
// Algorithms take a MeshView (positions + corner indices + optional polygon offsets) and write
// into caller-provided spans, so a caller with its own buffers pays no copy. nk::Mesh owns the
// same arrays plus every attribute a file was read with, so a read–compute–write round trip
// loses nothing.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace nk {

// Standard layout, three floats: a float[3*n] array maps onto std::span<Vec3>.
struct Vec3 {
  float x = 0, y = 0, z = 0;
  friend bool operator==(const Vec3&, const Vec3&) = default;
};
static_assert(sizeof(Vec3) == 3 * sizeof(float));

struct Vec2 {
  float x = 0, y = 0;
  friend bool operator==(const Vec2&, const Vec2&) = default;
};

// A polygon mesh by reference. Face f has corners indices[face_begin(f) .. face_end(f)).
// face_offsets empty: every face is a triangle (indices.size() must be a multiple of 3).
// Otherwise face_offsets has face_count + 1 entries, starts at 0, ends at indices.size().
struct MeshView {
  std::span<const Vec3> positions;
  std::span<const std::uint32_t> indices;
  std::span<const std::uint32_t> face_offsets;

  bool triangles_only() const { return face_offsets.empty(); }
  std::size_t vertex_count() const { return positions.size(); }
  std::size_t face_count() const { return face_offsets.empty() ? indices.size() / 3 : face_offsets.size() - 1; }
  std::size_t face_begin(std::size_t f) const { return face_offsets.empty() ? 3 * f : face_offsets[f]; }
  std::size_t face_end(std::size_t f) const { return face_offsets.empty() ? 3 * f + 3 : face_offsets[f + 1]; }
  std::size_t face_size(std::size_t f) const { return face_end(f) - face_begin(f); }
};

// Checks a MeshView once (index range, face sizes, offsets, finite coordinates) and throws
// nk::Error naming the first bad element. Every algorithm taking a MeshView calls it.
void validate(const MeshView& mesh);

// Scalar type of a property as a file stored it, so a writer can store it back the same way.
enum class ScalarType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

// A named per-element column that the core does not interpret (PLY properties other than
// x y z nx ny nz, colours, scalar fields...). Values are held as double, which represents every
// PLY scalar type exactly. A list property holds concatenated lists with list_offsets
// (element_count + 1 entries).
struct Property {
  std::string name;
  ScalarType type = ScalarType::Float32;
  bool is_list = false;
  ScalarType list_count_type = ScalarType::UInt8;
  std::vector<double> values;
  std::vector<std::uint32_t> list_offsets;
};

// A whole PLY element the mesh model has no place for (edge, material, ...), kept verbatim.
struct ExtraElement {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> properties;
};

// The whole glTF document a mesh was read from (src/io/gltf_source.hpp; opaque here, so this
// header needs no glTF library). Shared and immutable: copies of a Mesh share one document.
struct GltfSource;

// Owning mesh with everything a reader found. Per-corner attribute streams (OBJ style) use an
// index array parallel to `indices`; when the index array is empty and the value array has one
// entry per vertex, the attribute is per vertex (PLY/OFF style).
struct Mesh {
  std::vector<Vec3> positions;
  std::vector<std::uint32_t> indices;
  std::vector<std::uint32_t> face_offsets;  // empty: triangles only

  std::vector<Vec3> normals;                  // per vertex, or indexed by normal_indices
  std::vector<std::uint32_t> normal_indices;  // empty, or one per corner
  std::vector<Vec2> texcoords;
  std::vector<std::uint32_t> texcoord_indices;

  std::vector<Property> vertex_properties;  // each has vertex_count values
  std::vector<Property> face_properties;    // each has face_count values (or lists)
  std::vector<ExtraElement> extra_elements;

  // OBJ organisation. Each is empty or has one entry per face.
  std::vector<std::uint32_t> face_smoothing_groups;  // 0 = "s off"
  std::vector<std::int32_t> face_materials;          // index into material_names, -1 = none
  std::vector<std::int32_t> face_groups;             // index into group_names, -1 = none
  std::vector<std::string> material_names;
  std::vector<std::string> group_names;
  std::vector<std::string> material_libraries;  // OBJ mtllib file names
  std::vector<std::string> comments;            // header comments (OBJ '#', PLY comment, OFF '#')
  std::vector<std::string> obj_info;            // PLY obj_info lines
  // Encoding the file was read with ("ascii", "binary_little_endian", "binary_big_endian"),
  // so a writer can keep it; empty for meshes not read from a file.
  std::string source_encoding;

  // OBJ-specific: what an OBJ file holds beyond the fields above, so writing it back loses nothing.
  // For each entry of group_names, 1 if the file named it with `o` (an object) rather than `g`;
  // empty when no group came from `o`.
  std::vector<std::uint8_t> group_is_object;
  // Statements normalkit does not model (l, p, vp, free-form curves and surfaces, render
  // attributes, unknown keywords), one per statement, continuation lines joined, in file order;
  // the indices of `l` and `p` made absolute. write_obj writes them after the faces.
  std::vector<std::string> obj_extra_statements;

  // PLY/STL-specific: how a PLY file declared its elements, so write_ply stores the mesh back
  // with the same names, types and order. The property declarations of element vertex and
  // element face in file order (name, type, list types; values empty), including the ones read
  // into positions, normals, texcoords and indices; and the element names in file order.
  std::vector<Property> ply_vertex_layout;
  std::vector<Property> ply_face_layout;
  std::vector<std::string> ply_element_order;

  // glTF-specific: the parsed document (materials, nodes, scenes, skins, animations, images,
  // extensions, ...), so write_mesh to .glb/.gltf writes it back with only the geometry of its
  // triangle primitives rebuilt from this Mesh. Null for meshes not read from glTF. The face
  // property "gltf_primitive" says which of the document's primitives each face belongs to.
  std::shared_ptr<const GltfSource> gltf_source;

  MeshView view() const { return {positions, indices, face_offsets}; }
  std::size_t vertex_count() const { return positions.size(); }
  std::size_t face_count() const { return view().face_count(); }
  bool has_per_vertex_normals() const {
    return normal_indices.empty() && !normals.empty() && normals.size() == positions.size();
  }
};

}  // namespace nk

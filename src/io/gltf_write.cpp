// glTF 2.0 output (.glb, .gltf): the document a mesh was read from, with the geometry of its
// triangle primitives rebuilt from the Mesh; or, for meshes from other formats, a minimal
// document of one mesh, one primitive, one node and one scene.
//
// Rebuilding rather than patching: normalkit changes vertex counts (splits at creases, welds),
// so every accessor of a triangle primitive is written afresh from the Mesh, into one new
// binary buffer. Accessors that something else uses (animation samplers, skins, POINTS and
// LINES primitives, EXT_mesh_gpu_instancing) and bufferViews holding images are copied byte for
// byte; accessors and bufferViews nothing references any more are dropped, and every index
// into them renumbered. The JSON is tinygltf's serialisation of the document; the GLB
// container (4.4) and the buffer entry are written here, so the binary data goes straight
// from our buffer to the file with no further copy (tinygltf's GLB writer copies it twice).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <sstream>
#include <unordered_map>

#include "gltf_source.hpp"
#include "io_common.hpp"

namespace nk::io {
namespace {

constexpr std::uint32_t none = 0xffffffffu;

// --- the new binary buffer ----------------------------------------------------------------

struct Output {
  tinygltf::Model model;
  std::vector<unsigned char> binary;  // becomes buffer 0
  std::string name;                   // the output path, for messages

  // Reserves an upper bound of the binary buffer, so that it never grows by copying (a copy
  // would double its peak); capacity never written is never resident either.
  void reserve_for(const Mesh& mesh, std::size_t copied_bytes) {
    std::size_t vertex_bytes = 12 + 12 + 8 + 3;  // POSITION, NORMAL, TEXCOORD_0, padding
    for (const Property& property : mesh.vertex_properties) vertex_bytes += property.is_list ? 0 : 4;
    const std::size_t fanned_corners = 3 * mesh.indices.size();  // polygons fan into at most 3 per corner
    binary.reserve(copied_bytes + mesh.vertex_count() * vertex_bytes + 4 * fanned_corners + 4096);
  }

  // Appends a bufferView at a byte offset that is a multiple of 4 plus `phase` (0..3), so a
  // copied view keeps the alignment its accessors' byteOffsets were chosen for (3.6.2.4).
  // Its `size` bytes are zero, for the caller to fill.
  int add_view(std::size_t size, std::size_t stride, int target, std::size_t phase = 0) {
    while (binary.size() % 4 != phase) binary.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = binary.size();
    view.byteLength = size;
    view.byteStride = stride;
    view.target = target;
    binary.resize(binary.size() + size);
    model.bufferViews.push_back(std::move(view));
    return int(model.bufferViews.size() - 1);
  }
};

// What a rebuilt accessor stores.
struct AccessorSpec {
  int component_type = TINYGLTF_COMPONENT_TYPE_FLOAT;
  int type = TINYGLTF_TYPE_VEC3;
  bool normalized = false;
  bool min_max = false;  // required for POSITION (3.6.2.5, 3.7.2.1) and morph target POSITION
  int target = TINYGLTF_TARGET_ARRAY_BUFFER;
};

bool fits_component(double value, int component_type) {
  if (component_type == TINYGLTF_COMPONENT_TYPE_FLOAT) return true;
  if (value != std::floor(value)) return false;
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return value >= -128 && value <= 127;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return value >= 0 && value <= 255;
    case TINYGLTF_COMPONENT_TYPE_SHORT: return value >= -32768 && value <= 32767;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return value >= 0 && value <= 65535;
    default: return value >= 0 && value <= 4294967295.0;
  }
}

void store_component(unsigned char* to, double value, int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const auto v = std::int8_t(value);
      std::memcpy(to, &v, 1);
      break;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: *to = std::uint8_t(value); break;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const auto v = std::int16_t(value);
      std::memcpy(to, &v, 2);
      break;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const auto v = std::uint16_t(value);
      std::memcpy(to, &v, 2);
      break;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      const auto v = std::uint32_t(value);
      std::memcpy(to, &v, 4);
      break;
    }
    default: {
      const auto v = float(value);
      std::memcpy(to, &v, 4);
      break;
    }
  }
}

// One accessor of `count` elements in its own bufferView, written straight into the binary
// buffer (no staging copy: on a 5 M-triangle mesh those were 250 MB of doubles). value(e, c)
// gives component c of element e as a double, which holds every component type exactly.
// Vertex attribute elements start on 4-byte boundaries (3.6.2.4), so an element of 3 bytes
// (u8 VEC3) or 6 (u16 VEC3) gets a padded byteStride.
template <typename Value>
int add_accessor(Output& out, std::size_t count, const Value& value, const AccessorSpec& spec,
                 const std::string& what) {
  const std::size_t components = gltf::component_count(spec.type), size = gltf::component_size(spec.component_type);
  const std::size_t element = components * size;
  const std::size_t stride = spec.target == TINYGLTF_TARGET_ARRAY_BUFFER ? (element + 3) / 4 * 4 : element;
  tinygltf::Accessor accessor;
  accessor.bufferView = out.add_view(count * stride, stride == element ? 0 : stride, spec.target);
  unsigned char* bytes = out.binary.data() + out.model.bufferViews.back().byteOffset;
  if (spec.min_max && count > 0) {
    accessor.minValues.assign(components, std::numeric_limits<double>::infinity());
    accessor.maxValues.assign(components, -std::numeric_limits<double>::infinity());
  }
  for (std::size_t e = 0; e < count; ++e)
    for (std::size_t c = 0; c < components; ++c) {
      double v = value(e, c);
      if (!fits_component(v, spec.component_type))
        fail(out.name, fmt::format("write_gltf: {}: value {} of element {} does not fit {}", what, v, e,
                                   gltf::component_type_name(spec.component_type)));
      store_component(bytes + e * stride + c * size, v, spec.component_type);
      if (accessor.minValues.empty()) continue;
      // Bounds of the stored values: floats as stored (float, then widened exactly to double).
      if (spec.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT) v = double(float(v));
      accessor.minValues[c] = std::min(accessor.minValues[c], v);
      accessor.maxValues[c] = std::max(accessor.maxValues[c], v);
    }
  accessor.byteOffset = 0;
  accessor.componentType = spec.component_type;
  accessor.type = spec.type;
  accessor.normalized = spec.normalized;
  accessor.count = count;
  out.model.accessors.push_back(std::move(accessor));
  return int(out.model.accessors.size() - 1);
}

// Smallest index type that holds `largest`, never below `preferred`. The largest value of each
// type is reserved for primitive restart and must not occur (3.7.2.1).
int index_type_for(std::uint32_t largest, int preferred) {
  int type = preferred;
  if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && largest >= 255) type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && largest >= 65535) type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  return type;
}

int add_indices(Output& out, std::span<const std::uint32_t> corners, int preferred, const std::string& what) {
  const std::uint32_t largest = corners.empty() ? 0 : *std::max_element(corners.begin(), corners.end());
  const AccessorSpec spec{index_type_for(largest, preferred), TINYGLTF_TYPE_SCALAR, false, false,
                          TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER};
  return add_accessor(
      out, corners.size(), [&](std::size_t e, std::size_t) { return double(corners[e]); }, spec, what);
}

// POSITION, NORMAL (VEC3) and TEXCOORD_0 (VEC2) of the given vertices, as FLOAT.
int add_vec3_accessor(Output& out, const std::vector<Vec3>& data, const std::vector<std::uint32_t>& vertices,
                      bool min_max, const std::string& what) {
  return add_accessor(
      out, vertices.size(),
      [&](std::size_t e, std::size_t c) {
        const Vec3& p = data[vertices[e]];
        return double(c == 0 ? p.x : c == 1 ? p.y : p.z);
      },
      {.min_max = min_max}, what);
}
int add_texcoord_accessor(Output& out, const Mesh& mesh, const std::vector<std::uint32_t>& vertices,
                          const std::string& what) {
  return add_accessor(
      out, vertices.size(),
      [&](std::size_t e, std::size_t c) {
        const Vec2& t = mesh.texcoords[vertices[e]];
        return double(c == 0 ? t.x : t.y);
      },
      {.type = TINYGLTF_TYPE_VEC2}, what);
}

// --- checks on the mesh ---------------------------------------------------------------------

void validate_for_gltf(const Mesh& mesh, const std::string& name) {
  if (mesh.positions.empty())
    fail(name, "write_gltf: the mesh has no vertices; a glTF accessor needs at least one element");
  if (!mesh.normal_indices.empty())
    fail(name,
         "write_gltf: the mesh has per-corner normals (normal_indices), but glTF stores one normal per vertex: split "
         "vertices first (nk::split_vertices) so that each vertex has one normal");
  if (!mesh.texcoord_indices.empty())
    fail(name,
         "write_gltf: the mesh has per-corner texcoords (texcoord_indices), but glTF stores one texcoord per vertex: "
         "split "
         "vertices first (nk::split_vertices)");
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size())
    fail(name, fmt::format("write_gltf: the mesh has {} normals for {} vertices", mesh.normals.size(),
                           mesh.positions.size()));
  if (!mesh.texcoords.empty() && mesh.texcoords.size() != mesh.positions.size())
    fail(name, fmt::format("write_gltf: the mesh has {} texcoords for {} vertices", mesh.texcoords.size(),
                           mesh.positions.size()));
  try {
    validate(mesh.view());
  } catch (const Error& error) {
    fail(name, std::string("write_gltf: ") + error.what());
  }
}

// Faces as triangles, polygons fanned from their first corner (c0 c1 c2, c0 c2 c3, ...).
void append_fan(const Mesh& mesh, std::size_t face, std::vector<std::uint32_t>& corners) {
  const MeshView view = mesh.view();
  const std::size_t begin = view.face_begin(face), end = view.face_end(face);
  for (std::size_t c = begin + 1; c + 1 < end; ++c)
    corners.insert(corners.end(), {mesh.indices[begin], mesh.indices[c], mesh.indices[c + 1]});
}

// The corners of the fans (3 per triangle) of the faces for_each_face(visit) visits, reserved at
// their exact count first: on a 5 M-triangle mesh a growing vector would copy up to 63 MB and
// touch half as much again.
template <typename ForEachFace>
std::vector<std::uint32_t> fanned_corners(const Mesh& mesh, const ForEachFace& for_each_face) {
  const MeshView view = mesh.view();
  std::size_t count = 0;
  for_each_face([&](std::size_t f) { count += 3 * (view.face_size(f) - 2); });
  std::vector<std::uint32_t> corners;
  corners.reserve(count);
  for_each_face([&](std::size_t f) { append_fan(mesh, f, corners); });
  return corners;
}

// --- minimal document for meshes not read from glTF -------------------------------------------

Output minimal_document(const Mesh& mesh, const std::string& name) {
  Output out;
  out.name = name;
  out.reserve_for(mesh, 0);
  out.model.asset.version = "2.0";
  out.model.asset.generator = "normalkit";
  std::vector<std::uint32_t> vertices(mesh.vertex_count());
  for (std::size_t v = 0; v < vertices.size(); ++v) vertices[v] = std::uint32_t(v);
  tinygltf::Primitive primitive;
  primitive.attributes["POSITION"] = add_vec3_accessor(out, mesh.positions, vertices, true, "POSITION");
  if (mesh.has_per_vertex_normals())
    primitive.attributes["NORMAL"] = add_vec3_accessor(out, mesh.normals, vertices, false, "NORMAL");
  if (!mesh.texcoords.empty())
    primitive.attributes["TEXCOORD_0"] = add_texcoord_accessor(out, mesh, vertices, "TEXCOORD_0");
  // A triangle mesh's fans are its index buffer as it is.
  const bool triangles = mesh.view().triangles_only();
  std::vector<std::uint32_t> fans;
  if (!triangles)
    fans = fanned_corners(mesh, [&](const auto& visit) {
      for (std::size_t f = 0; f < mesh.face_count(); ++f) visit(f);
    });
  const std::span<const std::uint32_t> corners = triangles ? mesh.indices : fans;
  if (corners.empty()) {
    primitive.mode = TINYGLTF_MODE_POINTS;  // a point cloud (3.7.2.1)
  } else {
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    primitive.indices = add_indices(out, corners, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, "indices");
  }
  tinygltf::Mesh gltf_mesh;
  gltf_mesh.primitives.push_back(std::move(primitive));
  out.model.meshes.push_back(std::move(gltf_mesh));
  tinygltf::Node node;
  node.mesh = 0;
  out.model.nodes.push_back(std::move(node));
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  out.model.scenes.push_back(std::move(scene));
  out.model.defaultScene = 0;
  return out;
}

// --- the source document: what is kept, renumbered ------------------------------------------

bool is_triangle_mode(int mode) {
  return mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP || mode == TINYGLTF_MODE_TRIANGLE_FAN;
}

constexpr const char* instancing = "EXT_mesh_gpu_instancing";

// Calls visit(accessor index, what) for every accessor reference the rebuild does not replace.
template <typename Visit>
void for_each_kept_reference(tinygltf::Model& model, Visit&& visit) {
  for (std::size_t a = 0; a < model.animations.size(); ++a)
    for (std::size_t s = 0; s < model.animations[a].samplers.size(); ++s) {
      tinygltf::AnimationSampler& sampler = model.animations[a].samplers[s];
      visit(sampler.input, fmt::format("animation {} sampler {} input", a, s));
      visit(sampler.output, fmt::format("animation {} sampler {} output", a, s));
    }
  for (std::size_t s = 0; s < model.skins.size(); ++s)
    if (model.skins[s].inverseBindMatrices >= 0)
      visit(model.skins[s].inverseBindMatrices, fmt::format("skin {} inverseBindMatrices", s));
  for (std::size_t m = 0; m < model.meshes.size(); ++m)
    for (std::size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      tinygltf::Primitive& primitive = model.meshes[m].primitives[p];
      if (is_triangle_mode(primitive.mode)) continue;
      const std::string where = fmt::format("mesh {} primitive {}", m, p);
      for (auto& [key, index] : primitive.attributes) visit(index, fmt::format("{} {}", where, key));
      if (primitive.indices >= 0) visit(primitive.indices, where + " indices");
      for (auto& target : primitive.targets)
        for (auto& [key, index] : target) visit(index, fmt::format("{} target {}", where, key));
    }
}

// EXT_mesh_gpu_instancing keeps accessor indices inside a node extension (an opaque Value).
void remap_instancing(tinygltf::Model& model, const std::vector<int>& map, const std::string& name,
                      std::vector<bool>* mark) {
  for (std::size_t n = 0; n < model.nodes.size(); ++n) {
    auto found = model.nodes[n].extensions.find(instancing);
    if (found == model.nodes[n].extensions.end() || !found->second.IsObject() || !found->second.Has("attributes"))
      continue;
    const tinygltf::Value& attributes = found->second.Get("attributes");
    tinygltf::Value::Object remapped;
    for (const std::string& key : attributes.Keys()) {
      const int index = attributes.Get(key).GetNumberAsInt();
      if (index < 0 || std::size_t(index) >= (mark ? mark->size() : map.size()))
        fail(name, fmt::format("write_gltf: node {} {} attribute {} refers to accessor {}, which does not exist", n,
                               instancing, key, index));
      if (mark) (*mark)[std::size_t(index)] = true;
      remapped[key] = tinygltf::Value(mark ? index : map[std::size_t(index)]);
    }
    tinygltf::Value::Object extension = found->second.Get<tinygltf::Value::Object>();
    extension["attributes"] = tinygltf::Value(std::move(remapped));
    found->second = tinygltf::Value(std::move(extension));
  }
}

// `accessor_view`: keep the old offset modulo 4, which its accessors' byteOffsets rely on
// (3.6.2.4); views of images start 4-aligned.
int copy_view(Output& out, const tinygltf::Model& source, int view, std::vector<int>& view_map, const std::string& what,
              bool accessor_view = true) {
  if (view < 0) return view;
  if (view_map.size() > std::size_t(view) && view_map[std::size_t(view)] >= 0) return view_map[std::size_t(view)];
  const gltf::ViewBytes bytes = gltf::view_bytes(source, view, out.name, "write_gltf: " + what);
  const tinygltf::BufferView& old = source.bufferViews[std::size_t(view)];
  const int copy = out.add_view(bytes.size, old.byteStride, old.target, accessor_view ? old.byteOffset % 4 : 0);
  if (bytes.size > 0) std::memcpy(out.binary.data() + out.model.bufferViews.back().byteOffset, bytes.data, bytes.size);
  out.model.bufferViews.back().name = old.name;
  out.model.bufferViews.back().extras = old.extras;
  view_map[std::size_t(view)] = copy;
  return copy;
}

// Copies the kept accessors (and the views they and the images use) into `out`, renumbering
// every reference in out.model. Returns nothing: references are updated in place.
void keep_unrebuilt_data(Output& out, const tinygltf::Model& source) {
  const std::size_t accessor_count = source.accessors.size();
  std::vector<bool> kept(accessor_count, false);
  for_each_kept_reference(out.model, [&](int& index, const std::string& what) {
    if (index < 0 || std::size_t(index) >= accessor_count)
      fail(out.name,
           fmt::format("write_gltf: {} refers to accessor {}, but the document has {}", what, index, accessor_count));
    kept[std::size_t(index)] = true;
  });
  remap_instancing(out.model, {}, out.name, &kept);
  std::vector<int> accessor_map(accessor_count, -1), view_map(source.bufferViews.size(), -1);
  for (std::size_t a = 0; a < accessor_count; ++a) {
    if (!kept[a]) continue;
    tinygltf::Accessor accessor = source.accessors[a];
    const std::string what = fmt::format("accessor {}", a);
    accessor.bufferView = copy_view(out, source, accessor.bufferView, view_map, what);
    if (accessor.sparse.isSparse) {
      accessor.sparse.indices.bufferView =
          copy_view(out, source, accessor.sparse.indices.bufferView, view_map, what + " sparse indices");
      accessor.sparse.values.bufferView =
          copy_view(out, source, accessor.sparse.values.bufferView, view_map, what + " sparse values");
    }
    out.model.accessors.push_back(std::move(accessor));
    accessor_map[a] = int(out.model.accessors.size() - 1);
  }
  for_each_kept_reference(out.model, [&](int& index, const std::string&) { index = accessor_map[std::size_t(index)]; });
  remap_instancing(out.model, accessor_map, out.name, nullptr);
  for (std::size_t i = 0; i < out.model.images.size(); ++i)
    out.model.images[i].bufferView =
        copy_view(out, source, out.model.images[i].bufferView, view_map, fmt::format("image {}", i), false);
}

// --- the source document: triangle primitives rebuilt ----------------------------------------

// The mesh's vertex properties by name, each checked to hold one value per vertex.
std::unordered_map<std::string, const Property*> properties_by_name(const Mesh& mesh, const std::string& name) {
  std::unordered_map<std::string, const Property*> found;
  for (const Property& property : mesh.vertex_properties) {
    if (property.is_list || property.values.size() != mesh.vertex_count())
      fail(name,
           fmt::format("write_gltf: vertex property '{}' does not hold one value per vertex ({} values, {} vertices)",
                       property.name, property.values.size(), mesh.vertex_count()));
    found.emplace(property.name, &property);
  }
  return found;
}

// The faces of each triangle primitive, from face property gltf_primitive.
std::vector<std::vector<std::uint32_t>> faces_by_primitive(const Mesh& mesh, const GltfSource& source,
                                                           const std::string& name) {
  const Property* which = nullptr;
  for (const Property& property : mesh.face_properties)
    if (property.name == gltf::primitive_property) which = &property;
  if (!which)
    fail(name,
         "write_gltf: the mesh was read from glTF but has no face property 'gltf_primitive', which says the glTF "
         "primitive of "
         "each face");
  if (which->is_list || which->values.size() != mesh.face_count())
    fail(name, fmt::format("write_gltf: face property 'gltf_primitive' has {} values, but the mesh has {} faces",
                           which->values.size(), mesh.face_count()));
  // Counted first, so that each list is allocated once at its size.
  std::vector<std::size_t> counts(source.primitives.size(), 0);
  for (std::size_t f = 0; f < which->values.size(); ++f) {
    const double k = which->values[f];
    if (!(k >= 0 && k < double(counts.size()) && k == std::floor(k)))
      fail(name,
           fmt::format("write_gltf: face {} has gltf_primitive {}, but the glTF document has {} triangle primitives", f,
                       k, counts.size()));
    ++counts[std::size_t(k)];
  }
  std::vector<std::vector<std::uint32_t>> faces(counts.size());
  for (std::size_t k = 0; k < faces.size(); ++k) faces[k].reserve(counts[k]);
  for (std::size_t f = 0; f < which->values.size(); ++f)
    faces[std::size_t(which->values[f])].push_back(std::uint32_t(f));
  return faces;
}

struct PrimitiveBuild {
  const Mesh& mesh;
  const std::unordered_map<std::string, const Property*>& properties;
  std::vector<std::uint32_t> vertices;  // mesh vertices of this primitive, ascending
};

// The properties "KEY.x" ... holding the components of attribute KEY, or nothing when one is
// missing (the attribute was removed from the mesh, so it is left out, as PLY does with removed
// properties).
std::optional<std::vector<const Property*>> property_columns(const PrimitiveBuild& build, const std::string& key,
                                                             int type) {
  std::vector<const Property*> columns;
  for (std::size_t c = 0; c < gltf::component_count(type); ++c) {
    const auto found = build.properties.find(key + gltf::component_suffix(type, c));
    if (found == build.properties.end()) return std::nullopt;
    columns.push_back(found->second);
  }
  return columns;
}

// One attribute of a rebuilt primitive: POSITION, NORMAL and TEXCOORD_0 from the Mesh's own
// arrays when it has them (as FLOAT), everything else from vertex properties with the
// original accessor's component type, type and normalized flag.
std::optional<int> rebuild_attribute(Output& out, const PrimitiveBuild& build, const tinygltf::Accessor& original,
                                     const std::string& key, const std::string& property_key, bool target,
                                     const std::string& what) {
  const Mesh& mesh = build.mesh;
  if (!target && key == "POSITION") return add_vec3_accessor(out, mesh.positions, build.vertices, true, what);
  if (!target && key == "NORMAL" && mesh.has_per_vertex_normals())
    return add_vec3_accessor(out, mesh.normals, build.vertices, false, what);
  if (!target && key == "TEXCOORD_0" && !mesh.texcoords.empty())
    return add_texcoord_accessor(out, mesh, build.vertices, what);
  const std::optional<std::vector<const Property*>> columns = property_columns(build, property_key, original.type);
  if (!columns) return std::nullopt;
  // Morph target POSITION accessors need min and max (3.7.2.2); others keep theirs if they had them.
  const bool min_max = (target && key == "POSITION") || !original.minValues.empty();
  const AccessorSpec spec{original.componentType, original.type, original.normalized, min_max,
                          TINYGLTF_TARGET_ARRAY_BUFFER};
  return add_accessor(
      out, build.vertices.size(),
      [&](std::size_t e, std::size_t c) { return (*columns)[c]->values[build.vertices[e]]; }, spec,
      what + " (vertex property " + property_key + gltf::component_suffix(original.type, 0) + "...)");
}

void rebuild_primitive(Output& out, const tinygltf::Model& source, const GltfSource::Primitive& ref,
                       PrimitiveBuild& build, std::span<const std::uint32_t> corners) {
  const tinygltf::Primitive& original = source.meshes[std::size_t(ref.mesh)].primitives[std::size_t(ref.primitive)];
  tinygltf::Primitive& primitive = out.model.meshes[std::size_t(ref.mesh)].primitives[std::size_t(ref.primitive)];
  const std::string where = fmt::format("mesh {} primitive {}", ref.mesh, ref.primitive);
  primitive.attributes.clear();
  for (const auto& [key, index] : original.attributes) {
    const auto id = rebuild_attribute(out, build, source.accessors[std::size_t(index)], key, key, false,
                                      fmt::format("{} {}", where, key));
    if (id) primitive.attributes[key] = *id;
  }
  if (!primitive.attributes.count("NORMAL") && build.mesh.has_per_vertex_normals())
    primitive.attributes["NORMAL"] =
        add_vec3_accessor(out, build.mesh.normals, build.vertices, false, where + " NORMAL");
  if (!primitive.attributes.count("TEXCOORD_0") && !build.mesh.texcoords.empty())
    primitive.attributes["TEXCOORD_0"] = add_texcoord_accessor(out, build.mesh, build.vertices, where + " TEXCOORD_0");
  for (std::size_t t = 0; t < original.targets.size(); ++t) {
    primitive.targets[t].clear();
    for (const auto& [key, index] : original.targets[t]) {
      const std::string property_key = fmt::format("target{}.{}", t, key);
      const auto id = rebuild_attribute(out, build, source.accessors[std::size_t(index)], key, property_key, true,
                                        fmt::format("{} target {} {}", where, t, key));
      if (id) primitive.targets[t][key] = *id;
    }
  }
  // Non-indexed stays non-indexed when every vertex is used once, in order (3.7.2.1).
  bool identity = original.indices < 0 && corners.size() == build.vertices.size();
  for (std::size_t c = 0; identity && c < corners.size(); ++c) identity = corners[c] == c;
  const int preferred = original.indices >= 0 ? source.accessors[std::size_t(original.indices)].componentType
                                              : TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  primitive.indices = identity ? -1 : add_indices(out, corners, preferred, where + " indices");
  primitive.mode = TINYGLTF_MODE_TRIANGLES;  // strips and fans were read as triangle lists
}

void rebuild_triangle_primitives(Output& out, const Mesh& mesh, const GltfSource& source) {
  const auto properties = properties_by_name(mesh, out.name);
  const auto faces = faces_by_primitive(mesh, source, out.name);
  const MeshView view = mesh.view();
  std::vector<std::uint32_t> local(mesh.vertex_count(), none);
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const GltfSource::Primitive& ref = source.primitives[k];
    if (faces[k].empty())
      fail(out.name,
           fmt::format(
               "write_gltf: no face belongs to glTF primitive {} (mesh {} primitive {}); a glTF primitive needs at "
               "least one triangle",
               k, ref.mesh, ref.primitive));
    // The primitive's vertices, ascending: marked, then collected over the range the corners
    // span (a primitive's vertices are a compact block of the mesh's, so this is linear where
    // sorting the corners was a second of a 5 M-triangle GLB write).
    PrimitiveBuild build{mesh, properties, {}};
    std::uint32_t lowest = std::numeric_limits<std::uint32_t>::max(), highest = 0;
    for (const std::uint32_t f : faces[k])
      for (std::size_t c = view.face_begin(f); c < view.face_end(f); ++c) {
        const std::uint32_t v = mesh.indices[c];
        local[v] = 0;
        lowest = std::min(lowest, v), highest = std::max(highest, v);
      }
    build.vertices.reserve(std::size_t(highest - lowest) + 1);  // faces[k] is not empty
    for (std::size_t v = lowest; v <= highest; ++v)
      if (local[v] == 0) build.vertices.push_back(std::uint32_t(v));
    // A triangle primitive holding every face and every vertex (a document of one primitive)
    // has the mesh's index buffer as its corners: no copy of it.
    if (view.triangles_only() && faces[k].size() == mesh.face_count() && build.vertices.size() == mesh.vertex_count()) {
      rebuild_primitive(out, source.model, ref, build, mesh.indices);
    } else {
      for (std::size_t i = 0; i < build.vertices.size(); ++i) local[build.vertices[i]] = std::uint32_t(i);
      std::vector<std::uint32_t> corners = fanned_corners(mesh, [&](const auto& visit) {
        for (const std::uint32_t f : faces[k]) visit(f);
      });
      for (std::uint32_t& corner : corners) corner = local[corner];
      rebuild_primitive(out, source.model, ref, build, corners);
    }
    for (const std::uint32_t v : build.vertices) local[v] = none;
  }
}

Output rebuilt_document(const Mesh& mesh, const GltfSource& source, const std::string& name) {
  Output out;
  out.name = name;
  const tinygltf::Model& in = source.model;
  // Everything but the binary data, which is rebuilt.
  tinygltf::Model& model = out.model;
  model.animations = in.animations;
  model.materials = in.materials;
  model.meshes = in.meshes;
  model.nodes = in.nodes;
  model.textures = in.textures;
  model.images = in.images;
  model.skins = in.skins;
  model.samplers = in.samplers;
  model.cameras = in.cameras;
  model.scenes = in.scenes;
  model.lights = in.lights;
  model.defaultScene = in.defaultScene;
  model.extensionsUsed = in.extensionsUsed;
  model.extensionsRequired = in.extensionsRequired;
  model.asset = in.asset;
  model.extras = in.extras;
  model.extensions = in.extensions;
  std::size_t kept_bytes = 0;  // at most what the source's buffers hold
  for (const tinygltf::Buffer& buffer : in.buffers) kept_bytes += buffer.data.size();
  out.reserve_for(mesh, kept_bytes);
  keep_unrebuilt_data(out, in);
  rebuild_triangle_primitives(out, mesh, source);
  return out;
}

// --- serialisation --------------------------------------------------------------------------

std::string base64(const unsigned char* data, std::size_t size) {
  static constexpr char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string text;
  text.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::uint32_t b0 = data[i], b1 = i + 1 < size ? data[i + 1] : 0, b2 = i + 2 < size ? data[i + 2] : 0;
    const std::uint32_t triple = b0 << 16 | b1 << 8 | b2;
    text += alphabet[triple >> 18 & 63];
    text += alphabet[triple >> 12 & 63];
    text += i + 1 < size ? alphabet[triple >> 6 & 63] : '=';
    text += i + 2 < size ? alphabet[triple & 63] : '=';
  }
  return text;
}

// Relative URI of a file name: unreserved characters as they are, others percent-encoded (3.2).
std::string uri_of(const std::string& file_name) {
  std::string uri;
  for (const unsigned char c : file_name) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~')
      uri += char(c);
    else
      uri += fmt::format("%{:02X}", c);
  }
  return uri;
}

// Images read from a data: URI hold their encoded bytes (gltf_read.cpp): back into a data: URI.
// Images with a uri keep it (return false); images in a bufferView never reach this callback.
bool write_image_uri(const std::string*, const std::string*, const tinygltf::Image* image, bool, std::string* uri,
                     void*) {
  if (!image->uri.empty() || image->image.empty()) return false;
  const std::string mime = image->mimeType.empty() ? "application/octet-stream" : image->mimeType;
  *uri = "data:" + mime + ";base64," + base64(image->image.data(), image->image.size());
  return true;
}

// The document as JSON, with "buffers" holding one buffer of `byte_length` bytes at `uri`
// (no uri: the GLB BIN chunk). tinygltf serialises everything else; the buffer entry is added
// here because its stream writer always embeds buffers as data: URIs.
std::string document_json(Output& out, bool pretty, const std::string& uri) {
  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(write_image_uri, nullptr);
  std::ostringstream stream;
  writer.WriteGltfSceneToStream(&out.model, stream, pretty, false);
  std::string json = stream.str();
  const std::size_t close = json.rfind('}');
  if (close == std::string::npos) fail(out.name, "write_gltf: tinygltf wrote no JSON object");
  if (out.binary.empty()) return json;
  std::string buffer = fmt::format(R"({{"byteLength":{})", out.binary.size());
  if (!uri.empty()) buffer += fmt::format(R"(,"uri":"{}")", uri);
  buffer += "}";
  json.insert(close, pretty ? ",\n  \"buffers\": [" + buffer + "]\n" : R"(,"buffers":[)" + buffer + "]");
  return json;
}

void put_u32(Writer& writer, std::uint32_t value) { writer.write_bytes(&value, 4); }

// 4.4: header (magic, version 2, total length), JSON chunk padded with spaces, BIN chunk padded
// with zeros; both chunk lengths multiples of 4.
void write_glb(Writer& writer, const std::string& json, const std::vector<unsigned char>& binary,
               const std::string& name) {
  const std::uint64_t json_length = (json.size() + 3) / 4 * 4, bin_length = (binary.size() + 3) / 4 * 4;
  const std::uint64_t total = 12 + 8 + json_length + (binary.empty() ? 0 : 8 + bin_length);
  if (total > std::numeric_limits<std::uint32_t>::max())
    fail(name, fmt::format("write_gltf: the GLB would have {} bytes; a GLB holds less than 4 GiB", total));
  writer.write("glTF");
  put_u32(writer, 2);
  put_u32(writer, std::uint32_t(total));
  put_u32(writer, std::uint32_t(json_length));
  put_u32(writer, 0x4E4F534A);
  writer.write(json);
  writer.write(std::string(json_length - json.size(), ' '));
  if (binary.empty()) return;
  put_u32(writer, std::uint32_t(bin_length));
  put_u32(writer, 0x004E4942);
  writer.write_bytes(binary.data(), binary.size());
  writer.write(std::string(bin_length - binary.size(), '\0'));
}

}  // namespace

void write_gltf(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options, bool binary) {
  const std::string name = path.string();
  validate_for_gltf(mesh, name);
  Output out = mesh.gltf_source ? rebuilt_document(mesh, *mesh.gltf_source, name) : minimal_document(mesh, name);
  if (binary) {
    const std::string json = document_json(out, false, "");
    write_atomically(path, [&](Writer& writer) { write_glb(writer, json, out.binary, name); });
    return;
  }
  std::string uri;
  if (options.gltf_embed_buffers) {
    uri = "data:application/octet-stream;base64," + base64(out.binary.data(), out.binary.size());
  } else if (!out.binary.empty()) {
    // NAME.bin beside NAME.gltf, written (atomically) first so the JSON never names a missing file.
    std::filesystem::path bin = path;
    bin.replace_extension(".bin");
    write_atomically(bin, [&](Writer& writer) { writer.write_bytes(out.binary.data(), out.binary.size()); });
    uri = uri_of(bin.filename().string());
  }
  const std::string json = document_json(out, true, uri);
  write_atomically(path, [&](Writer& writer) { writer.write(json); });
}

}  // namespace nk::io

// glTF 2.0 input (.glb and .gltf): the triangle primitives of every mesh as one nk::Mesh, the
// whole document kept on it (Mesh::gltf_source) so that writing loses nothing.
//
// Parsing the JSON and resolving buffers (GLB BIN chunk, data: URIs, external .bin files) is
// tinygltf's; normalkit checks the GLB container itself first (4.4 "Binary glTF Layout"), because
// its messages then name the byte, and reads every accessor through gltf::read_accessor, which
// checks offsets, strides and counts against the bytes that exist (tinygltf does not).
//
// What goes where (docs/io-gltf.md has the full table):
//   primitives of mode TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN (3.7.2.1) -> faces, as triangles,
//     each with face property "gltf_primitive"; vertices of different primitives stay apart;
//   POSITION -> positions; NORMAL -> normals and TEXCOORD_0 -> texcoords when every triangle
//     primitive has them; every other attribute, and morph target t's attributes, as vertex
//     properties "NAME.x" ... ("target<t>.NAME.x" for targets) with the stored component values;
//   POINTS and LINES primitives, and everything else in the document -> only in gltf_source.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include <sys/stat.h>

#include "gltf_source.hpp"
#include "io_common.hpp"

namespace nk {
namespace {

// --- GLB container (4.4): 12-byte header, then chunks of (length, type, data) -------------

constexpr std::uint32_t glb_magic = 0x46546C67;  // "glTF"
constexpr std::uint32_t chunk_json = 0x4E4F534A;
constexpr std::uint32_t chunk_bin = 0x004E4942;

std::uint32_t load_u32(std::string_view bytes, std::size_t at) {
  std::uint32_t value;
  std::memcpy(&value, bytes.data() + at, 4);
  return value;
}

bool is_glb(std::string_view bytes) { return bytes.size() >= 4 && load_u32(bytes, 0) == glb_magic; }

// tinygltf repeats these checks loosely (it once read past a BIN chunk's end); after them its
// view of the container is always in bounds.
void check_glb(std::string_view bytes, const std::string& name) {
  if (bytes.size() < 12)
    io::fail_at_byte(name, 0, fmt::format("a GLB header has 12 bytes, but the file has {}", bytes.size()));
  if (const std::uint32_t version = load_u32(bytes, 4); version != 2)
    io::fail_at_byte(name, 4, fmt::format("GLB version {} is not supported (expected 2)", version));
  if (const std::uint32_t length = load_u32(bytes, 8); length != bytes.size())
    io::fail_at_byte(name, 8,
                     fmt::format("the GLB header declares {} bytes, but the file has {}", length, bytes.size()));
  std::size_t at = 12;
  for (int chunk = 0; at < bytes.size(); ++chunk) {
    if (bytes.size() - at < 8) io::fail_at_byte(name, at, "the file ends inside a chunk header");
    const std::uint32_t length = load_u32(bytes, at), type = load_u32(bytes, at + 4);
    if (length > bytes.size() - at - 8)
      io::fail_at_byte(name, at,
                       fmt::format("chunk {} declares {} bytes, but only {} follow its header", chunk, length,
                                   bytes.size() - at - 8));
    // "The start and the end of each chunk MUST be aligned to a 4-byte boundary" (4.4.3.1).
    if (length % 4 != 0)
      io::fail_at_byte(name, at, fmt::format("chunk {} has {} bytes, not a multiple of 4", chunk, length));
    if (chunk == 0 && type != chunk_json)
      io::fail_at_byte(name, at + 4,
                       fmt::format("the first chunk has type 0x{:08X}; it must be JSON (0x4E4F534A)", type));
    if (chunk == 0 && length == 0) io::fail_at_byte(name, at, "the JSON chunk is empty");
    if (chunk == 1 && type != chunk_bin)
      io::fail_at_byte(
          name, at + 4,
          fmt::format("the second chunk has type 0x{:08X}; normalkit expects BIN (0x004E4942) there", type));
    at += 8 + std::size_t(length);
  }
  if (at == 12) io::fail_at_byte(name, 12, "the GLB has no JSON chunk");
}

// --- tinygltf, with normalkit's file access and no image decoding --------------------------

struct ExternalFiles {
  bool allowed = false;  // false for documents read from memory without a base directory
  std::string first_missing;
};

bool file_exists(const std::string& path, void* user) {
  auto* files = static_cast<ExternalFiles*>(user);
  struct stat status {};
  const bool exists = files->allowed && ::stat(path.c_str(), &status) == 0 && S_ISREG(status.st_mode);
  if (!exists && files->first_missing.empty()) files->first_missing = path;
  return exists;
}

std::string expand_path(const std::string& path, void*) { return path; }  // no shell expansion

bool read_whole_file(std::vector<unsigned char>* out, std::string* error, const std::string& path, void* user) {
  if (!file_exists(path, user)) {
    if (error) *error += "cannot read '" + path + "'\n";
    return false;
  }
  try {
    const std::string bytes = io::read_file(path);
    out->assign(bytes.begin(), bytes.end());
    return true;
  } catch (const Error& e) {
    if (error) *error += std::string(e.what()) + "\n";
    return false;
  }
}

bool refuse_write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

// Images are not decoded: normalkit needs no pixels, and decoding would cost time and lose the
// file's bytes. Images in a bufferView stay there; images in a data: URI keep their encoded
// bytes in Image::image (written back as a data: URI); external images keep their uri.
bool keep_image_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  if (image->bufferView < 0 && image->uri.empty()) image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

std::string trimmed(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  std::replace(text.begin(), text.end(), '\n', ';');
  return text;
}

tinygltf::Model parse_document(std::string_view bytes, const std::string& name,
                               const std::filesystem::path& base_directory) {
  if (bytes.empty()) io::fail(name, "empty file");
  const bool binary = is_glb(bytes);
  if (binary) check_glb(bytes, name);
  if (bytes.size() > std::numeric_limits<std::uint32_t>::max())
    io::fail(name, "files of 4 GiB or more are not supported");
  ExternalFiles files;
  files.allowed = !base_directory.empty();
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_image_bytes, nullptr);
  loader.SetFsCallbacks({file_exists, expand_path, read_whole_file, refuse_write, &files});
  tinygltf::Model model;
  std::string error, warning;
  bool ok = false;
  const std::string base = base_directory.empty() ? std::string() : base_directory.string();
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&model, &error, &warning,
                                              reinterpret_cast<const unsigned char*>(bytes.data()),
                                              static_cast<unsigned int>(bytes.size()), base)
                : loader.LoadASCIIFromString(&model, &error, &warning, bytes.data(),
                                             static_cast<unsigned int>(bytes.size()), base);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {  // tinygltf's JSON library throws on some malformed input
    io::fail(name, fmt::format("invalid glTF: {}", e.what()));
  }
  if (!ok) {
    const std::string missing_name = std::filesystem::path(files.first_missing).filename().string();
    if (!files.first_missing.empty() && error.find(missing_name) != std::string::npos)
      io::fail(name,
               fmt::format("external file '{}' {}", files.first_missing,
                           files.allowed ? "does not exist" : "cannot be read: the document was read from memory"));
    io::fail(name,
             fmt::format("invalid glTF: {}", trimmed(error.empty() ? "tinygltf failed without a message" : error)));
  }
  return model;
}

// Extensions that change what accessors mean: a document requiring one cannot be read right.
void check_required_extensions(const tinygltf::Model& model, const std::string& name) {
  for (const std::string& extension : model.extensionsRequired)
    if (extension == "KHR_draco_mesh_compression" || extension == "EXT_meshopt_compression")
      io::fail(name, fmt::format("the document requires {}, which normalkit does not decode", extension));
}

// --- one primitive ------------------------------------------------------------------------

struct Attribute {
  std::string key;  // "TANGENT", "target0.POSITION"
  int component_type = 0;
  int type = 0;
  bool normalized = false;
  std::vector<double> values;  // count × components
};

struct PrimitiveGeometry {
  std::size_t vertex_count = 0;
  std::vector<Vec3> positions;           // vertex_count of them, until assemble moves them into the Mesh
  std::vector<std::uint32_t> triangles;  // local vertex numbers, three per triangle (likewise)
  std::vector<Attribute> attributes;
};

bool is_triangle_mode(int mode) {
  return mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP || mode == TINYGLTF_MODE_TRIANGLE_FAN;
}

// 3.7.2.1 "Topology types": strip triangle i is {v_i, v_(i+1+i%2), v_(i+2-i%2)}, which keeps
// every triangle's winding; fan triangle i is {v_(i+1), v_(i+2), v_0}. Lists take the corners as
// they are (a trailing incomplete triangle is ignored, as renderers do), without a copy.
std::vector<std::uint32_t> triangles_of(int mode, std::vector<std::uint32_t> corners) {
  const std::size_t n = corners.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    corners.resize(n - n % 3);
    return corners;
  }
  std::vector<std::uint32_t> triangles;
  if (n < 3) return triangles;
  triangles.reserve(3 * (n - 2));
  for (std::size_t i = 0; i + 2 < n; ++i) {
    if (mode == TINYGLTF_MODE_TRIANGLE_FAN)
      triangles.insert(triangles.end(), {corners[i + 1], corners[i + 2], corners[0]});
    else
      triangles.insert(triangles.end(), {corners[i], corners[i + 1 + i % 2], corners[i + 2 - i % 2]});
  }
  return triangles;
}

const tinygltf::Accessor& accessor_at(const tinygltf::Model& model, int index, const std::string& name,
                                      const std::string& what) {
  if (index < 0 || std::size_t(index) >= model.accessors.size())
    io::fail(name,
             fmt::format("{} refers to accessor {}, but the document has {}", what, index, model.accessors.size()));
  return model.accessors[std::size_t(index)];
}

std::vector<Vec3> read_positions(const tinygltf::Model& model, int index, const std::string& name,
                                 const std::string& where, std::size_t limit) {
  const tinygltf::Accessor& accessor = accessor_at(model, index, name, where + ": POSITION");
  if (accessor.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
    io::fail(name, fmt::format("{}: POSITION accessor {} has component type {}; normalkit reads float positions only "
                               "(KHR_mesh_quantization is not supported)",
                               where, index, gltf::component_type_name(accessor.componentType)));
  if (accessor.type != TINYGLTF_TYPE_VEC3)
    io::fail(name, fmt::format("{}: POSITION accessor {} has type {}, expected VEC3", where, index,
                               gltf::type_name(accessor.type)));
  const std::vector<float> values = gltf::read_accessor<float>(model, index, name, where + ": POSITION", limit);
  std::vector<Vec3> positions(values.size() / 3);
  for (std::size_t v = 0; v < positions.size(); ++v) {
    positions[v] = {values[3 * v], values[3 * v + 1], values[3 * v + 2]};
    if (!std::isfinite(positions[v].x) || !std::isfinite(positions[v].y) || !std::isfinite(positions[v].z))
      io::fail(name, fmt::format("{}: POSITION of vertex {} is not finite ({}, {}, {})", where, v, positions[v].x,
                                 positions[v].y, positions[v].z));
  }
  return positions;
}

std::vector<std::uint32_t> read_corners(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                                        std::size_t vertex_count, const std::string& name, const std::string& where,
                                        std::size_t limit) {
  std::vector<std::uint32_t> corners;
  if (primitive.indices < 0) {  // non-indexed: vertex i is corner i (3.7.2.1)
    corners.resize(vertex_count);
    for (std::size_t v = 0; v < vertex_count; ++v) corners[v] = std::uint32_t(v);
    return corners;
  }
  const tinygltf::Accessor& accessor = accessor_at(model, primitive.indices, name, where + ": indices");
  const int type = accessor.componentType;
  if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    io::fail(name,
             fmt::format("{}: indices accessor {} has component type {}; indices are UNSIGNED_BYTE, UNSIGNED_SHORT or "
                         "UNSIGNED_INT",
                         where, primitive.indices, gltf::component_type_name(type)));
  if (accessor.type != TINYGLTF_TYPE_SCALAR)
    io::fail(name, fmt::format("{}: indices accessor {} has type {}, expected SCALAR", where, primitive.indices,
                               gltf::type_name(accessor.type)));
  corners = gltf::read_accessor<std::uint32_t>(model, primitive.indices, name, where + ": indices", limit);
  for (std::size_t c = 0; c < corners.size(); ++c) {
    if (corners[c] >= vertex_count)
      io::fail(name, fmt::format("{}: index {} of accessor {} is {}, but the primitive has {} vertices", where, c,
                                 primitive.indices, corners[c], vertex_count));
  }
  return corners;
}

Attribute read_attribute(const tinygltf::Model& model, const std::string& key, int index, std::size_t vertex_count,
                         const std::string& name, const std::string& where, std::size_t limit) {
  const tinygltf::Accessor& accessor = accessor_at(model, index, name, where + ": " + key);
  if (accessor.count != vertex_count)
    io::fail(name, fmt::format("{}: attribute {} (accessor {}) has {} elements, but POSITION has {}", where, key, index,
                               accessor.count, vertex_count));
  // NORMAL feeds Mesh::normals: float only, as POSITION (3.7.2.1 allows no other type without
  // KHR_mesh_quantization).
  if (key == "NORMAL" &&
      (accessor.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || accessor.type != TINYGLTF_TYPE_VEC3))
    io::fail(name, fmt::format("{}: NORMAL accessor {} is {} {}; normalkit reads float VEC3 normals only "
                               "(KHR_mesh_quantization is not supported)",
                               where, index, gltf::component_type_name(accessor.componentType),
                               gltf::type_name(accessor.type)));
  Attribute attribute{key, accessor.componentType, accessor.type, accessor.normalized, {}};
  attribute.values = gltf::read_accessor<double>(model, index, name, where + ": " + key, limit);
  return attribute;
}

PrimitiveGeometry read_primitive(const tinygltf::Model& model, std::size_t m, std::size_t p, const std::string& name,
                                 std::size_t limit) {
  const tinygltf::Primitive& primitive = model.meshes[m].primitives[p];
  const std::string where = fmt::format("mesh {} primitive {}", m, p);
  const auto position = primitive.attributes.find("POSITION");
  if (position == primitive.attributes.end()) io::fail(name, where + " has no POSITION attribute");
  PrimitiveGeometry geometry;
  geometry.positions = read_positions(model, position->second, name, where, limit);
  const std::size_t n = geometry.vertex_count = geometry.positions.size();
  geometry.triangles = triangles_of(primitive.mode, read_corners(model, primitive, n, name, where, limit));
  for (const auto& [key, index] : primitive.attributes)
    if (key != "POSITION") geometry.attributes.push_back(read_attribute(model, key, index, n, name, where, limit));
  for (std::size_t t = 0; t < primitive.targets.size(); ++t)
    for (const auto& [key, index] : primitive.targets[t])
      geometry.attributes.push_back(
          read_attribute(model, fmt::format("target{}.{}", t, key), index, n, name, where, limit));
  return geometry;
}

// --- all primitives into one Mesh -----------------------------------------------------------

// Normalized integer texcoords (3.7.2.1: UNSIGNED_BYTE / UNSIGNED_SHORT normalized) as floats.
double dequantized(double value, const Attribute& attribute) {
  if (!attribute.normalized) return value;
  if (attribute.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) return value / 255.0;
  if (attribute.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) return value / 65535.0;
  return value;
}

const Attribute* find_attribute(const PrimitiveGeometry& geometry, const std::string& key) {
  for (const Attribute& attribute : geometry.attributes)
    if (attribute.key == key) return &attribute;
  return nullptr;
}

bool every_primitive_has(const std::vector<PrimitiveGeometry>& primitives, const std::string& key) {
  return !primitives.empty() && std::all_of(primitives.begin(), primitives.end(),
                                            [&](const PrimitiveGeometry& g) { return find_attribute(g, key); });
}

// The attribute keys of all primitives, in order of first appearance, with the widest type seen.
struct KeyInfo {
  std::string key;
  std::size_t components = 0;
  int type = 0;
  int component_type = 0;
  bool mixed_types = false;
};

std::vector<KeyInfo> property_keys(const std::vector<PrimitiveGeometry>& primitives, bool normals, bool texcoords) {
  std::vector<KeyInfo> keys;
  for (const PrimitiveGeometry& g : primitives)
    for (const Attribute& a : g.attributes) {
      if ((normals && a.key == "NORMAL") || (texcoords && a.key == "TEXCOORD_0")) continue;
      auto it = std::find_if(keys.begin(), keys.end(), [&](const KeyInfo& k) { return k.key == a.key; });
      const std::size_t components = gltf::component_count(a.type);
      if (it == keys.end()) {
        keys.push_back({a.key, components, a.type, a.component_type, false});
        continue;
      }
      if (components > it->components) it->components = components, it->type = a.type;
      if (a.component_type != it->component_type) it->mixed_types = true;
    }
  return keys;
}

void append_vertex_properties(Mesh& mesh, const std::vector<PrimitiveGeometry>& primitives,
                              const std::vector<KeyInfo>& keys) {
  for (const KeyInfo& info : keys) {
    for (std::size_t c = 0; c < info.components; ++c) {
      Property property;
      property.name = info.key + gltf::component_suffix(info.type, c);
      // One type for the column: the stored one, or float64 when primitives store it differently.
      property.type = info.mixed_types ? ScalarType::Float64 : gltf::scalar_type_of(info.component_type);
      property.values.reserve(mesh.positions.size());
      for (const PrimitiveGeometry& g : primitives) {
        const Attribute* a = find_attribute(g, info.key);
        const std::size_t have = a ? gltf::component_count(a->type) : 0;
        for (std::size_t v = 0; v < g.vertex_count; ++v)
          property.values.push_back(c < have ? a->values[v * have + c] : 0.0);
      }
      mesh.vertex_properties.push_back(std::move(property));
    }
  }
}

Mesh assemble(std::vector<PrimitiveGeometry>& primitives, const std::string& name) {
  Mesh mesh;
  const bool normals = every_primitive_has(primitives, "NORMAL");
  const bool texcoords = every_primitive_has(primitives, "TEXCOORD_0");
  std::size_t vertices = 0;
  for (const PrimitiveGeometry& g : primitives) vertices += g.vertex_count;
  if (vertices > std::numeric_limits<std::uint32_t>::max())
    io::fail(name, "more vertices than 32-bit indices can number");
  Property primitive_of_face{gltf::primitive_property, ScalarType::UInt32, false, ScalarType::UInt8, {}, {}};
  for (std::size_t k = 0; k < primitives.size(); ++k) {
    PrimitiveGeometry& g = primitives[k];
    const auto base = std::uint32_t(mesh.positions.size());
    primitive_of_face.values.insert(primitive_of_face.values.end(), g.triangles.size() / 3, double(k));
    if (k == 0) {  // moved, not copied: the first primitive, often the only one
      mesh.positions = std::move(g.positions);
      mesh.indices = std::move(g.triangles);
    } else {
      mesh.positions.insert(mesh.positions.end(), g.positions.begin(), g.positions.end());
      for (const std::uint32_t local : g.triangles) mesh.indices.push_back(base + local);
    }
    if (normals) {
      const std::vector<double>& n = find_attribute(g, "NORMAL")->values;
      for (std::size_t v = 0; v < g.vertex_count; ++v)
        mesh.normals.push_back({float(n[3 * v]), float(n[3 * v + 1]), float(n[3 * v + 2])});
    }
    if (texcoords) {
      const Attribute& t = *find_attribute(g, "TEXCOORD_0");
      const std::size_t c = gltf::component_count(t.type);
      for (std::size_t v = 0; v < g.vertex_count; ++v)
        mesh.texcoords.push_back({float(dequantized(t.values[c * v], t)), float(dequantized(t.values[c * v + 1], t))});
    }
    g.positions = {}, g.triangles = {};
  }
  append_vertex_properties(mesh, primitives, property_keys(primitives, normals, texcoords));
  mesh.face_properties.push_back(std::move(primitive_of_face));
  return mesh;
}

void check_texcoord_type(const Attribute& t, const std::string& name) {
  const bool ok = t.type == TINYGLTF_TYPE_VEC2 && (t.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                                                   ((t.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                                     t.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) &&
                                                    t.normalized));
  if (!ok)
    io::fail(
        name,
        fmt::format(
            "TEXCOORD_0 is {}{} {}; glTF texcoords are VEC2 of FLOAT or normalized UNSIGNED_BYTE / UNSIGNED_SHORT",
            t.normalized ? "normalized " : "", gltf::component_type_name(t.component_type), gltf::type_name(t.type)));
}

}  // namespace

Mesh read_gltf(std::string_view bytes, const std::string& name, const std::filesystem::path& base_directory) {
  auto source = std::make_shared<GltfSource>();
  source->model = parse_document(bytes, name, base_directory);
  const tinygltf::Model& model = source->model;
  check_required_extensions(model, name);
  // Accessors without a bufferView allocate from their count alone: at most one element per
  // byte of input (the file plus its loaded buffers).
  std::size_t limit = bytes.size();
  for (const tinygltf::Buffer& buffer : model.buffers) limit += buffer.data.size();
  std::vector<PrimitiveGeometry> primitives;
  for (std::size_t m = 0; m < model.meshes.size(); ++m)
    for (std::size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      if (!is_triangle_mode(model.meshes[m].primitives[p].mode)) continue;  // POINTS, LINES: kept in the document
      primitives.push_back(read_primitive(model, m, p, name, limit));
      if (const Attribute* t = find_attribute(primitives.back(), "TEXCOORD_0"))
        check_texcoord_type(*t, fmt::format("{}: mesh {} primitive {}", name, m, p));
      source->primitives.push_back({int(m), int(p)});
    }
  Mesh mesh = assemble(primitives, name);
  mesh.source_encoding = is_glb(bytes) ? "glb" : "gltf";
  mesh.gltf_source = std::move(source);
  return mesh;
}

}  // namespace nk

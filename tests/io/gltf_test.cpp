// Tests of the glTF reader and writer. Counts and values of the real files are checked against
// an independent reading of their JSON and BIN chunk (a small JSON parser below, not tinygltf);
// hand-built GLBs (bytes made here) cover sparse accessors, interleaved bufferViews (byteStride),
// u8/u16 indices, strips, fans, non-indexed and POINTS primitives; round trips compare every
// array bit for bit; every documented error message is checked with its exact text.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/split.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

// --- a small JSON reader, independent of tinygltf ------------------------------------------

struct Json {
  enum Kind { Null, Bool, Number, String, Array, Object } kind = Null;
  bool boolean = false;
  double number = 0;
  std::string text;
  std::vector<Json> items;
  std::map<std::string, Json> members;

  const Json& operator[](const std::string& key) const {
    static const Json null;
    const auto it = members.find(key);
    return it == members.end() ? null : it->second;
  }
  const Json& operator[](std::size_t i) const { return items.at(i); }
  bool has(const std::string& key) const { return members.count(key) > 0; }
  std::size_t size() const { return kind == Array ? items.size() : members.size(); }
  int integer() const { return int(number); }
  friend bool operator==(const Json&, const Json&) = default;
};

class JsonParser {
 public:
  explicit JsonParser(std::string_view text) : text_(text) {}
  Json parse() {
    Json value = parse_value();
    skip();
    if (at_ != text_.size()) throw std::runtime_error("trailing JSON");
    return value;
  }

 private:
  void skip() {
    while (at_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
  }
  char next() {
    skip();
    if (at_ >= text_.size()) throw std::runtime_error("JSON ends early");
    return text_[at_];
  }
  void expect(char c) {
    if (next() != c) throw std::runtime_error(std::string("expected ") + c);
    ++at_;
  }
  std::string parse_string() {
    expect('"');
    std::string out;
    while (text_.at(at_) != '"') {
      char c = text_[at_++];
      if (c == '\\') {
        c = text_.at(at_++);
        if (c == 'n')
          c = '\n';
        else if (c == 't')
          c = '\t';
        else if (c == 'u') {
          out += "\\u" + std::string(text_.substr(at_, 4));
          at_ += 4;
          continue;
        }
      }
      out += c;
    }
    ++at_;
    return out;
  }
  Json parse_value() {
    Json value;
    const char c = next();
    if (c == '{') {
      value.kind = Json::Object;
      ++at_;
      if (next() == '}') {
        ++at_;
        return value;
      }
      for (;;) {
        const std::string key = parse_string();
        expect(':');
        value.members[key] = parse_value();
        if (next() == ',') {
          ++at_;
          continue;
        }
        expect('}');
        return value;
      }
    }
    if (c == '[') {
      value.kind = Json::Array;
      ++at_;
      if (next() == ']') {
        ++at_;
        return value;
      }
      for (;;) {
        value.items.push_back(parse_value());
        if (next() == ',') {
          ++at_;
          continue;
        }
        expect(']');
        return value;
      }
    }
    if (c == '"') {
      value.kind = Json::String;
      value.text = parse_string();
      return value;
    }
    if (text_.substr(at_, 4) == "true") {
      at_ += 4;
      value.kind = Json::Bool;
      value.boolean = true;
      return value;
    }
    if (text_.substr(at_, 5) == "false") {
      at_ += 5;
      value.kind = Json::Bool;
      return value;
    }
    if (text_.substr(at_, 4) == "null") {
      at_ += 4;
      return value;
    }
    std::size_t end = at_;
    while (end < text_.size() && std::strchr("+-0123456789.eE", text_[end])) ++end;
    value.kind = Json::Number;
    value.number = std::stod(std::string(text_.substr(at_, end - at_)));
    at_ = end;
    return value;
  }
  std::string_view text_;
  std::size_t at_ = 0;
};

// --- GLB files, read and built independently -------------------------------------------------

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << file.rdbuf();
  return bytes.str();
}

std::uint32_t u32_at(const std::string& bytes, std::size_t at) {
  std::uint32_t value;
  std::memcpy(&value, bytes.data() + at, 4);
  return value;
}

struct Glb {
  Json json;
  std::string bin;
};

Glb split_glb(const std::string& bytes) {
  const std::uint32_t json_length = u32_at(bytes, 12);
  Glb glb{JsonParser(std::string_view(bytes).substr(20, json_length)).parse(), {}};
  const std::size_t bin_at = 20 + json_length;
  if (bin_at + 8 <= bytes.size()) glb.bin = bytes.substr(bin_at + 8, u32_at(bytes, bin_at));
  return glb;
}

template <typename T>
void put(std::string& bytes, T value) {
  bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
}
void pad4(std::string& bytes, char with) {
  while (bytes.size() % 4 != 0) bytes += with;
}

std::string make_glb(std::string json, std::string bin) {
  pad4(json, ' ');
  pad4(bin, '\0');
  std::string bytes = "glTF";
  put<std::uint32_t>(bytes, 2);
  put<std::uint32_t>(bytes, std::uint32_t(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put<std::uint32_t>(bytes, std::uint32_t(json.size()));
  put<std::uint32_t>(bytes, 0x4E4F534A);
  bytes += json;
  if (!bin.empty()) {
    put<std::uint32_t>(bytes, std::uint32_t(bin.size()));
    put<std::uint32_t>(bytes, 0x004E4942);
    bytes += bin;
  }
  return bytes;
}

std::size_t component_size(int type) { return type == 5120 || type == 5121 ? 1 : type == 5122 || type == 5123 ? 2 : 4; }
std::size_t components_of(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4" || type == "MAT2") return 4;
  return type == "MAT3" ? 9 : 16;
}

// The values of a (non-sparse) accessor, as doubles, from the JSON and BIN chunk.
std::vector<double> accessor_values(const Glb& glb, int index) {
  const Json& accessor = glb.json["accessors"][std::size_t(index)];
  const Json& view = glb.json["bufferViews"][std::size_t(accessor["bufferView"].integer())];
  const int type = accessor["componentType"].integer();
  const std::size_t size = component_size(type), components = components_of(accessor["type"].text);
  const std::size_t stride = view.has("byteStride") ? std::size_t(view["byteStride"].integer()) : size * components;
  const std::size_t base = std::size_t(view["byteOffset"].number) + std::size_t(accessor["byteOffset"].number);
  std::vector<double> values;
  for (std::size_t e = 0; e < std::size_t(accessor["count"].integer()); ++e)
    for (std::size_t c = 0; c < components; ++c) {
      const char* at = glb.bin.data() + base + e * stride + c * size;
      if (type == 5126) {
        float f;
        std::memcpy(&f, at, 4);
        values.push_back(f);
      } else if (type == 5125) {
        std::uint32_t v;
        std::memcpy(&v, at, 4);
        values.push_back(v);
      } else if (type == 5123) {
        std::uint16_t v;
        std::memcpy(&v, at, 2);
        values.push_back(v);
      } else if (type == 5122) {
        std::int16_t v;
        std::memcpy(&v, at, 2);
        values.push_back(v);
      } else if (type == 5121)
        values.push_back(static_cast<unsigned char>(*at));
      else
        values.push_back(static_cast<signed char>(*at));
    }
  return values;
}

using nk::test::error_of;

const std::vector<std::string> real_files = {"AnimatedMorphCube.glb", "MultiUVTest.glb", "NormalTangentMirrorTest.glb",
                                             "Primitives.glb", "TangentFaces.glb"};
std::string real(const std::string& file) { return "gltf-with-tangents/" + file; }

const Property* find_property(const std::vector<Property>& properties, const std::string& name) {
  for (const Property& p : properties)
    if (p.name == name) return &p;
  return nullptr;
}

// Every array of two meshes, bit for bit (floats compared by their bits through ==, which is
// exact for the finite values here).
void expect_same_geometry(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.face_offsets, b.face_offsets);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.texcoords, b.texcoords);
  ASSERT_EQ(a.vertex_properties.size(), b.vertex_properties.size());
  for (std::size_t i = 0; i < a.vertex_properties.size(); ++i) {
    EXPECT_EQ(a.vertex_properties[i].name, b.vertex_properties[i].name);
    EXPECT_EQ(a.vertex_properties[i].type, b.vertex_properties[i].type) << a.vertex_properties[i].name;
    EXPECT_EQ(a.vertex_properties[i].values, b.vertex_properties[i].values) << a.vertex_properties[i].name;
  }
  ASSERT_EQ(a.face_properties.size(), b.face_properties.size());
  for (std::size_t i = 0; i < a.face_properties.size(); ++i)
    EXPECT_EQ(a.face_properties[i].values, b.face_properties[i].values);
}

// --- the real files ------------------------------------------------------------------------

TEST(GltfRead, RealFilesMatchTheirJson) {
  for (const std::string& file : real_files) {
    SCOPED_TRACE(file);
    NK_REQUIRE_DATA(real(file));
    const Glb glb = split_glb(file_bytes(test::shared_data(real(file))));
    const Mesh mesh = read_mesh(test::shared_data(real(file)));
    std::size_t vertices = 0, faces = 0, primitive = 0;
    std::vector<float> expected_positions;
    for (const Json& gltf_mesh : glb.json["meshes"].items)
      for (const Json& p : gltf_mesh["primitives"].items) {
        ASSERT_EQ(p.has("mode") ? p["mode"].integer() : 4, 4);
        const int position = p["attributes"]["POSITION"].integer();
        const std::vector<double> values = accessor_values(glb, position);
        for (const double v : values) expected_positions.push_back(float(v));
        const std::vector<double> indices = accessor_values(glb, p["indices"].integer());
        for (std::size_t c = 0; c < indices.size(); ++c)
          EXPECT_EQ(mesh.indices[3 * faces + c], vertices + std::size_t(indices[c]));
        for (std::size_t f = 0; f < indices.size() / 3; ++f)
          EXPECT_EQ(mesh.face_properties[0].values[faces + f], double(primitive));
        vertices += values.size() / 3;
        faces += indices.size() / 3;
        ++primitive;
      }
    EXPECT_EQ(mesh.vertex_count(), vertices);
    EXPECT_EQ(mesh.face_count(), faces);
    ASSERT_EQ(mesh.positions.size() * 3, expected_positions.size());
    EXPECT_EQ(std::memcmp(mesh.positions.data(), expected_positions.data(), expected_positions.size() * 4), 0);
    EXPECT_EQ(mesh.normals.size(), vertices);  // every primitive of these files has NORMAL
    ASSERT_TRUE(find_property(mesh.vertex_properties, "TANGENT.w"));
    EXPECT_EQ(find_property(mesh.vertex_properties, "TANGENT.w")->values.size(), vertices);
    EXPECT_EQ(mesh.face_properties[0].name, "gltf_primitive");
  }
}

TEST(GltfRead, TangentsAndSecondUvSetAreVertexProperties) {
  NK_REQUIRE_DATA(real("MultiUVTest.glb"));
  const Glb glb = split_glb(file_bytes(test::shared_data(real("MultiUVTest.glb"))));
  const Mesh mesh = read_mesh(test::shared_data(real("MultiUVTest.glb")));
  const Json& attributes = glb.json["meshes"][0]["primitives"][0]["attributes"];
  const std::vector<double> tangents = accessor_values(glb, attributes["TANGENT"].integer());
  const std::vector<double> uv1 = accessor_values(glb, attributes["TEXCOORD_1"].integer());
  const std::vector<double> uv0 = accessor_values(glb, attributes["TEXCOORD_0"].integer());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    EXPECT_EQ(find_property(mesh.vertex_properties, "TANGENT.x")->values[v], tangents[4 * v]);
    EXPECT_EQ(find_property(mesh.vertex_properties, "TANGENT.w")->values[v], tangents[4 * v + 3]);
    EXPECT_EQ(find_property(mesh.vertex_properties, "TEXCOORD_1.y")->values[v], uv1[2 * v + 1]);
    EXPECT_EQ(mesh.texcoords[v].x, float(uv0[2 * v]));
  }
  EXPECT_EQ(find_property(mesh.vertex_properties, "TANGENT.x")->type, ScalarType::Float32);
}

TEST(GltfRead, MorphTargetsAreVertexProperties) {
  NK_REQUIRE_DATA(real("AnimatedMorphCube.glb"));
  const Glb glb = split_glb(file_bytes(test::shared_data(real("AnimatedMorphCube.glb"))));
  const Mesh mesh = read_mesh(test::shared_data(real("AnimatedMorphCube.glb")));
  const Json& targets = glb.json["meshes"][0]["primitives"][0]["targets"];
  ASSERT_EQ(targets.size(), 2u);
  for (std::size_t t = 0; t < 2; ++t) {
    const std::vector<double> deltas = accessor_values(glb, targets[t]["POSITION"].integer());
    const Property* z = find_property(mesh.vertex_properties, "target" + std::to_string(t) + ".POSITION.z");
    ASSERT_TRUE(z);
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) EXPECT_EQ(z->values[v], deltas[3 * v + 2]);
  }
}

// read -> write -> read gives the same arrays, for .glb, .gltf with a .bin and embedded .gltf.
TEST(GltfRoundTrip, RealFilesBitForBit) {
  const std::filesystem::path dir = test::temp_dir("gltf-roundtrip");
  for (const std::string& file : real_files) {
    SCOPED_TRACE(file);
    NK_REQUIRE_DATA(real(file));
    const Mesh mesh = read_mesh(test::shared_data(real(file)));
    for (const char* name : {"out.glb", "out.gltf", "embedded.gltf"}) {
      SCOPED_TRACE(name);
      const std::filesystem::path path = dir / name;
      write_mesh(path, mesh, {.gltf_embed_buffers = std::string(name) == "embedded.gltf"});
      expect_same_geometry(mesh, read_mesh(path));
    }
    EXPECT_TRUE(std::filesystem::exists(dir / "out.bin"));
    EXPECT_FALSE(std::filesystem::exists(dir / "embedded.bin"));
  }
}

// The JSON of an accessor with its data, so documents can be compared across renumbering.
Json resolved_accessor(const Glb& glb, int index) {
  Json digest = glb.json["accessors"][std::size_t(index)];
  digest.members.erase("bufferView");
  digest.members.erase("byteOffset");
  Json data;
  data.kind = Json::Array;
  for (const double v : accessor_values(glb, index)) {
    Json number;
    number.kind = Json::Number;
    number.number = v;
    data.items.push_back(number);
  }
  digest.members["data"] = data;
  return digest;
}

Json resolved_animations(const Glb& glb) {
  Json animations = glb.json["animations"];
  for (Json& animation : animations.items)
    for (Json& sampler : animation.members["samplers"].items) {
      sampler.members["input"] = resolved_accessor(glb, sampler["input"].integer());
      sampler.members["output"] = resolved_accessor(glb, sampler["output"].integer());
    }
  return animations;
}

// tinygltf writes a sampler's default wrap modes (REPEAT, 10497) explicitly: the same meaning.
Json with_default_wrap(Json samplers) {
  Json repeat;
  repeat.kind = Json::Number;
  repeat.number = 10497;
  for (Json& sampler : samplers.items)
    for (const char* wrap : {"wrapS", "wrapT"}) sampler.members.emplace(wrap, repeat);
  return samplers;
}

std::string image_bytes(const Glb& glb, const Json& image) {
  const Json& view = glb.json["bufferViews"][std::size_t(image["bufferView"].integer())];
  return glb.bin.substr(std::size_t(view["byteOffset"].number), std::size_t(view["byteLength"].number));
}

TEST(GltfRoundTrip, DocumentIsKept) {
  const std::filesystem::path dir = test::temp_dir("gltf-document");
  for (const std::string& file : real_files) {
    SCOPED_TRACE(file);
    NK_REQUIRE_DATA(real(file));
    const Glb in = split_glb(file_bytes(test::shared_data(real(file))));
    // Computing normals with a crease splits vertices: the document must survive that too.
    Mesh mesh = read_mesh(test::shared_data(real(file)));
    mesh =
        split_vertices(std::move(mesh), corner_normals(mesh.view(), {.sharp = {.crease_angle_degrees = 30.0f}})).mesh;
    write_mesh(dir / "out.glb", mesh);
    const Glb out = split_glb(file_bytes(dir / "out.glb"));
    for (const char* part : {"materials", "nodes", "scenes", "scene", "textures", "cameras", "extensionsUsed", "asset"})
      EXPECT_EQ(in.json[part], out.json[part]) << part;
    EXPECT_EQ(with_default_wrap(in.json["samplers"]), with_default_wrap(out.json["samplers"]));
    EXPECT_EQ(resolved_animations(in), resolved_animations(out));
    ASSERT_EQ(in.json["images"].size(), out.json["images"].size());
    for (std::size_t i = 0; i < in.json["images"].size(); ++i) {
      EXPECT_EQ(in.json["images"][i]["mimeType"], out.json["images"][i]["mimeType"]);
      EXPECT_EQ(image_bytes(in, in.json["images"][i]), image_bytes(out, out.json["images"][i]));
    }
    // Meshes keep their primitives, materials and target counts; only the accessors changed.
    ASSERT_EQ(in.json["meshes"].size(), out.json["meshes"].size());
    for (std::size_t m = 0; m < in.json["meshes"].size(); ++m) {
      const Json &a = in.json["meshes"][m], &b = out.json["meshes"][m];
      EXPECT_EQ(a["weights"], b["weights"]);
      ASSERT_EQ(a["primitives"].size(), b["primitives"].size());
      for (std::size_t p = 0; p < a["primitives"].size(); ++p) {
        EXPECT_EQ(a["primitives"][p]["material"], b["primitives"][p]["material"]);
        EXPECT_EQ(a["primitives"][p]["targets"].size(), b["primitives"][p]["targets"].size());
        EXPECT_EQ(a["primitives"][p]["attributes"].size(), b["primitives"][p]["attributes"].size());
      }
    }
  }
}

// Output passes the spec rules we can check: POSITION min/max equal to the data, bufferViews
// and vertex attribute strides 4-byte aligned, GLB chunks padded, nothing unreferenced.
void expect_valid_glb(const std::string& bytes) {
  ASSERT_EQ(u32_at(bytes, 8), bytes.size());
  ASSERT_EQ(u32_at(bytes, 12) % 4, 0u);
  const Glb glb = split_glb(bytes);
  if (!glb.bin.empty()) {
    EXPECT_EQ(glb.bin.size() % 4, 0u);
  }
  EXPECT_LE(glb.json["buffers"][0]["byteLength"].number, double(glb.bin.size()));
  std::vector<bool> accessor_used(glb.json["accessors"].size()), view_used(glb.json["bufferViews"].size());
  for (const Json& view : glb.json["bufferViews"].items) {
    EXPECT_EQ(std::size_t(view["byteOffset"].number) % 4, 0u);
    if (view.has("byteStride")) {
      EXPECT_EQ(view["byteStride"].integer() % 4, 0);
    }
  }
  for (const Json& mesh : glb.json["meshes"].items)
    for (const Json& p : mesh["primitives"].items) {
      for (const auto& [key, index] : p["attributes"].members) {
        accessor_used[std::size_t(index.integer())] = true;
        if (key != "POSITION") continue;
        const Json& accessor = glb.json["accessors"][std::size_t(index.integer())];
        const std::vector<double> values = accessor_values(glb, index.integer());
        for (std::size_t c = 0; c < 3; ++c) {
          double low = INFINITY, high = -INFINITY;
          for (std::size_t i = c; i < values.size(); i += 3)
            low = std::min(low, values[i]), high = std::max(high, values[i]);
          EXPECT_EQ(accessor["min"][c].number, low);
          EXPECT_EQ(accessor["max"][c].number, high);
        }
      }
      if (p.has("indices")) accessor_used[std::size_t(p["indices"].integer())] = true;
      for (const Json& target : p["targets"].items)
        for (const auto& [key, index] : target.members) accessor_used[std::size_t(index.integer())] = true;
    }
  for (const Json& animation : glb.json["animations"].items)
    for (const Json& sampler : animation["samplers"].items)
      accessor_used[std::size_t(sampler["input"].integer())] = accessor_used[std::size_t(sampler["output"].integer())] =
          true;
  for (std::size_t a = 0; a < accessor_used.size(); ++a) {
    EXPECT_TRUE(accessor_used[a]) << "accessor " << a << " is referenced by nothing";
    view_used[std::size_t(glb.json["accessors"][a]["bufferView"].integer())] = true;
  }
  for (const Json& image : glb.json["images"].items) view_used[std::size_t(image["bufferView"].integer())] = true;
  for (std::size_t v = 0; v < view_used.size(); ++v)
    EXPECT_TRUE(view_used[v]) << "bufferView " << v << " is referenced by nothing";
}

TEST(GltfWrite, OutputFollowsTheSpecRules) {
  const std::filesystem::path dir = test::temp_dir("gltf-valid");
  for (const std::string& file : real_files) {
    SCOPED_TRACE(file);
    NK_REQUIRE_DATA(real(file));
    Mesh mesh = read_mesh(test::shared_data(real(file)));
    mesh =
        split_vertices(std::move(mesh), corner_normals(mesh.view(), {.sharp = {.crease_angle_degrees = 20.0f}})).mesh;
    write_mesh(dir / "out.glb", mesh);
    expect_valid_glb(file_bytes(dir / "out.glb"));
  }
}

// --- a hand-built document: strides, sparse, u8/u16 indices, strips, fans, points -------------

struct HandBuilt {
  std::string json, bin;
};

// Four vertices of a unit square, interleaved POSITION + NORMAL (byteStride 24).
HandBuilt hand_built() {
  HandBuilt doc;
  std::string& bin = doc.bin;
  const float square[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : square) {  // view 0: bytes 0..96
    for (const float c : p) put(bin, c);
    for (const float c : {0.0f, 0.0f, 1.0f}) put(bin, c);
  }
  for (const std::uint8_t i : std::initializer_list<std::uint8_t>{0, 1, 2, 0, 2, 3})
    put(bin, i);  // view 1: 96..102, u8 triangles
  pad4(bin, '\0');
  for (const std::uint16_t i : std::initializer_list<std::uint16_t>{0, 1, 3, 2})
    put(bin, i);              // view 2: 104..112, u16 strip
  put<std::uint8_t>(bin, 2);  // view 3: 112..113, sparse index
  pad4(bin, '\0');
  for (const float c : {5.0f, 5.0f, 5.0f}) put(bin, c);  // view 4: 116..128, sparse value
  for (const std::uint8_t c : std::initializer_list<std::uint8_t>{255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 128})
    put(bin, c);  // view 5: 128..140, COLOR_0 u8
  doc.json = R"({
  "asset": {"version": "2.0", "generator": "hand"},
  "buffers": [{"byteLength": 140}],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 96, "byteStride": 24, "target": 34962},
    {"buffer": 0, "byteOffset": 96, "byteLength": 6, "target": 34963},
    {"buffer": 0, "byteOffset": 104, "byteLength": 8, "target": 34963},
    {"buffer": 0, "byteOffset": 112, "byteLength": 1},
    {"buffer": 0, "byteOffset": 116, "byteLength": 12},
    {"buffer": 0, "byteOffset": 128, "byteLength": 12, "target": 34962}],
  "accessors": [
    {"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
    {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": 4, "type": "VEC3"},
    {"bufferView": 1, "componentType": 5121, "count": 6, "type": "SCALAR"},
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [5,5,5],
     "sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 4}}},
    {"bufferView": 2, "componentType": 5123, "count": 4, "type": "SCALAR"},
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
    {"bufferView": 5, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC4"}],
  "materials": [{"name": "red"}, {"name": "blue"}, {"name": "green"}],
  "meshes": [{"name": "parts", "primitives": [
    {"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0},
    {"attributes": {"POSITION": 3}, "indices": 4, "mode": 5, "material": 1},
    {"attributes": {"POSITION": 0}, "mode": 6, "material": 2},
    {"attributes": {"POSITION": 0}, "mode": 0},
    {"attributes": {"POSITION": 5, "COLOR_0": 6}, "extras": {"note": "kept"}}]}],
  "nodes": [{"mesh": 0, "name": "root", "translation": [1, 2, 3]}],
  "scenes": [{"nodes": [0]}],
  "scene": 0
})";
  return doc;
}

std::string hand_built_glb() {
  const HandBuilt doc = hand_built();
  return make_glb(doc.json, doc.bin);
}

TEST(GltfRead, HandBuiltPrimitives) {
  const Mesh mesh = read_gltf(hand_built_glb(), "hand.glb");
  // Primitive 0 (u8 triangles, interleaved) 0..3, 1 (sparse, u16 strip) 4..7, 2 (fan, not
  // indexed) 8..11, 3 is POINTS (not in the mesh), 4 (not indexed, COLOR_0) 12..14.
  ASSERT_EQ(mesh.vertex_count(), 15u);
  const std::vector<Vec3> expected_positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 0},
                                                {1, 0, 0}, {5, 5, 5}, {0, 1, 0}, {0, 0, 0}, {1, 0, 0},
                                                {1, 1, 0}, {0, 1, 0}, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}};
  EXPECT_EQ(mesh.positions, expected_positions);
  // Strip {v_i, v_(i+1+i%2), v_(i+2-i%2)} over corners 0 1 3 2; fan {v_(i+1), v_(i+2), v_0}.
  const std::vector<std::uint32_t> expected_indices = {0, 1, 2,  0, 2,  3,  4, 5,  7,  5, 6,
                                                       7, 9, 10, 8, 10, 11, 8, 12, 13, 14};
  EXPECT_EQ(mesh.indices, expected_indices);
  ASSERT_EQ(mesh.face_properties.size(), 1u);
  EXPECT_EQ(mesh.face_properties[0].values, (std::vector<double>{0, 0, 1, 1, 2, 2, 3}));
  // Only primitive 0 has NORMAL: it is a vertex property, zero for the others.
  EXPECT_TRUE(mesh.normals.empty());
  const Property* nz = find_property(mesh.vertex_properties, "NORMAL.z");
  ASSERT_TRUE(nz);
  EXPECT_EQ(nz->values, (std::vector<double>{1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
  const Property* alpha = find_property(mesh.vertex_properties, "COLOR_0.w");
  ASSERT_TRUE(alpha);
  EXPECT_EQ(alpha->type, ScalarType::UInt8);  // stored integers, not normalised
  EXPECT_EQ(alpha->values, (std::vector<double>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 128}));
}

TEST(GltfRoundTrip, HandBuiltKeepsTypesModesAndPoints) {
  const Mesh mesh = read_gltf(hand_built_glb(), "hand.glb");
  const std::filesystem::path path = test::temp_dir("gltf-hand") / "hand.glb";
  write_mesh(path, mesh);
  const std::string bytes = file_bytes(path);
  expect_same_geometry(mesh, read_gltf(bytes, "again.glb"));
  expect_valid_glb(bytes);
  const Glb out = split_glb(bytes);
  const Json& primitives = out.json["meshes"][0]["primitives"];
  // u8 indices stay u8; strips and fans become indexed triangle lists; a non-indexed list stays so.
  EXPECT_EQ(out.json["accessors"][std::size_t(primitives[0]["indices"].integer())]["componentType"].integer(), 5121);
  EXPECT_EQ(primitives[1]["mode"].integer(), 4);
  EXPECT_TRUE(primitives[2].has("indices"));
  EXPECT_FALSE(primitives[4].has("indices"));
  EXPECT_EQ(primitives[4]["extras"]["note"].text, "kept");
  const Json& color = out.json["accessors"][std::size_t(primitives[4]["attributes"]["COLOR_0"].integer())];
  EXPECT_EQ(color["componentType"].integer(), 5121);
  EXPECT_TRUE(color["normalized"].boolean);
  // The POINTS primitive is kept as it was, data included.
  EXPECT_EQ(primitives[3]["mode"].integer(), 0);
  const std::vector<double> points = accessor_values(out, primitives[3]["attributes"]["POSITION"].integer());
  EXPECT_EQ(points, (std::vector<double>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
  // Materials of primitives and the node survive.
  for (std::size_t p = 0; p < 3; ++p) EXPECT_EQ(primitives[p]["material"].integer(), int(p));
  EXPECT_EQ(out.json["nodes"][0]["translation"][2].number, 3.0);
}

// Splitting at creases adds vertices; each primitive keeps its faces, material and attributes.
TEST(GltfWrite, SplitVerticesKeepPrimitivesAndMaterials) {
  const Mesh mesh = read_gltf(hand_built_glb(), "hand.glb");
  // Fold vertex 2 of primitive 0 up so the crease test splits its neighbours.
  Mesh folded = mesh;
  folded.positions[2] = {1, 1, 1};
  const std::vector<Vec3> corners = corner_normals(folded.view(), {.sharp = {.crease_angle_degrees = 10.0f}});
  const SplitMesh split = split_vertices(folded, corners);
  ASSERT_GT(split.mesh.vertex_count(), folded.vertex_count());
  const std::filesystem::path path = test::temp_dir("gltf-split") / "split.glb";
  write_mesh(path, split.mesh);
  const std::string bytes = file_bytes(path);
  expect_valid_glb(bytes);
  const Mesh back = read_gltf(bytes, "split.glb");
  ASSERT_EQ(back.face_count(), folded.face_count());
  EXPECT_EQ(back.face_properties[0].values, folded.face_properties[0].values);
  for (std::size_t c = 0; c < back.indices.size(); ++c) {
    EXPECT_EQ(back.positions[back.indices[c]], folded.positions[folded.indices[c]]) << "corner " << c;
    EXPECT_EQ(back.normals[back.indices[c]], corners[c]) << "corner " << c;
  }
  // Vertex properties follow their split copies: COLOR_0 of primitive 4 is unchanged.
  const Property* alpha = find_property(back.vertex_properties, "COLOR_0.w");
  ASSERT_TRUE(alpha);
  EXPECT_EQ(std::vector<double>(alpha->values.end() - 3, alpha->values.end()), (std::vector<double>{255, 255, 128}));
  const Glb out = split_glb(bytes);
  for (std::size_t p = 0; p < 3; ++p) EXPECT_EQ(out.json["meshes"][0]["primitives"][p]["material"].integer(), int(p));
}

// --- meshes from other formats ----------------------------------------------------------------

TEST(GltfWrite, ObjToGlbGivesTheSameGeometry) {
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
      "vn 0 0 1\nvt 0 0\nvt 1 1\n"
      "f 1/1/1 2/2/1 3/1/1 4/2/1\nf 1/1/1 2/1/1 5/2/1\n";
  Mesh mesh = read_obj(obj, "quad.obj");
  // Per-corner OBJ attributes: split first, as normalkit normals does for non-OBJ output.
  std::vector<Vec3> corner_normals_of(mesh.indices.size());
  for (std::size_t c = 0; c < corner_normals_of.size(); ++c)
    corner_normals_of[c] = mesh.normals[mesh.normal_indices[c]];
  const Mesh split = split_vertices(mesh, corner_normals_of).mesh;
  const std::filesystem::path path = test::temp_dir("gltf-obj") / "quad.glb";
  write_mesh(path, split);
  const std::string bytes = file_bytes(path);
  expect_valid_glb(bytes);
  const Mesh back = read_mesh(path);
  // The quad is fanned from its first corner: (0 1 2) (0 2 3), then the triangle.
  ASSERT_EQ(back.face_count(), 3u);
  const std::vector<std::uint32_t> fan = {0, 1, 2, 0, 2, 3};
  for (std::size_t c = 0; c < 6; ++c)
    EXPECT_EQ(back.positions[back.indices[c]], split.positions[split.indices[fan[c]]]);
  for (std::size_t c = 0; c < 3; ++c)
    EXPECT_EQ(back.positions[back.indices[6 + c]], split.positions[split.indices[4 + c]]);
  EXPECT_EQ(back.positions, split.positions);
  EXPECT_EQ(back.normals, split.normals);
  EXPECT_EQ(back.texcoords, split.texcoords);
  const Glb glb = split_glb(bytes);
  EXPECT_EQ(glb.json["asset"]["version"].text, "2.0");
  EXPECT_EQ(glb.json["scenes"][0]["nodes"][0].integer(), 0);
  EXPECT_EQ(
      glb.json["accessors"][std::size_t(glb.json["meshes"][0]["primitives"][0]["indices"].integer())]["componentType"]
          .integer(),
      5123);
}

TEST(GltfRoundTrip, UnsignedIntIndicesAndOnePrimitiveBitForBit) {
  // 163,842 vertices: the indices need UNSIGNED_INT, tightly packed like the FLOAT positions and
  // normals, which is the accessor reader's copying path; read back, the document's one
  // primitive holds every face and vertex, which the writer writes from the mesh's own index
  // buffer. Both writes and both reads give the same arrays.
  Mesh sphere = icosphere(7);
  sphere.normals = vertex_normals(sphere.view());
  const std::filesystem::path dir = test::temp_dir("gltf-u32");
  write_mesh(dir / "first.glb", sphere);
  const Mesh first = read_mesh(dir / "first.glb");
  EXPECT_EQ(first.positions, sphere.positions);
  EXPECT_EQ(first.indices, sphere.indices);
  EXPECT_EQ(first.normals, sphere.normals);
  write_mesh(dir / "second.glb", first);
  const std::string bytes = file_bytes(dir / "second.glb");
  expect_valid_glb(bytes);
  const Glb glb = split_glb(bytes);
  const Json& primitive = glb.json["meshes"][0]["primitives"][0];
  const int indices = primitive["indices"].integer();
  EXPECT_EQ(glb.json["accessors"][std::size_t(indices)]["componentType"].integer(), 5125);
  const std::vector<double> written = accessor_values(glb, indices);
  ASSERT_EQ(written.size(), sphere.indices.size());
  for (std::size_t c = 0; c < written.size(); ++c) ASSERT_EQ(written[c], double(sphere.indices[c])) << "corner " << c;
  const Mesh second = read_mesh(dir / "second.glb");
  expect_same_geometry(second, first);
  std::filesystem::remove_all(dir);
}

TEST(GltfWrite, PointCloudIsAPointsPrimitive) {
  Mesh cloud;
  cloud.positions = {{0, 0, 0}, {1, 2, 3}};
  const std::filesystem::path path = test::temp_dir("gltf-points") / "points.gltf";
  write_mesh(path, cloud, {.gltf_embed_buffers = true});
  const Json json = JsonParser(file_bytes(path)).parse();
  EXPECT_EQ(json["meshes"][0]["primitives"][0]["mode"].integer(), 0);
  EXPECT_EQ(json["buffers"][0]["uri"].text.rfind("data:application/octet-stream;base64,", 0), 0u);
  EXPECT_EQ(read_mesh(path).vertex_count(), 0u);  // POINTS primitives are not read into the mesh
}

TEST(GltfWrite, GltfWithExternalBinReadsBack) {
  const std::filesystem::path dir = test::temp_dir("gltf-external");
  const Mesh mesh = read_gltf(hand_built_glb(), "hand.glb");
  write_mesh(dir / "my model.gltf", mesh);
  const Json json = JsonParser(file_bytes(dir / "my model.gltf")).parse();
  EXPECT_EQ(json["buffers"][0]["uri"].text, "my%20model.bin");
  EXPECT_TRUE(std::filesystem::exists(dir / "my model.bin"));
  expect_same_geometry(mesh, read_mesh(dir / "my model.gltf"));
}

TEST(GltfFormat, ExtensionsAreKnown) {
  EXPECT_EQ(format_from_path("a.GLB"), FileFormat::Glb);
  EXPECT_EQ(format_from_path("a.gltf"), FileFormat::Gltf);
  EXPECT_EQ(error_of([] { format_from_path("a.fbx"); }),
            "a.fbx: unknown mesh format '.fbx' (expected .obj, .ply, .stl, .off, .glb or .gltf)");
}

// --- errors ---------------------------------------------------------------------------------

// A one-triangle GLB whose JSON and BIN the test changes.
std::string triangle_json(const std::string& position_accessor, const std::string& extra_accessors = "",
                          const std::string& attributes = R"("POSITION": 0)", const std::string& more = "") {
  return R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}],
    "accessors": [)" +
         position_accessor + extra_accessors + R"(],
    "meshes": [{"primitives": [{"attributes": {)" +
         attributes + "}" + more + "}]}]}";
}
std::string triangle_bin(float last_x = 0) {
  std::string bin;
  for (const float c : {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, last_x, 1.0f, 0.0f}) put(bin, c);
  return bin;
}
const std::string float_positions = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"})";

std::string read_error(const std::string& json, const std::string& bin = triangle_bin()) {
  return error_of([&] { read_gltf(make_glb(json, bin), "e.glb"); });
}

TEST(GltfErrors, Container) {
  EXPECT_EQ(error_of([] { read_gltf("", "e.glb"); }), "e.glb: empty file");
  EXPECT_EQ(error_of([] { read_gltf(std::string("glTF\2\0\0\0", 8), "e.glb"); }),
            "e.glb: byte 0: a GLB header has 12 bytes, but the file has 8");
  std::string glb = make_glb(triangle_json(float_positions), triangle_bin());
  std::string bad = glb;
  bad[4] = 1;
  EXPECT_EQ(error_of([&] { read_gltf(bad, "e.glb"); }), "e.glb: byte 4: GLB version 1 is not supported (expected 2)");
  bad = glb + "    ";
  EXPECT_EQ(
      error_of([&] { read_gltf(bad, "e.glb"); }),
      fmt::format("e.glb: byte 8: the GLB header declares {} bytes, but the file has {}", glb.size(), glb.size() + 4));
  bad = glb + "\x04\0\0\0";  // a third chunk header cut short
  std::memcpy(bad.data() + 8, std::array<std::uint32_t, 1>{std::uint32_t(bad.size())}.data(), 4);
  EXPECT_EQ(error_of([&] { read_gltf(bad, "e.glb"); }),
            fmt::format("e.glb: byte {}: the file ends inside a chunk header", glb.size()));
  bad = glb;
  const std::uint32_t json_length = u32_at(glb, 12);
  std::memcpy(bad.data() + 12, std::array<std::uint32_t, 1>{json_length + 1000}.data(), 4);
  EXPECT_EQ(error_of([&] { read_gltf(bad, "e.glb"); }),
            fmt::format("e.glb: byte 12: chunk 0 declares {} bytes, but only {} follow its header", json_length + 1000,
                        glb.size() - 20));
  std::memcpy(bad.data() + 12, std::array<std::uint32_t, 1>{json_length - 2}.data(), 4);
  EXPECT_EQ(error_of([&] { read_gltf(bad, "e.glb"); }),
            fmt::format("e.glb: byte 12: chunk 0 has {} bytes, not a multiple of 4", json_length - 2));
  bad = glb;
  std::memcpy(bad.data() + 16, std::array<std::uint32_t, 1>{0x004E4942}.data(), 4);
  EXPECT_EQ(error_of([&] { read_gltf(bad, "e.glb"); }),
            "e.glb: byte 16: the first chunk has type 0x004E4942; it must be JSON (0x4E4F534A)");
  bad = glb;
  std::memcpy(bad.data() + 20 + json_length + 4, std::array<std::uint32_t, 1>{0x12345678}.data(), 4);
  EXPECT_EQ(
      error_of([&] { read_gltf(bad, "e.glb"); }),
      fmt::format("e.glb: byte {}: the second chunk has type 0x12345678; normalkit expects BIN (0x004E4942) there",
                  24 + json_length));
}

TEST(GltfErrors, JsonAndBuffers) {
  EXPECT_EQ(error_of([] { read_gltf("{\"asset\": ", "e.gltf"); }).rfind("e.gltf: invalid glTF: ", 0), 0u);
  const std::string missing_bin =
      R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": "missing.bin"}]})";
  const std::filesystem::path dir = test::temp_dir("gltf-missing");
  EXPECT_EQ(error_of([&] { read_gltf(missing_bin, "e.gltf", dir); }),
            fmt::format("e.gltf: external file '{}' does not exist", (dir / "missing.bin").string()));
  EXPECT_EQ(error_of([&] { read_gltf(missing_bin, "e.gltf"); }),
            "e.gltf: external file 'missing.bin' cannot be read: the document was read from memory");
}

TEST(GltfErrors, RequiredExtension) {
  std::string json = triangle_json(float_positions);
  json.insert(
      1, R"("extensionsRequired": ["KHR_draco_mesh_compression"], "extensionsUsed": ["KHR_draco_mesh_compression"], )");
  EXPECT_EQ(read_error(json),
            "e.glb: the document requires KHR_draco_mesh_compression, which normalkit does not decode");
}

TEST(GltfErrors, Accessors) {
  EXPECT_EQ(read_error(triangle_json(R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"})")),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: 4 elements of 12 bytes, 12 bytes apart from byte 0, need "
            "48 bytes, but "
            "bufferView 0 has 36");
  EXPECT_EQ(read_error(triangle_json(
                R"({"bufferView": 0, "byteOffset": 4, "componentType": 5126, "count": 3, "type": "VEC3"})")),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: 3 elements of 12 bytes, 12 bytes apart from byte 4, need "
            "40 bytes, but "
            "bufferView 0 has 36");
  EXPECT_EQ(read_error(triangle_json(R"({"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC3"})")),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: bufferView 3 does not exist (the document has 1)");
  const std::string view = R"({"buffer": 0, "byteLength": 36})";
  std::string json = triangle_json(float_positions);
  json.replace(json.find(view), view.size(), R"({"buffer": 0, "byteLength": 36, "byteOffset": 8})");
  EXPECT_EQ(read_error(json),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: bufferView 0 covers bytes 8..44 of buffer 0, which has 36 "
            "bytes");
  json = triangle_json(float_positions);
  json.replace(json.find(view), view.size(), R"({"buffer": 0, "byteLength": 36, "byteStride": 8})");
  EXPECT_EQ(read_error(json),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: bufferView 0 has byteStride 8, less than the 12 bytes of "
            "one element");
  EXPECT_EQ(
      read_error(triangle_json(R"({"bufferView": 0, "componentType": 5122, "count": 3, "type": "VEC3"})")),
      "e.glb: mesh 0 primitive 0: POSITION accessor 0 has component type SHORT; normalkit reads float positions only "
      "(KHR_mesh_quantization is not supported)");
  EXPECT_EQ(read_error(triangle_json(R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC2"})")),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0 has type VEC2, expected VEC3");
  EXPECT_EQ(
      read_error(triangle_json(R"({"componentType": 5126, "count": 100000, "type": "VEC3"})")),
      fmt::format("e.glb: mesh 0 primitive 0: POSITION accessor 0: 100000 elements without a bufferView are more than "
                  "normalkit "
                  "accepts for this input ({}: one per byte of the file and its buffers)",
                  make_glb(triangle_json(R"({"componentType": 5126, "count": 100000, "type": "VEC3"})"), triangle_bin())
                          .size() +
                      36));
  EXPECT_EQ(read_error(triangle_json(float_positions), triangle_bin(INFINITY)),
            "e.glb: mesh 0 primitive 0: POSITION of vertex 2 is not finite (inf, 1, 0)");
}

TEST(GltfErrors, Sparse) {
  // Sparse index 9 in the first byte of the buffer (as u8), one value from byte 24.
  std::string bin = triangle_bin();
  bin[0] = 9;
  const std::string sparse = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 0, "byteOffset": 24}}})";
  EXPECT_EQ(read_error(triangle_json(sparse), bin),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: sparse index 0 is 9, but the accessor has 3 elements");
  const std::string too_many = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "sparse": {"count": 4, "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 0}}})";
  EXPECT_EQ(read_error(triangle_json(too_many)),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: sparse count 4 is more than the accessor's 3 elements");
  const std::string float_indices = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5126}, "values": {"bufferView": 0}}})";
  EXPECT_EQ(read_error(triangle_json(float_indices)),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: sparse indices have component type FLOAT; they must be "
            "UNSIGNED_BYTE, "
            "UNSIGNED_SHORT or UNSIGNED_INT");
  const std::string values_outside = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 0, "byteOffset": 28}}})";
  EXPECT_EQ(read_error(triangle_json(values_outside)),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0 sparse values: 1 elements of 12 bytes, 12 bytes apart from "
            "byte 28, need "
            "40 bytes, but bufferView 0 has 36");
}

TEST(GltfErrors, PrimitivesAndIndices) {
  EXPECT_EQ(read_error(triangle_json(float_positions, "", R"("NORMAL": 0)")),
            "e.glb: mesh 0 primitive 0 has no POSITION attribute");
  EXPECT_EQ(read_error(triangle_json(float_positions, "", R"("POSITION": 0, "NORMAL": 9)")),
            "e.glb: mesh 0 primitive 0: NORMAL refers to accessor 9, but the document has 1");
  EXPECT_EQ(read_error(triangle_json(float_positions,
                                     R"(, {"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3"})",
                                     R"("POSITION": 0, "NORMAL": 1)")),
            "e.glb: mesh 0 primitive 0: attribute NORMAL (accessor 1) has 2 elements, but POSITION has 3");
  EXPECT_EQ(
      read_error(triangle_json(float_positions,
                               R"(, {"bufferView": 0, "componentType": 5123, "count": 3, "type": "VEC3"})",
                               R"("POSITION": 0, "NORMAL": 1)")),
      "e.glb: mesh 0 primitive 0: NORMAL accessor 1 is UNSIGNED_SHORT VEC3; normalkit reads float VEC3 normals only "
      "(KHR_mesh_quantization is not supported)");
  EXPECT_EQ(read_error(triangle_json(float_positions,
                                     R"(, {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"})",
                                     R"("POSITION": 0, "TEXCOORD_0": 1)")),
            "e.glb: mesh 0 primitive 0: TEXCOORD_0 is FLOAT VEC3; glTF texcoords are VEC2 of FLOAT or normalized "
            "UNSIGNED_BYTE / "
            "UNSIGNED_SHORT");
  // Index 7 in a u16 index accessor over bytes 0..6 of the buffer.
  std::string bin = triangle_bin();
  const std::uint16_t indices[3] = {0, 1, 7};
  std::string with_indices = bin;
  std::memcpy(with_indices.data(), indices, 6);
  const std::string index_accessor = R"(, {"bufferView": 0, "componentType": 5123, "count": 3, "type": "SCALAR"})";
  // The positions read the same bytes: x of vertex 0 becomes a tiny subnormal, which is finite.
  EXPECT_EQ(
      read_error(triangle_json(float_positions, index_accessor, R"("POSITION": 0)", R"(, "indices": 1)"), with_indices),
      "e.glb: mesh 0 primitive 0: index 2 of accessor 1 is 7, but the primitive has 3 vertices");
  EXPECT_EQ(read_error(triangle_json(float_positions,
                                     R"(, {"bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR"})",
                                     R"("POSITION": 0)", R"(, "indices": 1)")),
            "e.glb: mesh 0 primitive 0: indices accessor 1 has component type FLOAT; indices are UNSIGNED_BYTE, "
            "UNSIGNED_SHORT or "
            "UNSIGNED_INT");
  EXPECT_EQ(read_error(triangle_json(float_positions,
                                     R"(, {"bufferView": 0, "componentType": 5125, "count": 3, "type": "VEC3"})",
                                     R"("POSITION": 0)", R"(, "indices": 1)")),
            "e.glb: mesh 0 primitive 0: indices accessor 1 has type VEC3, expected SCALAR");
  EXPECT_EQ(read_error(triangle_json(float_positions, "", R"("POSITION": 0)", R"(, "indices": 4)")),
            "e.glb: invalid glTF: primitive indices accessor out of bounds");  // tinygltf's own check
}

TEST(GltfErrors, Writer) {
  const std::filesystem::path dir = test::temp_dir("gltf-write-errors");
  const std::string out = (dir / "out.glb").string();
  const auto write_error = [&](const Mesh& mesh) { return error_of([&] { write_mesh(out, mesh); }); };
  EXPECT_EQ(write_error(Mesh{}),
            out + ": write_gltf: the mesh has no vertices; a glTF accessor needs at least one element");
  Mesh corners = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n", "t.obj");
  EXPECT_EQ(write_error(corners),
            out +
                ": write_gltf: the mesh has per-corner normals (normal_indices), but glTF stores one normal per "
                "vertex: split vertices first (nk::split_vertices) so that each vertex has one normal");
  corners.normal_indices.clear();
  corners.normals.push_back({0, 0, 1});
  EXPECT_EQ(write_error(corners), out + ": write_gltf: the mesh has 2 normals for 3 vertices");
  corners.normals.clear();
  corners.indices[2] = 5;
  EXPECT_EQ(write_error(corners), out + ": write_gltf: index 2 of face 0 is 5, but there are 3 vertices");

  const Mesh hand = read_gltf(hand_built_glb(), "hand.glb");
  Mesh no_property = hand;
  no_property.face_properties.clear();
  EXPECT_EQ(write_error(no_property),
            out +
                ": write_gltf: the mesh was read from glTF but has no face property 'gltf_primitive', which "
                "says the glTF primitive of each face");
  Mesh bad_value = hand;
  bad_value.face_properties[0].values[3] = 7;
  EXPECT_EQ(write_error(bad_value),
            out + ": write_gltf: face 3 has gltf_primitive 7, but the glTF document has 4 triangle primitives");
  Mesh short_property = hand;
  short_property.face_properties[0].values.pop_back();
  EXPECT_EQ(write_error(short_property),
            out + ": write_gltf: face property 'gltf_primitive' has 6 values, but the mesh has 7 faces");
  Mesh empty_primitive = hand;
  empty_primitive.face_properties[0].values[2] = 0;
  empty_primitive.face_properties[0].values[3] = 0;
  EXPECT_EQ(write_error(empty_primitive),
            out +
                ": write_gltf: no face belongs to glTF primitive 1 (mesh 0 primitive 1); a glTF primitive "
                "needs at least one triangle");
  Mesh big_color = hand;
  for (Property& p : big_color.vertex_properties)
    if (p.name == "COLOR_0.x") p.values[12] = 300;
  EXPECT_EQ(write_error(big_color),
            out +
                ": write_gltf: mesh 0 primitive 4 COLOR_0 (vertex property COLOR_0.x...): value 300 of element 0 "
                "does not fit UNSIGNED_BYTE");
  Mesh short_column = hand;
  short_column.vertex_properties[0].values.pop_back();
  EXPECT_EQ(write_error(short_column), out + ": write_gltf: vertex property '" +
                                           short_column.vertex_properties[0].name +
                                           "' does not hold one value per vertex (14 values, 15 vertices)");
  // Failed writes leave nothing behind.
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(GltfWrite, RemovedPropertiesDropTheirAttributes) {
  Mesh mesh = read_gltf(hand_built_glb(), "hand.glb");
  std::erase_if(mesh.vertex_properties, [](const Property& p) { return p.name.rfind("COLOR_0", 0) == 0; });
  const std::filesystem::path path = test::temp_dir("gltf-drop") / "drop.glb";
  write_mesh(path, mesh);
  const Glb out = split_glb(file_bytes(path));
  EXPECT_FALSE(out.json["meshes"][0]["primitives"][4]["attributes"].has("COLOR_0"));
  expect_valid_glb(file_bytes(path));
}

}  // namespace
}  // namespace nk

namespace nk {
namespace {

TEST(GltfErrors, MoreContainerAndAccessorCases) {
  std::string header_only = "glTF";
  put<std::uint32_t>(header_only, 2);
  put<std::uint32_t>(header_only, 12);
  EXPECT_EQ(error_of([&] { read_gltf(header_only, "e.glb"); }), "e.glb: byte 12: the GLB has no JSON chunk");
  std::string empty_json = header_only;
  std::memcpy(empty_json.data() + 8, std::array<std::uint32_t, 1>{20}.data(), 4);
  put<std::uint32_t>(empty_json, 0);
  put<std::uint32_t>(empty_json, 0x4E4F534A);
  EXPECT_EQ(error_of([&] { read_gltf(empty_json, "e.glb"); }), "e.glb: byte 12: the JSON chunk is empty");

  const std::string zero_sparse = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "sparse": {"count": 0, "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 0}}})";
  EXPECT_EQ(read_error(triangle_json(zero_sparse)),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: sparse count 0 is not positive");
  const std::string negative_offset = R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    "sparse": {"count": 1, "indices": {"bufferView": 0, "byteOffset": -4, "componentType": 5121}, "values": {"bufferView": 0}}})";
  EXPECT_EQ(read_error(triangle_json(negative_offset)),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: sparse byteOffset is negative");
  // INT (5124) is a tinygltf constant but no glTF 2.0 component type (3.6.2.2).
  EXPECT_EQ(read_error(triangle_json(float_positions,
                                     R"(, {"bufferView": 0, "componentType": 5124, "count": 3, "type": "SCALAR"})",
                                     R"("POSITION": 0, "_ID": 1)")),
            "e.glb: mesh 0 primitive 0: _ID accessor 1: component type 5124 is not a glTF component type");
  const std::string view = R"({"buffer": 0, "byteLength": 36})";
  std::string json = triangle_json(float_positions);
  json.replace(json.find(view), view.size(), R"({"buffer": 2, "byteLength": 36})");
  EXPECT_EQ(read_error(json),
            "e.glb: mesh 0 primitive 0: POSITION accessor 0: bufferView 0 refers to buffer 2, but the document has 1 "
            "buffers");
}

TEST(GltfErrors, WriterTexcoords) {
  const std::string out = (test::temp_dir("gltf-write-uv") / "out.glb").string();
  Mesh mesh = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n", "t.obj");
  EXPECT_EQ(error_of([&] { write_mesh(out, mesh); }),
            out +
                ": write_gltf: the mesh has per-corner texcoords (texcoord_indices), but glTF stores one texcoord per "
                "vertex: split "
                "vertices first (nk::split_vertices)");
  mesh.texcoord_indices.clear();
  EXPECT_EQ(error_of([&] { write_mesh(out, mesh); }), out + ": write_gltf: the mesh has 1 texcoords for 3 vertices");
}

}  // namespace
}  // namespace nk

namespace nk {
namespace {

std::string base64_of(const std::string& bytes) {
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string text;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t triple = std::uint32_t(static_cast<unsigned char>(bytes[i])) << 16;
    if (i + 1 < bytes.size()) triple |= std::uint32_t(static_cast<unsigned char>(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) triple |= static_cast<unsigned char>(bytes[i + 2]);
    text += alphabet[triple >> 18 & 63];
    text += alphabet[triple >> 12 & 63];
    text += i + 1 < bytes.size() ? alphabet[triple >> 6 & 63] : '=';
    text += i + 2 < bytes.size() ? alphabet[triple & 63] : '=';
  }
  return text;
}

// A .gltf with its buffer and a (not decodable, never decoded) PNG in data: URIs.
TEST(GltfRoundTrip, DataUriImageAndBufferSurvive) {
  const std::string image_uri = "data:image/png;base64," + base64_of("\x89PNG not really an image");
  std::string json = triangle_json(float_positions);
  json.replace(
      json.find(R"({"byteLength": 36})"), 18,
      R"({"byteLength": 36, "uri": "data:application/octet-stream;base64,)" + base64_of(triangle_bin()) + R"("})");
  json.insert(1, R"("images": [{"uri": ")" + image_uri + R"(", "name": "fake"}], "textures": [{"source": 0}], )");
  const Mesh mesh = read_gltf(json, "uri.gltf");
  ASSERT_EQ(mesh.vertex_count(), 3u);
  const std::filesystem::path dir = test::temp_dir("gltf-data-uri");
  write_mesh(dir / "out.gltf", mesh, {.gltf_embed_buffers = true});
  const Json out = JsonParser(file_bytes(dir / "out.gltf")).parse();
  EXPECT_EQ(out["images"][0]["uri"].text, image_uri);
  EXPECT_EQ(out["images"][0]["name"].text, "fake");
  EXPECT_EQ(out["textures"][0]["source"].integer(), 0);
  expect_same_geometry(mesh, read_mesh(dir / "out.gltf"));
  // The same document as GLB keeps the image as a data: URI too.
  write_mesh(dir / "out.glb", mesh);
  EXPECT_EQ(split_glb(file_bytes(dir / "out.glb")).json["images"][0]["uri"].text, image_uri);
}

TEST(GltfErrors, KeptAccessorOutOfRange) {
  std::string json = triangle_json(float_positions);
  json.insert(1, R"("animations": [{"channels": [{"sampler": 0, "target": {"path": "translation", "node": 0}}],
                   "samplers": [{"input": 99, "output": 0}]}], "nodes": [{"mesh": 0}], )");
  // tinygltf 2.7 accepts the document; the reader does not use animations; the writer must copy them.
  const Mesh mesh = read_gltf(make_glb(json, triangle_bin()), "e.glb");
  const std::string out = (test::temp_dir("gltf-kept") / "out.glb").string();
  EXPECT_EQ(error_of([&] { write_mesh(out, mesh); }),
            out + ": write_gltf: animation 0 sampler 0 input refers to accessor 99, but the document has 1");
}

}  // namespace
}  // namespace nk

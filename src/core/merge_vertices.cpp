// merge_identical_vertices: one vertex per distinct whole vertex tuple (rules in split.hpp).
//
// Each vertex's tuple is packed into one row of bytes (floats and doubles with -0.0 written as
// +0.0, so that equal values have equal bytes), and meshoptimizer's hash-based
// meshopt_generateVertexRemapMulti numbers the distinct rows in order of first occurrence. Its
// limits (0.18, asserted in indexgenerator.cpp): 1..16 streams, each 1..256 bytes, and an
// index count that is a multiple of three. So a row is cut into windows of 256 bytes, and when
// there are more than 16 windows the call is chained: each further call sees the previous
// call's ids as its first stream and 15 more windows, and two vertices end with one id exactly
// when every window agrees. The index buffer is the identity (every vertex is looked at, in
// order), padded with the last vertex to a multiple of three.
//
// A list property has a length per vertex, which no fixed row can hold: its lists are numbered
// first (each vertex gets the lowest vertex with an equal list), and the row holds that number.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>

#include <meshoptimizer.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "normalkit/error.hpp"
#include "normalkit/split.hpp"
#include "vertex_attributes.hpp"

namespace nk {
namespace {

using detail::canonical_bits;
using detail::gather;
using detail::gather_property;
using detail::mix;

constexpr std::size_t window_bytes = 256;  // meshoptimizer's largest stream element
constexpr std::size_t max_streams = 16;    // and its most streams per call

void check_attributes(const Mesh& mesh) {
  validate(mesh.view());
  const std::size_t vertex_count = mesh.vertex_count();
  if (vertex_count >= std::numeric_limits<std::uint32_t>::max())
    throw Error("merge_identical_vertices: " + std::to_string(vertex_count) + " vertices do not fit 32-bit indices");
  const auto count_error = [&](const std::string& what, std::size_t count) {
    return Error("merge_identical_vertices: " + std::to_string(count) + " " + what + " without indices, but " +
                 std::to_string(vertex_count) + " vertices");
  };
  if (mesh.normal_indices.empty() && !mesh.normals.empty() && mesh.normals.size() != vertex_count)
    throw count_error("normals", mesh.normals.size());
  if (mesh.texcoord_indices.empty() && !mesh.texcoords.empty() && mesh.texcoords.size() != vertex_count)
    throw count_error("texcoords", mesh.texcoords.size());
  for (const Property& property : mesh.vertex_properties) {
    // Lists must also start at 0 here.
    const bool fits = detail::holds_one_per_element(property, vertex_count) &&
                      (!property.is_list || property.list_offsets.front() == 0);
    if (!fits)
      throw Error("merge_identical_vertices: vertex property '" + property.name +
                  "' does not hold one value per vertex (" + std::to_string(vertex_count) + " vertices)");
  }
}

// Per vertex: the lowest vertex whose list in `property` is equal (same length, same values).
std::vector<std::uint32_t> number_lists(const Property& property, std::size_t vertex_count) {
  const auto list = [&](std::size_t v) {
    return std::span<const double>(property.values.data() + property.list_offsets[v],
                                   property.list_offsets[v + 1] - property.list_offsets[v]);
  };
  const auto equal = [&](std::span<const double> a, std::span<const double> b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                      [](double x, double y) { return canonical_bits(x) == canonical_bits(y); });
  };
  std::vector<std::uint32_t> ids(vertex_count);
  std::unordered_multimap<std::uint64_t, std::uint32_t> first_of_hash;
  first_of_hash.reserve(vertex_count);
  for (std::size_t v = 0; v < vertex_count; ++v) {
    const std::span<const double> values = list(v);
    std::uint64_t h = mix(values.size());
    for (const double x : values) h = mix(h ^ canonical_bits(x));
    ids[v] = std::uint32_t(v);
    const auto [begin, end] = first_of_hash.equal_range(h);
    const auto match = std::find_if(begin, end, [&](const auto& entry) { return equal(list(entry.second), values); });
    if (match != end)
      ids[v] = match->second;
    else
      first_of_hash.emplace(h, std::uint32_t(v));
  }
  return ids;
}

// The rows: position, normal, texcoord, then each property, all in canonical bytes.
class Rows {
 public:
  explicit Rows(const Mesh& mesh) : vertex_count_(mesh.vertex_count()) {
    per_vertex_normals_ = mesh.normal_indices.empty() && !mesh.normals.empty();
    per_vertex_texcoords_ = mesh.texcoord_indices.empty() && !mesh.texcoords.empty();
    width_ = 3 * sizeof(float) + (per_vertex_normals_ ? 3 * sizeof(float) : 0) +
             (per_vertex_texcoords_ ? 2 * sizeof(float) : 0);
    for (const Property& property : mesh.vertex_properties) {
      if (property.is_list) list_ids_.push_back(number_lists(property, vertex_count_));
      width_ += property.is_list ? sizeof(std::uint32_t) : sizeof(std::uint64_t);
    }
    bytes_.resize(vertex_count_ * width_);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertex_count_, 1 << 14), [&](const auto& range) {
      for (std::size_t v = range.begin(); v < range.end(); ++v) fill(mesh, v);
    });
  }

  std::size_t width() const { return width_; }
  const unsigned char* data() const { return bytes_.data(); }

 private:
  template <typename T>
  static unsigned char* put(unsigned char* at, T value) {
    std::memcpy(at, &value, sizeof(T));
    return at + sizeof(T);
  }
  static unsigned char* put(unsigned char* at, const Vec3& p) {
    return put(put(put(at, canonical_bits(p.x)), canonical_bits(p.y)), canonical_bits(p.z));
  }

  void fill(const Mesh& mesh, std::size_t v) {
    unsigned char* at = bytes_.data() + v * width_;
    at = put(at, mesh.positions[v]);
    if (per_vertex_normals_) at = put(at, mesh.normals[v]);
    if (per_vertex_texcoords_)
      at = put(put(at, canonical_bits(mesh.texcoords[v].x)), canonical_bits(mesh.texcoords[v].y));
    std::size_t list = 0;
    for (const Property& property : mesh.vertex_properties)
      at = property.is_list ? put(at, list_ids_[list++][v]) : put(at, canonical_bits(property.values[v]));
  }

  std::size_t vertex_count_;
  bool per_vertex_normals_ = false, per_vertex_texcoords_ = false;
  std::size_t width_ = 0;
  std::vector<std::vector<std::uint32_t>> list_ids_;
  std::vector<unsigned char> bytes_;
};

// old_to_new over the rows, numbered in order of first occurrence; returns the distinct count.
std::size_t remap_rows(const Rows& rows, std::size_t vertex_count, std::vector<std::uint32_t>& old_to_new) {
  if (vertex_count == 0 || vertex_count >= std::numeric_limits<std::uint32_t>::max()) return 0;  // checked before
  std::vector<unsigned int> identity((vertex_count + 2) / 3 * 3);
  for (std::size_t i = 0; i < identity.size(); ++i) identity[i] = unsigned(std::min(i, vertex_count - 1));
  std::vector<unsigned int> remap(vertex_count), previous;
  std::size_t distinct = 0;
  for (std::size_t offset = 0; offset < rows.width();) {
    std::vector<meshopt_Stream> streams;
    if (offset > 0) {
      previous = remap;
      streams.push_back({previous.data(), sizeof(unsigned int), sizeof(unsigned int)});
    }
    while (streams.size() < max_streams && offset < rows.width()) {
      const std::size_t size = std::min(window_bytes, rows.width() - offset);
      streams.push_back({rows.data() + offset, size, rows.width()});
      offset += size;
    }
    distinct = meshopt_generateVertexRemapMulti(remap.data(), identity.data(), identity.size(), vertex_count,
                                                streams.data(), streams.size());
  }
  old_to_new.assign(remap.begin(), remap.end());
  return distinct;
}

// `l 3 4/2 5` or `p 7`: 1-based absolute vertex references (the OBJ reader resolved relative
// ones), each optionally followed by "/texcoord".
std::string renumber_statement(const std::string& statement, std::span<const std::uint32_t> old_to_new) {
  if (statement.size() < 2 || (statement[0] != 'l' && statement[0] != 'p') || statement[1] != ' ') return statement;
  std::string result(1, statement[0]);
  std::size_t k = 1;
  while (k < statement.size()) {
    while (k < statement.size() && statement[k] == ' ') ++k;
    const std::size_t start = k;
    while (k < statement.size() && statement[k] != ' ') ++k;
    if (k == start) break;
    const std::string_view token(statement.data() + start, k - start);
    const std::size_t slash = std::min(token.find('/'), token.size());
    std::uint64_t reference = 0;
    const auto [rest, error] = std::from_chars(token.data(), token.data() + slash, reference);
    result += ' ';
    if (error == std::errc() && rest == token.data() + slash && reference >= 1 && reference <= old_to_new.size())
      result += std::to_string(std::uint64_t(old_to_new[reference - 1]) + 1) + std::string(token.substr(slash));
    else
      result += token;
  }
  return result;
}

}  // namespace

void renumber_vertex_references(Mesh& mesh, std::span<const std::uint32_t> old_to_new) {
  for (std::string& statement : mesh.obj_extra_statements) statement = renumber_statement(statement, old_to_new);
  for (ExtraElement& element : mesh.extra_elements) {
    if (element.name != "edge") continue;
    for (Property& property : element.properties) {
      if (property.is_list || (property.name != "vertex1" && property.name != "vertex2")) continue;
      for (double& value : property.values)
        if (value >= 0 && value < double(old_to_new.size()) && value == double(std::uint64_t(value)))
          value = double(old_to_new[std::size_t(value)]);
    }
  }
}

Mesh merge_identical_vertices(Mesh mesh, std::vector<std::uint32_t>* new_to_old_out) {
  check_attributes(mesh);
  const std::size_t vertex_count = mesh.vertex_count();
  std::vector<std::uint32_t> old_to_new, new_to_old;
  if (vertex_count > 0) {
    const std::size_t distinct = remap_rows(Rows(mesh), vertex_count, old_to_new);
    new_to_old.reserve(distinct);
    for (std::size_t v = 0; v < vertex_count; ++v)
      if (old_to_new[v] == new_to_old.size()) new_to_old.push_back(std::uint32_t(v));
  }
  if (new_to_old.size() < vertex_count) {
    mesh.positions = gather(mesh.positions, new_to_old);
    if (mesh.normal_indices.empty() && !mesh.normals.empty()) mesh.normals = gather(mesh.normals, new_to_old);
    if (mesh.texcoord_indices.empty() && !mesh.texcoords.empty()) mesh.texcoords = gather(mesh.texcoords, new_to_old);
    for (Property& property : mesh.vertex_properties) gather_property(property, new_to_old);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.indices.size(), 1 << 16), [&](const auto& range) {
      for (std::size_t c = range.begin(); c < range.end(); ++c) mesh.indices[c] = old_to_new[mesh.indices[c]];
    });
    renumber_vertex_references(mesh, old_to_new);
  }
  if (new_to_old_out) *new_to_old_out = std::move(new_to_old);
  return mesh;
}

}  // namespace nk

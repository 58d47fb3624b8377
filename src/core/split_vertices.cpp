// split_vertices: one vertex per distinct (vertex, normal, texcoord) tuple (rules in split.hpp).
//
// The usual tool is a hash table over every corner's whole tuple (meshoptimizer's
// meshopt_generateVertexRemapMulti on the unindexed corner streams). We know more than such a
// tool: only corners of the same input vertex can share a new vertex. So the search is per
// vertex, through arrays indexed by the vertex:
//
//   first_corner[v]  the first corner of v; every later corner of v is compared with it first.
//                    On smooth parts of a mesh all corners of a vertex agree, and this one
//                    comparison (with a corner seen a few faces ago, still in cache) is all.
//   chain_head[v]    the further distinct tuples of v, as a short list of (corner, local id).
//                    A flat-shaded vertex has as many tuples as faces, about six.
//   big_tuples       a hash table on (vertex, tuple) for the tuples of a vertex beyond the
//                    first chain_limit, so a fan of 100,000 flat triangles stays linear.
//
// The pass gives each corner a local id (which copy of its vertex it uses), in corner order.
// Then the copies are numbered by a prefix sum over the vertices, and the index of each corner
// is base[v] + local id: a second, parallel pass.
#include "normalkit/split.hpp"

#include <algorithm>
#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "mesh_scan.hpp"
#include "normalkit/error.hpp"
#include "vertex_attributes.hpp"
#include "vertex_order.hpp"

namespace nk {
namespace {

constexpr std::uint32_t none = VertexSplit::no_corner;

using detail::canonical_bits;
using detail::gather;
using detail::gather_property;
using detail::mix;

// The attribute tuple of each corner, compared bit by bit.
class CornerTuples {
 public:
  CornerTuples(std::span<const Vec3> normals, const CornerTexcoords& texcoords)
      : normals_(normals), texcoords_(texcoords) {}

  bool same(std::uint32_t a, std::uint32_t b) const {
    if (!same(normals_[a], normals_[b])) return false;
    if (texcoords_.indices.empty()) return true;
    const std::uint32_t ta = texcoords_.indices[a], tb = texcoords_.indices[b];
    return ta == tb || same(texcoords_.values[ta], texcoords_.values[tb]);
  }

  std::uint64_t hash(std::uint32_t vertex, std::uint32_t corner) const {
    const Vec3& n = normals_[corner];
    std::uint64_t h = mix(std::uint64_t(vertex) << 32 | canonical_bits(n.x));
    h = mix(h ^ (std::uint64_t(canonical_bits(n.y)) << 32 | canonical_bits(n.z)));
    if (!texcoords_.indices.empty()) {
      const Vec2& t = texcoords_.values[texcoords_.indices[corner]];
      h = mix(h ^ (std::uint64_t(canonical_bits(t.x)) << 32 | canonical_bits(t.y)));
    }
    return h;
  }

 private:
  static bool same(const Vec3& a, const Vec3& b) {
    return canonical_bits(a.x) == canonical_bits(b.x) && canonical_bits(a.y) == canonical_bits(b.y) &&
           canonical_bits(a.z) == canonical_bits(b.z);
  }
  static bool same(const Vec2& a, const Vec2& b) {
    return canonical_bits(a.x) == canonical_bits(b.x) && canonical_bits(a.y) == canonical_bits(b.y);
  }
  std::span<const Vec3> normals_;
  CornerTexcoords texcoords_;
};

// A copy of a vertex beyond its first: the corner that created it and its local id.
struct Copy {
  std::uint32_t corner;
  std::uint32_t local;
  std::uint32_t next;  // next copy of the same vertex in its chain, or none
};

// Per-vertex search for the copy a corner uses (see the top of the file).
class CopyFinder {
 public:
  static constexpr std::uint32_t chain_limit = 16;

  CopyFinder(std::size_t vertex_count, std::span<const std::uint32_t> indices, const CornerTuples& tuples)
      : indices_(indices),
        tuples_(tuples),
        first_corner_(vertex_count, none),
        copies_of_(vertex_count, 0),
        chain_head_(vertex_count, none) {
    // Address space only: pages are touched as copies are made, and the vector never moves.
    copies_.reserve(indices.size());
  }

  // Local id of corner c of vertex v: 0 for the first tuple of v, 1 for the second...
  std::uint32_t local_id(std::uint32_t c, std::uint32_t v) {
    const std::uint32_t first = first_corner_[v];
    if (first == none) {
      first_corner_[v] = c;
      copies_of_[v] = 1;
      return 0;
    }
    if (tuples_.same(c, first)) return 0;
    for (std::uint32_t k = chain_head_[v]; k != none; k = copies_[k].next)
      if (tuples_.same(c, copies_[k].corner)) return copies_[k].local;
    if (copies_of_[v] <= chain_limit) {
      copies_.push_back({c, copies_of_[v], chain_head_[v]});
      chain_head_[v] = std::uint32_t(copies_.size() - 1);
      return copies_of_[v]++;
    }
    return big_vertex_local_id(c, v);
  }

  std::span<const std::uint32_t> first_corner() const { return first_corner_; }
  std::span<const Copy> copies() const { return copies_; }
  std::vector<std::uint32_t>& copies_of() { return copies_of_; }

 private:
  // Open addressing with linear probing over copies_ indices, kept at most half full.
  std::uint32_t big_vertex_local_id(std::uint32_t c, std::uint32_t v) {
    if (2 * (big_count_ + 1) > big_table_.size()) grow();
    const std::size_t mask = big_table_.size() - 1;
    for (std::size_t slot = tuples_.hash(v, c) & mask;; slot = (slot + 1) & mask) {
      const std::uint32_t k = big_table_[slot];
      if (k == none) {
        copies_.push_back({c, copies_of_[v], none});
        big_table_[slot] = std::uint32_t(copies_.size() - 1);
        ++big_count_;
        return copies_of_[v]++;
      }
      const std::uint32_t other = copies_[k].corner;
      if (indices_[other] == v && tuples_.same(c, other)) return copies_[k].local;
    }
  }

  void grow() {
    std::vector<std::uint32_t> old = std::move(big_table_);
    big_table_.assign(std::max<std::size_t>(64, 2 * old.size()), none);
    const std::size_t mask = big_table_.size() - 1;
    for (const std::uint32_t k : old) {
      if (k == none) continue;
      const std::uint32_t corner = copies_[k].corner;
      std::size_t slot = tuples_.hash(indices_[corner], corner) & mask;
      while (big_table_[slot] != none) slot = (slot + 1) & mask;
      big_table_[slot] = k;
    }
  }

  std::span<const std::uint32_t> indices_;
  const CornerTuples& tuples_;
  std::vector<std::uint32_t> first_corner_;
  std::vector<std::uint32_t> copies_of_;  // number of copies (distinct tuples) of each vertex so far
  std::vector<std::uint32_t> chain_head_;
  std::vector<Copy> copies_;
  std::vector<std::uint32_t> big_table_;
  std::size_t big_count_ = 0;
};

void check_inputs(const MeshView& mesh, std::span<const Vec3> corner_normals, const CornerTexcoords& texcoords) {
  validate(mesh);
  if (mesh.indices.size() >= std::numeric_limits<std::uint32_t>::max())
    throw Error("split_vertices: " + std::to_string(mesh.indices.size()) + " corners do not fit 32-bit indices");
  if (corner_normals.size() != mesh.indices.size())
    throw Error("split_vertices: " + std::to_string(corner_normals.size()) + " corner normals, but the mesh has " +
                std::to_string(mesh.indices.size()) + " corners");
  if (texcoords.indices.empty()) return;
  if (texcoords.indices.size() != mesh.indices.size())
    throw Error("split_vertices: " + std::to_string(texcoords.indices.size()) + " texcoord indices, but the mesh has " +
                std::to_string(mesh.indices.size()) + " corners");
  for (std::size_t c = 0; c < texcoords.indices.size(); ++c)
    if (texcoords.indices[c] >= texcoords.values.size())
      throw Error("split_vertices: texcoord index of corner " + std::to_string(c) + " is " +
                  std::to_string(texcoords.indices[c]) + ", but there are " + std::to_string(texcoords.values.size()) +
                  " texcoords");
}

// --- the Mesh overload: carrying every attribute to the copies ------------------------------

// `caller` names the public function in messages.
void check_vertex_attributes(const Mesh& mesh, const std::string& caller) {
  const std::size_t vertex_count = mesh.vertex_count();
  if (mesh.texcoord_indices.empty() && !mesh.texcoords.empty() && mesh.texcoords.size() != vertex_count)
    throw Error(caller + ": " + std::to_string(mesh.texcoords.size()) + " texcoords without texcoord indices, but " +
                std::to_string(vertex_count) + " vertices");
  for (const Property& property : mesh.vertex_properties) {
    if (!detail::holds_one_per_element(property, vertex_count))
      throw Error(caller + ": vertex property '" + property.name + "' does not hold one value per vertex (" +
                  std::to_string(vertex_count) + " vertices)");
  }
}

// Value of a per-corner stream for each new vertex, read at its source corner.
template <typename T, typename ValueOfCorner>
std::vector<T> from_source_corners(std::span<const std::uint32_t> source_corner, const ValueOfCorner& value_of) {
  std::vector<T> result(source_corner.size());
  for (std::size_t n = 0; n < source_corner.size(); ++n)
    if (source_corner[n] != none) result[n] = value_of(source_corner[n]);
  return result;
}

}  // namespace

VertexSplit split_vertices(const MeshView& mesh, std::span<const Vec3> corner_normals,
                           const CornerTexcoords& texcoords) {
  check_inputs(mesh, corner_normals, texcoords);
  const std::size_t vertex_count = mesh.vertex_count(), corner_count = mesh.indices.size();
  const CornerTuples tuples(corner_normals, texcoords);
  CopyFinder finder(vertex_count, mesh.indices, tuples);

  VertexSplit split;
  split.input_vertices = vertex_count;
  split.indices.reserve(corner_count);  // filled in order, without zeroing 4 bytes per corner first
  for (std::size_t c = 0; c < corner_count; ++c)
    split.indices.push_back(finder.local_id(std::uint32_t(c), mesh.indices[c]));

  // Number the copies: base[v] = copies of the vertices before v (an unused vertex keeps one).
  std::vector<std::uint32_t>& base = finder.copies_of();
  std::uint32_t total = 0;
  for (std::uint32_t& count : base) {
    const std::uint32_t copies = std::max<std::uint32_t>(count, 1);
    count = total;
    total += copies;
  }
  if (total >= std::numeric_limits<std::uint32_t>::max())
    throw Error("split_vertices: too many vertices after the split");

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, corner_count, 1 << 16), [&](const auto& range) {
    for (std::size_t c = range.begin(); c < range.end(); ++c) split.indices[c] += base[mesh.indices[c]];
  });
  split.new_to_old.reserve(total);
  split.source_corner.resize(total);
  for (std::uint32_t v = 0; v < vertex_count; ++v) {
    const std::uint32_t end = v + 1 < vertex_count ? base[v + 1] : total;
    split.new_to_old.insert(split.new_to_old.end(), end - base[v], v);
    split.source_corner[base[v]] = finder.first_corner()[v];
  }
  for (const Copy& copy : finder.copies())
    split.source_corner[base[mesh.indices[copy.corner]] + copy.local] = copy.corner;
  return split;
}

SplitMesh split_vertices(Mesh mesh, std::span<const Vec3> corner_normals) {
  check_vertex_attributes(mesh, "split_vertices");
  const bool corner_texcoords = !mesh.texcoord_indices.empty();
  const CornerTexcoords texcoords =
      corner_texcoords ? CornerTexcoords{mesh.texcoords, mesh.texcoord_indices} : CornerTexcoords{};
  VertexSplit split = split_vertices(mesh.view(), corner_normals, texcoords);
  const std::span<const std::uint32_t> new_to_old = split.new_to_old, source = split.source_corner;

  // Everything is computed before any field is replaced: corner_normals may view this mesh's data.
  std::vector<Vec3> normals = from_source_corners<Vec3>(source, [&](std::uint32_t c) { return corner_normals[c]; });
  if (corner_texcoords)
    mesh.texcoords =
        from_source_corners<Vec2>(source, [&](std::uint32_t c) { return mesh.texcoords[mesh.texcoord_indices[c]]; });
  else if (!mesh.texcoords.empty())
    mesh.texcoords = gather(mesh.texcoords, new_to_old);
  mesh.texcoord_indices.clear();
  mesh.normals = std::move(normals);
  mesh.normal_indices.clear();
  mesh.positions = gather(mesh.positions, new_to_old);
  for (Property& property : mesh.vertex_properties) gather_property(property, new_to_old);
  mesh.indices = std::move(split.indices);
  return {std::move(mesh), std::move(split.new_to_old)};
}

std::vector<std::uint32_t> first_use_order(const MeshView& mesh) {
  validate(mesh);
  std::vector<std::uint32_t> order(mesh.vertex_count());
  detail::first_use_order(mesh.indices, mesh.vertex_count(), order, {});
  return order;
}

Mesh renumber_vertices(Mesh mesh, std::span<const std::uint32_t> new_to_old) {
  const std::size_t vertex_count = mesh.vertex_count();
  const std::vector<std::uint32_t> old_to_new =
      detail::inverse_permutation(new_to_old, vertex_count, "renumber_vertices", "vertices");
  check_vertex_attributes(mesh, "renumber_vertices");
  if (mesh.normal_indices.empty() && !mesh.normals.empty() && mesh.normals.size() != vertex_count)
    throw Error("renumber_vertices: " + std::to_string(mesh.normals.size()) + " normals without normal indices, but " +
                std::to_string(vertex_count) + " vertices");
  validate(mesh.view());
  mesh.positions = gather(mesh.positions, new_to_old);
  if (mesh.normal_indices.empty() && !mesh.normals.empty()) mesh.normals = gather(mesh.normals, new_to_old);
  if (mesh.texcoord_indices.empty() && !mesh.texcoords.empty()) mesh.texcoords = gather(mesh.texcoords, new_to_old);
  for (Property& property : mesh.vertex_properties) gather_property(property, new_to_old);
  for (std::uint32_t& index : mesh.indices) index = old_to_new[index];
  renumber_vertex_references(mesh, old_to_new);  // a renumbering maps each vertex to one vertex
  return mesh;
}

}  // namespace nk

// Topology: the connectivity of a mesh, built once from its indices and reused for new positions.
//
// Holds the vertex -> corner adjacency as CSR arrays (corners of vertex v are
// corners()[corner_offsets()[v] .. corner_offsets()[v+1]), in ascending corner order), the
// corner -> face map, and the per-block vertex bounds the parallel normal kernels use. With
// weld on, vertices with identical positions are merged first: adjacency is over the welded
// ("canonical") vertices and every vertex maps to its canonical one.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "normalkit/huge_pages.hpp"
#include "normalkit/mesh.hpp"

namespace nk {

struct CornerCache;
namespace detail {
struct RangeFaces;
struct FrameCache;
}  // namespace detail

struct TopologyOptions {
  bool weld = false;  // merge vertices whose positions are identical (nk::weld_vertices, tolerance 0)
};

class Topology {
 public:
  // Validates the mesh (nk::Error on bad input) and builds the adjacency.
  static Topology build(const MeshView& mesh, const TopologyOptions& options = {});
  // The same, but without weld it refers to mesh.indices instead of keeping a copy (4 bytes per
  // corner less, and no copy to make): they must stay alive and unchanged while this Topology
  // or a copy of it is used. The library's one-shot calls (corner_normals(mesh, ...) and the
  // like) use it; with weld the remapped indices are the Topology's own, as with build.
  static Topology build_borrowing(const MeshView& mesh, const TopologyOptions& options = {});

  std::size_t vertex_count() const { return vertex_count_; }
  std::size_t face_count() const { return face_offsets_.empty() ? corner_count() / 3 : face_offsets_.size() - 1; }
  std::size_t corner_count() const { return indices().size(); }

  // The indices adjacency follows: the input's, or remapped to canonical vertices when welded.
  std::span<const std::uint32_t> indices() const {
    return borrowed_indices_.data() ? borrowed_indices_ : std::span<const std::uint32_t>(indices_);
  }
  std::span<const std::uint32_t> face_offsets() const { return face_offsets_; }
  MeshView view(std::span<const Vec3> positions) const { return {positions, indices(), face_offsets_}; }

  // vertex -> corners, CSR; vertex_count()+1 offsets.
  std::span<const std::uint32_t> corner_offsets() const { return corner_offsets_; }
  std::span<const std::uint32_t> vertex_corners() const { return vertex_corners_; }
  std::span<const std::uint32_t> corners_of(std::uint32_t vertex) const {
    return std::span<const std::uint32_t>(vertex_corners_)
        .subspan(corner_offsets_[vertex], corner_offsets_[vertex + 1] - corner_offsets_[vertex]);
  }
  // corner -> face (empty for triangle meshes: the face of corner c is c / 3).
  std::uint32_t face_of_corner(std::uint32_t corner) const {
    return corner_faces_.empty() ? corner / 3 : corner_faces_[corner];
  }
  // vertex -> canonical vertex (identity when not welded; then this span is empty).
  std::span<const std::uint32_t> canonical() const { return canonical_; }
  bool welded() const { return !canonical_.empty(); }
  std::size_t welded_vertices() const { return welded_vertices_; }

  // Per block of `block_faces` faces: smallest and largest vertex index used, and which of at
  // most 64 equal slices of the vertices it uses (bit k: an index v with v >> s == k, s the
  // smallest shift that leaves vertex_count() - 1 below 64). Internal to the normal kernels,
  // public so other core algorithms can share them.
  static constexpr std::size_t block_faces = 4096;
  std::span<const std::uint32_t> block_min_vertex() const { return block_min_; }
  std::span<const std::uint32_t> block_max_vertex() const { return block_max_; }
  std::span<const std::uint64_t> block_vertex_buckets() const { return block_buckets_; }

  // Only when the faces visit the vertices in a cache-hostile order (a shuffled mesh; see
  // docs/normals.md, Vertex order), else empty: the vertices in order of first use
  // (new -> old), indices() renumbered into that order, and their block bounds. The vertex
  // normal kernels scatter into that order instead, which changes no result. Internal to them.
  std::span<const std::uint32_t> first_use_order() const { return first_use_order_; }
  std::span<const std::uint32_t> first_use_indices() const { return first_use_indices_; }
  std::span<const std::uint32_t> first_use_block_min_vertex() const { return first_use_block_min_; }
  std::span<const std::uint32_t> first_use_block_max_vertex() const { return first_use_block_max_; }
  std::span<const std::uint64_t> first_use_block_vertex_buckets() const { return first_use_block_buckets_; }
  // The corner offsets in that numbering: renumbered vertex n has
  // first_use_corner_offsets()[n + 1] - first_use_corner_offsets()[n] corners.
  std::span<const std::uint32_t> first_use_corner_offsets() const { return first_use_offsets_; }

  // Per range of the vertex sums' partition, the faces of shared blocks that reach into the
  // range (src/core/range_faces.hpp), for the summed indices (first_use_indices() when there are
  // any, else indices()): listed on the first call, for the partition of the calling thread
  // count, and kept (thread-safe; copies of this Topology share them). Null when nothing is
  // listed: a polygon mesh, one range, or beyond one entry per face. Internal to the normal
  // kernels, whose per-frame vertex sums make the first call.
  const detail::RangeFaces* range_faces() const;
  // The position scale of the positions this Topology was last given (at build, then by each
  // per-frame vertex-normal call), 0 for a default-constructed one: the per-frame vertex sums
  // start from it and confirm it from the positions they read (docs/normals.md, The per-frame
  // position check). Any value is safe: a wrong one costs a second pass. Thread-safe; copies
  // share it.
  // Internal to the normal kernels.
  float scale_hint() const;
  void set_scale_hint(float scale) const;
  // The vertices with no corner, ascending (welded-away vertices among them): worked out on the
  // first call and kept (thread-safe; copies share them). Internal to the normal kernels.
  std::span<const std::uint32_t> unused_vertices() const;

  // Per vertex, whether its corners form one manifold fan, and its boundary edges: internal to
  // corner normals (src/core/one_fan_vertices.hpp). A property of the indices alone, worked out
  // on the first call and kept (thread-safe; copies of this Topology share it).
  std::span<const std::uint8_t> fan_shapes() const;
  // What corner normals keep between calls: the fan shapes and their scratch (14 bytes per
  // vertex once used; src/core/corner_cache.hpp). Null only for a default-constructed Topology.
  CornerCache* corner_cache() const { return corner_cache_.get(); }

 private:
  // Arrays the size of the index buffer: on huge pages (huge_pages.hpp), where building them
  // would otherwise be mostly page faults, and not zeroed by resize: build fills each of them.
  using Indices = std::vector<std::uint32_t, FillLaterAllocator<std::uint32_t>>;

  static Topology build_from(const MeshView& mesh, const TopologyOptions& options, bool borrow);

  std::size_t vertex_count_ = 0;
  Indices indices_;                                  // empty when borrowed
  std::span<const std::uint32_t> borrowed_indices_;  // the caller's (build_borrowing), else empty
  std::vector<std::uint32_t> face_offsets_;
  Indices corner_offsets_;
  Indices vertex_corners_;
  Indices corner_faces_;
  Indices canonical_;
  std::size_t welded_vertices_ = 0;
  std::vector<std::uint32_t> block_min_;
  std::vector<std::uint32_t> block_max_;
  std::vector<std::uint64_t> block_buckets_;
  Indices first_use_order_;
  Indices first_use_indices_;
  Indices first_use_offsets_;
  std::vector<std::uint32_t> first_use_block_min_;
  std::vector<std::uint32_t> first_use_block_max_;
  std::vector<std::uint64_t> first_use_block_buckets_;
  std::shared_ptr<detail::FrameCache> frame_cache_;
  std::shared_ptr<CornerCache> corner_cache_;
};

}  // namespace nk

// Topology::build: the vertex -> corner adjacency (CSR) of a mesh, built once.
//
// Counting sort by vertex, in two passes over the corners. Both passes use the same
// vertex-range partition as the normal kernels (mesh_scan.hpp): a task fills only the lists of
// the vertices it owns, scanning corners in ascending order, so each list comes out sorted and
// the arrays are identical for any thread count. On a mesh in cache-hostile vertex order the
// lists are built over its first-use renumbering and moved back (vertex_order.hpp).
#include "normalkit/topology.hpp"

#include <algorithm>
#include <numeric>
#include <span>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "corner_cache.hpp"
#include "mesh_scan.hpp"
#include "normalkit/weld.hpp"
#include "one_fan_vertices.hpp"
#include "range_faces.hpp"
#include "vertex_order.hpp"

namespace nk {

namespace {

// The vertex -> corner lists (CSR) of a valid mesh: a counting pass, offsets, a fill pass. Both
// passes use the normal kernels' vertex-range partition, so each list comes out ascending and
// the arrays are the same for any thread count.
template <typename Array>
void build_lists(const MeshView& mesh, const detail::BlockBounds& bounds, Array& corner_offsets,
                 Array& vertex_corners) {
  const std::size_t vertices = mesh.vertex_count();
  corner_offsets.assign(vertices + 1, 0);
  std::uint32_t* offsets = corner_offsets.data();
  detail::for_vertex_ranges(vertices, mesh.face_count(), bounds, [&](std::uint32_t first, std::uint32_t end) {
    detail::for_corners_in_range(mesh, bounds, first, end, [&](std::uint32_t, std::uint32_t v) { ++offsets[v + 1]; });
  });
  std::partial_sum(corner_offsets.begin(), corner_offsets.end(), corner_offsets.begin());
  vertex_corners.resize(mesh.indices.size());
  std::uint32_t* corners = vertex_corners.data();
  detail::for_vertex_ranges(vertices, mesh.face_count(), bounds, [&](std::uint32_t first, std::uint32_t end) {
    // Each task advances its own vertices' cursors: copy of the offsets for its range.
    std::vector<std::uint32_t> cursor(offsets + first, offsets + end);
    detail::for_corners_in_range(mesh, bounds, first, end,
                                 [&](std::uint32_t c, std::uint32_t v) { corners[cursor[v - first]++] = c; });
  });
}

// corner -> face for polygon meshes (triangle meshes need none: the face of corner c is c / 3).
template <typename Array>
void fill_corner_faces(const MeshView& mesh, Array& corner_faces) {
  if (mesh.face_offsets.empty()) return;
  corner_faces.resize(mesh.indices.size());
  for (std::size_t f = 0; f < mesh.face_count(); ++f)
    std::fill(corner_faces.begin() + mesh.face_begin(f), corner_faces.begin() + mesh.face_end(f), std::uint32_t(f));
}

}  // namespace

Topology Topology::build(const MeshView& input, const TopologyOptions& options) {
  return build_from(input, options, false);
}

Topology Topology::build_borrowing(const MeshView& input, const TopologyOptions& options) {
  return build_from(input, options, !options.weld);
}

Topology Topology::build_from(const MeshView& input, const TopologyOptions& options, bool borrow) {
  const float scale = detail::check_positions(input.positions);
  detail::check_faces(input);
  detail::BlockBounds bounds = detail::check_indices(input);
  detail::check_corner_count(input);

  Topology topology;
  topology.corner_cache_ = std::make_shared<CornerCache>();
  topology.frame_cache_ = std::make_shared<detail::FrameCache>();
  topology.set_scale_hint(scale);
  topology.vertex_count_ = input.vertex_count();
  topology.face_offsets_.assign(input.face_offsets.begin(), input.face_offsets.end());
  if (borrow)
    topology.borrowed_indices_ = input.indices;
  else
    topology.indices_.assign(input.indices.begin(), input.indices.end());
  if (options.weld) {
    const Weld weld = weld_vertices(input.positions);
    topology.canonical_.resize(input.vertex_count());
    for (std::size_t v = 0; v < topology.canonical_.size(); ++v)
      topology.canonical_[v] = weld.representatives[weld.remap[v]];
    for (std::uint32_t& index : topology.indices_) index = topology.canonical_[index];
    topology.welded_vertices_ = weld.merged();
  }
  const MeshView mesh = topology.view(input.positions);
  if (options.weld) bounds = detail::check_indices(mesh);  // the welded indices have their own bounds

  const std::size_t vertices = topology.vertex_count_;
  if (!detail::visits_vertices_poorly(mesh)) {
    build_lists(mesh, bounds, topology.corner_offsets_, topology.vertex_corners_);
  } else {
    // Cache-hostile order: renumber in first-use order (kept for the normal kernels), build the
    // lists there, where the counting and filling scatters hit the caches, then move each list
    // to its vertex's input number (one random access per vertex instead of per corner). The
    // lists hold corners, which renumbering does not change, so they are the same lists.
    topology.first_use_order_.resize(vertices);
    topology.first_use_indices_.resize(mesh.indices.size());
    detail::first_use_order(mesh.indices, vertices, topology.first_use_order_, topology.first_use_indices_);
    const MeshView renumbered{mesh.positions, topology.first_use_indices_, mesh.face_offsets};
    detail::BlockBounds renumbered_bounds = detail::check_indices(renumbered);
    Indices offsets, lists;
    build_lists(renumbered, renumbered_bounds, offsets, lists);
    const std::span<const std::uint32_t> order = topology.first_use_order_;
    topology.corner_offsets_.assign(vertices + 1, 0);
    for (std::size_t n = 0; n < vertices; ++n) topology.corner_offsets_[order[n] + 1] = offsets[n + 1] - offsets[n];
    std::partial_sum(topology.corner_offsets_.begin(), topology.corner_offsets_.end(),
                     topology.corner_offsets_.begin());
    topology.vertex_corners_.resize(mesh.indices.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertices, 1 << 14),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t n = range.begin(); n < range.end(); ++n)
                          std::copy(lists.begin() + offsets[n], lists.begin() + offsets[n + 1],
                                    topology.vertex_corners_.begin() + topology.corner_offsets_[order[n]]);
                      });
    topology.first_use_offsets_ = std::move(offsets);
    topology.first_use_block_min_ = std::move(renumbered_bounds.min_vertex);
    topology.first_use_block_max_ = std::move(renumbered_bounds.max_vertex);
    topology.first_use_block_buckets_ = std::move(renumbered_bounds.buckets);
  }

  fill_corner_faces(mesh, topology.corner_faces_);
  topology.block_min_ = std::move(bounds.min_vertex);
  topology.block_max_ = std::move(bounds.max_vertex);
  topology.block_buckets_ = std::move(bounds.buckets);
  return topology;
}

const detail::RangeFaces* Topology::range_faces() const {
  if (!frame_cache_ || !face_offsets_.empty()) return nullptr;  // default-constructed, or polygons
  // Isolated, as fan_shapes below: a thread waiting inside the parallel listing must not take
  // up another task of its caller's that could call this again and block on its own once_flag.
  std::call_once(frame_cache_->once, [&] {
    tbb::this_task_arena::isolate([&] {
      const bool renumbered = !first_use_order_.empty();
      const MeshView summed{{}, renumbered ? std::span<const std::uint32_t>(first_use_indices_) : indices(), {}};
      const detail::BlockBounds bounds =
          renumbered ? detail::first_use_block_bounds(*this) : detail::block_bounds(*this);
      // Capped at one span (12 bytes) per three faces, a third of what the index copy takes.
      frame_cache_->listed = detail::list_range_faces(
          summed, bounds, detail::vertex_partition(vertex_count_, face_count(), bounds), face_count() / 3);
    });
  });
  return frame_cache_->listed.ranges() > 0 ? &frame_cache_->listed : nullptr;
}

float Topology::scale_hint() const { return frame_cache_ ? frame_cache_->scale.load(std::memory_order_relaxed) : 0; }

void Topology::set_scale_hint(float scale) const {
  if (frame_cache_) frame_cache_->scale.store(scale, std::memory_order_relaxed);
}

std::span<const std::uint32_t> Topology::unused_vertices() const {
  if (!frame_cache_) return {};
  std::call_once(frame_cache_->unused_once, [&] {
    for (std::uint32_t v = 0; v < vertex_count_; ++v)
      if (corner_offsets_[v] == corner_offsets_[v + 1]) frame_cache_->unused.push_back(v);
  });
  return frame_cache_->unused;
}

std::span<const std::uint8_t> Topology::fan_shapes() const {
  if (!corner_cache_) return {};  // a default-constructed (empty) Topology
  std::call_once(corner_cache_->shapes_once,
                 [&] { tbb::this_task_arena::isolate([&] { corner_cache_->shapes = detail::fan_shapes(*this); }); });
  return corner_cache_->shapes;
}

}  // namespace nk

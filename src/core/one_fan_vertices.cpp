// The corner-normal shortcut for vertices that are one smooth fan (one_fan_vertices.hpp).
#include "one_fan_vertices.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <mutex>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "corner_cache.hpp"
#include "corner_terms.hpp"
#include "face_corners.hpp"
#include "lanes.hpp"
#include "mesh_scan.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/threads.hpp"
#include "vertex_sums.hpp"

namespace nk::detail {
namespace {

// Vertices with more corners are grouped (the checks below are quadratic in the corner count).
constexpr std::size_t max_one_fan_corners = 16;
constexpr double cone_margin_radians = 1e-3;
constexpr double max_cone_radians = 80 * std::numbers::pi / 180;
constexpr double min_crease_radians = 1 * std::numbers::pi / 180;

// The neighbours of a corner of the Topology, in its face.
CornerNeighbours neighbours_of(const Topology& topology, std::uint32_t corner) {
  const std::span<const std::uint32_t> indices = topology.indices();
  const std::span<const std::uint32_t> offsets = topology.face_offsets();
  std::size_t begin, size;
  if (offsets.empty()) {
    begin = std::size_t(corner / 3) * 3, size = 3;
  } else {
    const std::uint32_t f = topology.face_of_corner(corner);
    begin = offsets[f], size = offsets[f + 1] - offsets[f];
  }
  return corner_neighbours(indices.data() + begin, size, corner - begin);
}

// Bit j set, for j < k <= 16, where values[j] == x. values must be readable up to index 16 (the
// entries from k on are ignored): smooth_fans.hpp's vector compare over all 16, masked to k.
std::uint32_t matches(const std::uint32_t* values, std::size_t k, std::uint32_t x) {
  static_assert(max_one_fan_corners % 8 == 0, "match_mask compares whole groups of 8");
  return match_mask(values, max_one_fan_corners, x) & ((std::uint32_t(1) << k) - 1);
}

// One vertex's shape (fan_shapes) from the next and previous vertices of its k corners (in any
// order; both arrays readable up to index 16). Let successor(i) be the slot whose previous
// vertex is slot i's next one: the face across i's edge (v, next), wound the other way. The
// vertex is one manifold fan exactly when no edge has two such slots (at most one match each)
// and a walk along successors from the one slot nobody points to (open fan), or from slot 0
// when every slot is pointed to (closed fan), passes every slot once. Then successor is
// one-to-one, so the next vertices are distinct, and so are the previous ones (two equal ones
// would give some slot two matches, or be two starts): every edge at v has one face, or two
// wound oppositely.
std::uint8_t shape_from(std::uint32_t v, const std::uint32_t* next, const std::uint32_t* previous, std::size_t k) {
  if (k == 0) return shape_unused;
  if (k > max_one_fan_corners) return shape_needs_grouping;
  bool odd = false;
  for (std::size_t i = 0; i < k; ++i) odd |= next[i] == v || previous[i] == v || next[i] == previous[i];
  if (odd) return shape_needs_grouping;
  std::uint32_t successor[max_one_fan_corners];
  std::uint32_t pointed_to = 0;
  bool ambiguous = false;
  for (std::size_t i = 0; i < k; ++i) {
    const std::uint32_t arriving = matches(previous, k, next[i]);
    ambiguous |= std::popcount(arriving) > 1;
    successor[i] = arriving;
    pointed_to |= arriving;
  }
  const std::uint32_t all = (std::uint32_t(1) << k) - 1;
  const std::uint32_t starts = all & ~pointed_to;
  if (ambiguous || std::popcount(starts) > 1) return shape_needs_grouping;
  const std::uint32_t start_bit = starts != 0 ? starts : 1;
  std::uint32_t visited = start_bit, at = start_bit;
  std::uint32_t last = std::uint32_t(std::countr_zero(at));
  for (std::size_t step = 1; step < k; ++step) {
    at = successor[last];
    if (at == 0 || (visited & at) != 0) return shape_needs_grouping;
    visited |= at;
    last = std::uint32_t(std::countr_zero(at));
  }
  if (starts == 0) return successor[last] == start_bit ? shape_one_fan : shape_needs_grouping;
  if (successor[last] != 0) return shape_needs_grouping;
  // Open: the path's two outer edges are the boundary edges.
  const std::uint32_t first = std::uint32_t(std::countr_zero(start_bit));
  return std::uint8_t(shape_one_fan + unsigned(v < previous[first]) + unsigned(v < next[last]));
}

// The shape of v from its corners in the Topology: one random read of the index buffer per
// corner (polygon meshes and meshes in cache-hostile order; fan_shapes stages triangle meshes).
std::uint8_t shape_of(const Topology& topology, std::uint32_t v) {
  const std::span<const std::uint32_t> corners = topology.corners_of(v);
  if (corners.size() > max_one_fan_corners) return shape_needs_grouping;
  std::uint32_t next[max_one_fan_corners] = {}, previous[max_one_fan_corners] = {};
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const CornerNeighbours n = neighbours_of(topology, corners[i]);
    next[i] = n.next, previous[i] = n.previous;
  }
  return shape_from(v, next, previous, corners.size());
}

// Corners per staged vertex range: 32 MB of neighbours at most, whatever the thread count.
// Staging arrays are uninitialised and never smaller than huge_pages.hpp's threshold, so they
// are always on huge pages: faulting in 4 KiB pages (about 11 us each on the VMs measured) cost
// more than the staging saves, and glibc returns freed blocks of a few MB to the system, so
// each call would fault them in again.
struct StagedList {
  LargeBuffer<std::uint32_t> data;
  std::size_t capacity = 0;
  void reserve(std::size_t n) {
    n = std::max(n, large_allocation_bytes / sizeof(std::uint32_t));
    if (n > capacity) data = make_large_buffer<std::uint32_t>(n), capacity = n;
  }
};
constexpr std::size_t max_staged_corners = std::size_t(1) << 22;

// The shapes of the vertices in [first, end) of a triangle mesh. Reading each vertex's corners
// through the adjacency is a random read of the index buffer per corner; instead the faces that
// touch the range are scanned in order (the block bounds skip the others) and each corner's
// neighbours are written to its place in the range's corner lists, which are then read in order.
void stage_range_shapes(const Topology& topology, const BlockBounds& bounds, std::uint32_t first, std::uint32_t end,
                        StagedList& next, StagedList& previous, StagedList& cursor, std::uint8_t* shapes) {
  const std::uint32_t* offsets = topology.corner_offsets().data();
  const std::uint32_t base = offsets[first];
  const std::size_t count = offsets[end] - base;
  next.reserve(count + max_one_fan_corners), previous.reserve(count + max_one_fan_corners);  // + readable padding
  std::fill_n(next.data.get() + count, max_one_fan_corners, 0u);
  std::fill_n(previous.data.get() + count, max_one_fan_corners, 0u);
  cursor.reserve(end - first);
  std::copy(offsets + first, offsets + end, cursor.data.get());
  const std::uint32_t* indices = topology.indices().data();
  const MeshView mesh{{}, topology.indices(), {}};
  for_corners_in_range(mesh, bounds, first, end, [&](std::uint32_t c, std::uint32_t v) {
    const std::uint32_t k = c % 3;
    const CornerNeighbours n = corner_neighbours(indices + (c - k), 3, k);
    const std::uint32_t at = cursor.data[v - first]++ - base;
    next.data[at] = n.next, previous.data[at] = n.previous;
  });
  for (std::uint32_t v = first; v < end; ++v) {
    const std::uint32_t at = offsets[v] - base;
    shapes[v] = shape_from(v, next.data.get() + at, previous.data.get() + at, offsets[v + 1] - offsets[v]);
  }
}

double crease_radians(const SharpRules& rules) {
  return std::atan2(double(rules.crease_sin), double(rules.crease_cos));
}

}  // namespace

float one_fan_cone_cos(const SharpRules& rules) {
  const double cone =
      rules.crease ? std::min(crease_radians(rules) / 2 - cone_margin_radians, max_cone_radians) : max_cone_radians;
  return float(std::cos(cone));
}

namespace {

void mark(std::uint8_t& flag) {
  std::atomic_ref<std::uint8_t> f(flag);
  if (f.load(std::memory_order_relaxed) == 0) f.store(1, std::memory_order_relaxed);
}

// Face f's normal direction N (any length) and whether the face has nonzero area, decided by
// the same expression as in the grouping (fan_terms.hpp's evaluators: a triangle's
// |e1 x e2| > 0, a polygon's |Newell| > 0), so the same faces count as degenerate.
bool face_direction(const MeshView& mesh, std::size_t begin, std::size_t size, float scale, Vec3& direction) {
  const std::uint32_t* c = mesh.indices.data() + begin;
  if (size == 3) {
    const Vec3 p0 = mesh.positions[c[0]];
    direction = cross((mesh.positions[c[1]] - p0) * scale, (mesh.positions[c[2]] - p0) * scale);
  } else {
    direction = newell_vector(
        size, [&](std::size_t k) { return mesh.positions[c[k]]; }, scale);
  }
  return dot(direction, direction) > 0;  // sqrt(x) > 0 exactly when x > 0
}

// n . u >= cos(c) for n = N / |N|, asked without the square root: N . u >= 0 and
// (N . u)^2 >= cos(c)^2 |N|^2 (the margin of the cone covers the rounding of either form).
bool within_cone(const Vec3& direction, float squared_length, const Vec3& axis, float cone_cos2) {
  const float d = dot(direction, axis);
  return d > 0 && d * d >= cone_cos2 * squared_length;
}

// The pass over the faces: every corner gets its vertex's normal (and first corner), and every
// vertex with a face outside its cone, degenerate or flat is marked for grouping. Plain
// pointers, copied out of the spans, so that the compiler need not reload them after each
// store through another.
struct FacePass {
  MeshView mesh;
  float scale, cone_cos2;
  const std::uint8_t* flat;  // null: no flat faces
  const Vec3* axis;
  const std::uint32_t* corner_offsets;
  const std::uint32_t* vertex_corners;
  Vec3* normals;                 // null: not wanted
  std::uint32_t* fan_of_corner;  // null: not wanted
  std::uint8_t* grouped;

  template <bool Triangles>
  void run(std::size_t first, std::size_t end) const {
    // A copy on the stack, whose address does not escape: stores through `normals` cannot alias
    // it, so its pointers stay in registers instead of being reloaded after every store.
    const FacePass p = *this;
    std::size_t f = first;
    if (Triangles && p.normals && !p.fan_of_corner) {
      const auto last = std::uint32_t(p.mesh.positions.size() - 1);
      for (; f + 4 <= end; f += 4) {
        const std::uint32_t* v = p.mesh.indices.data() + 3 * f;
        bool uses_last = false;
        for (std::size_t c = 0; c < 12; ++c) uses_last |= v[c] == last;
        if (uses_last)
          for (std::size_t g = f; g < f + 4; ++g) p.run_one<true>(g);
        else
          p.run_four(f);
      }
    }
    for (; f < end; ++f) p.run_one<Triangles>(f);
  }

  template <bool Triangles>
  void run_one(std::size_t f) const {
    const std::uint32_t* const indices = mesh.indices.data();
    const std::size_t begin = Triangles ? 3 * f : mesh.face_begin(f);
    const std::size_t size = Triangles ? 3 : mesh.face_size(f);
    Vec3 direction;
    const bool usable = face_direction(mesh, begin, size, scale, direction) && (!flat || flat[f] == 0);
    const float squared_length = dot(direction, direction);
    for (std::size_t c = begin; c < begin + size; ++c) {
      const std::uint32_t v = indices[c];
      const Vec3 u = axis[v];
      if (normals) normals[c] = u;
      if (fan_of_corner) fan_of_corner[c] = vertex_corners[corner_offsets[v]];
      if (!usable || !within_cone(direction, squared_length, u, cone_cos2)) mark(grouped[v]);
    }
  }

  // run_one for the triangles [f, f + 4) when only their normals are wanted and none uses the
  // last vertex: lane j for face f + j, the same expressions as face_direction and within_cone
  // lane by lane (so the same decisions), the positions and vertex normals read by one 16-byte
  // load each (axis has a padding entry) and transposed, the twelve corners written by nine
  // 16-byte stores. Face by face it was bound by its 9 scalar stores per face, as the pass of
  // closed_fans.cpp had been (docs/sharp-features.md, How it is computed).
  void run_four(std::size_t f) const {
    using Mask = std::int32_t __attribute__((vector_size(16)));
    const std::uint32_t* const v = mesh.indices.data() + 3 * f;
    Lanes p[3][4], u[12];
    for (std::size_t j = 0; j < 4; ++j)
      for (std::size_t k = 0; k < 3; ++k) {
        p[k][j] = load_lanes(mesh.positions.data(), v[3 * j + k]);
        u[3 * j + k] = load_lanes(axis, v[3 * j + k]);
      }
    store_packed_twelve(u, &normals[3 * f].x);
    const Transposed p0 = transpose(p[0]), p1 = transpose(p[1]), p2 = transpose(p[2]);
    const Lanes ax = (p1.x - p0.x) * scale, ay = (p1.y - p0.y) * scale, az = (p1.z - p0.z) * scale;
    const Lanes bx = (p2.x - p0.x) * scale, by = (p2.y - p0.y) * scale, bz = (p2.z - p0.z) * scale;
    const Lanes nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
    const Lanes squared = nx * nx + ny * ny + nz * nz;
    Mask usable = squared > Lanes{};
    if (flat) usable &= Mask{flat[f], flat[f + 1], flat[f + 2], flat[f + 3]} == Mask{};
    for (std::size_t k = 0; k < 3; ++k) {
      const Lanes corner_u[4] = {u[k], u[3 + k], u[6 + k], u[9 + k]};
      const Transposed t = transpose(corner_u);
      const Lanes d = nx * t.x + ny * t.y + nz * t.z;
      const Mask ok = usable & (d > Lanes{}) & (d * d >= cone_cos2 * squared);
      for (std::size_t j = 0; j < 4; ++j)
        if (ok[j] == 0) mark(grouped[v[3 * j + k]]);
    }
  }
};

// Marks the vertices whose faces do not all share one nonzero smoothing group.
void mark_group_changes(const Topology& topology, std::span<const std::uint32_t> groups, std::uint8_t* grouped) {
  const std::uint32_t first = groups.empty() ? 0 : groups[0];
  if (first != 0 && std::all_of(groups.begin(), groups.end(), [&](std::uint32_t g) { return g == first; })) return;
  for_chunks(topology.vertex_count(), topology.face_count(), 4096, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      const std::span<const std::uint32_t> corners = topology.corners_of(std::uint32_t(v));
      if (corners.empty()) continue;
      const std::uint32_t g = groups[topology.face_of_corner(corners[0])];
      bool same = g != 0;
      for (std::uint32_t c : corners) same &= groups[topology.face_of_corner(c)] == g;
      if (!same) grouped[v] = 1;
    }
  });
}

}  // namespace

std::vector<std::uint8_t> fan_shapes(const Topology& topology, std::size_t min_staged_corners) {
  const std::size_t vertices = topology.vertex_count(), faces = topology.face_count();
  std::vector<std::uint8_t> shapes(vertices);
  if (!topology.face_offsets().empty() || !topology.first_use_order().empty() ||
      topology.corner_count() < min_staged_corners) {
    for_chunks(vertices, faces, 4096, [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) shapes[v] = shape_of(topology, std::uint32_t(v));
    });
    return shapes;
  }
  const BlockBounds bounds = block_bounds(topology);
  const std::size_t threads = thread_count();
  const std::size_t ranges = std::max(vertex_range_count(vertices, bounds, threads),
                                      (topology.corner_count() + max_staged_corners - 1) / max_staged_corners);
  struct Staging {
    StagedList next, previous, cursor;  // reused by a thread from range to range
  };
  tbb::enumerable_thread_specific<Staging> staging;
  tbb::parallel_for(
      std::size_t(0), ranges,
      [&](std::size_t r) {
        Staging& s = staging.local();
        stage_range_shapes(topology, bounds, std::uint32_t(vertices * r / ranges),
                           std::uint32_t(vertices * (r + 1) / ranges), s.next, s.previous, s.cursor, shapes.data());
      },
      tbb::simple_partitioner());
  return shapes;
}

bool one_fan_shortcut_applies(const SharpRules& rules) {
  return !rules.crease || crease_radians(rules) >= min_crease_radians;
}

OneFanResult one_fan_shortcut(const Topology& topology, std::span<const Vec3> positions, float& scale,
                              Weighting weighting, const SharpRules& rules, std::span<Vec3> normals,
                              std::span<std::uint32_t> fan_of_corner) {
  const std::size_t vertices = topology.vertex_count(), faces = topology.face_count();
  if (vertices == 0) {
    scale = check_positions(positions);
    return {};
  }
  const std::span<const std::uint8_t> shapes = topology.fan_shapes();
  // The scratch: the Topology's when no other call holds it.
  CornerCache* cache = topology.corner_cache();
  std::unique_lock<std::mutex> lease;
  if (cache) lease = std::unique_lock<std::mutex>(cache->scratch_mutex, std::try_to_lock);
  LargeBuffer<Vec3> own_axis;
  LargeBuffer<std::uint8_t> own_grouped;
  LargeBuffer<Vec3>& axis_buffer = lease.owns_lock() ? cache->axis : own_axis;
  LargeBuffer<std::uint8_t>& grouped_buffer = lease.owns_lock() ? cache->grouped : own_grouped;
  if (!axis_buffer) {  // one padding entry, for run_four's 16-byte loads
    axis_buffer = make_large_buffer<Vec3>(vertices + 1);
    axis_buffer[vertices] = Vec3{};
  }
  if (!grouped_buffer) grouped_buffer = make_large_buffer<std::uint8_t>(vertices);
  Vec3* const axis = axis_buffer.get();
  std::uint8_t* const grouped = grouped_buffer.get();

  // 1 where the grouping must decide.
  for (std::size_t v = 0; v < vertices; ++v) grouped[v] = shapes[v] == shape_needs_grouping;
  for (std::uint64_t key : rules.listed) grouped[key >> 32] = 1, grouped[key & 0xffffffffu] = 1;
  if (!rules.smoothing_groups.empty()) mark_group_changes(topology, rules.smoothing_groups, grouped);

  // The axis of each vertex's cone is its vertex normal, which is also what its corners get.
  per_frame_normals(topology, positions, std::span<Vec3>(axis, vertices), {.weighting = weighting}, &scale);

  const FacePass pass{topology.view(positions),
                      scale,
                      one_fan_cone_cos(rules) * one_fan_cone_cos(rules),
                      rules.flat_faces.empty() ? nullptr : rules.flat_faces.data(),
                      axis,
                      topology.corner_offsets().data(),
                      topology.vertex_corners().data(),
                      normals.empty() ? nullptr : normals.data(),
                      fan_of_corner.empty() ? nullptr : fan_of_corner.data(),
                      grouped};
  for_chunks(faces, faces, 8192, [&](std::size_t first, std::size_t end) {
    if (topology.face_offsets().empty())
      pass.run<true>(first, end);
    else
      pass.run<false>(first, end);
  });

  OneFanResult result;
  for (std::size_t v = 0; v < vertices; ++v) {
    if (shapes[v] == shape_unused) continue;
    if (grouped[v] != 0) {
      result.grouped.push_back(std::uint32_t(v));
    } else {
      ++result.fans;
      result.boundary_edges += shapes[v] - shape_one_fan;
    }
  }
  return result;
}

}  // namespace nk::detail

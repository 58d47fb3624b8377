// Internal to src/core: visiting every vertex with its corners and their terms, for the fan
// kernels (corner_normals.cpp, weighted_normal.cpp).
//
// Each corner of a vertex needs the term of its face (corner_terms.hpp). A face has corners at
// three or more vertices, so evaluating it once per corner triples the work, and evaluating
// every face first into mesh-sized arrays costs 28 bytes per triangle written, read back and
// page-faulted in on every call. Instead each thread keeps a small direct-mapped cache of the
// faces it evaluated last. Meshes keep index locality (vertices numbered by first use, as mesh
// optimisers leave them), so a face's other corners come up soon after its first: measured on
// icosphere(9), a 4096-entry cache evaluates each face 1.05 times on average; on a randomly
// renumbered copy it falls back to 3 (once per corner). The cache holds the same function of
// the same inputs whichever thread fills it, so it changes no result, only the speed.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_reduce.h>

#include "corner_terms.hpp"
#include "face_corners.hpp"
#include "mesh_scan.hpp"
#include "normalkit/topology.hpp"
#include "smooth_fans.hpp"

namespace nk::detail {

// The terms of a triangle mesh, with the weighting fixed at compile time.
template <Weighting W>
struct TriangleEvaluator {
  const MeshView& mesh;
  float scale;

  std::size_t face_begin(std::size_t f) const { return 3 * f; }
  std::size_t face_size(std::size_t) const { return 3; }
  // Writes the face's direction, its length and one weight per corner; false for zero area.
  bool operator()(std::size_t f, Vec3& direction, float& length, float* weights) const {
    const std::uint32_t* c = mesh.indices.data() + 3 * f;
    FaceTerms<3> t;
    if (!triangle_terms<W>(mesh.positions[c[0]], mesh.positions[c[1]], mesh.positions[c[2]], scale, t)) return false;
    direction = t.direction, length = t.direction_length;
    weights[0] = t.weight[0], weights[1] = t.weight[1], weights[2] = t.weight[2];
    return true;
  }
};

// Polygon meshes: triangles by triangle_terms, larger faces by polygon_terms, as vertex_normals does.
struct PolygonEvaluator {
  const MeshView& mesh;
  Weighting weighting;
  float scale;

  std::size_t face_begin(std::size_t f) const { return mesh.face_begin(f); }
  std::size_t face_size(std::size_t f) const { return mesh.face_size(f); }
  bool operator()(std::size_t f, Vec3& direction, float& length, float* weights) const {
    const std::uint32_t* corner = mesh.indices.data() + mesh.face_begin(f);
    const std::size_t size = mesh.face_size(f);
    auto position = [&](std::size_t k) { return mesh.positions[corner[k]]; };
    return face_terms(weighting, size, position, scale, direction, length, weights);
  }
};

// Recently evaluated faces, direct-mapped by face index: a face's corners sit at neighbouring
// vertices, so its second and third visits usually find it here. Entries are pure functions of
// the face, so a stale or evicted entry costs time, never a different result.
struct FaceCache {
  static constexpr std::size_t capacity = 4096;  // a power of two; 144 KiB
  static constexpr std::size_t max_corners = 4;  // larger polygons are evaluated at each visit
  static constexpr std::uint32_t empty = 0xffffffffu;
  struct Entry {
    std::uint32_t face = empty;
    float length = 0;  // 0: zero area
    Vec3 direction;
    Vec3 unit;  // direction / length: computed once per face, not at each of its corners
    float weight[max_corners] = {};
  };
  std::vector<Entry> entries = std::vector<Entry>(capacity);
  std::vector<float> spare_weights;  // for faces too large for an entry
};

// The unit normal of a term's direction. Unit directions have length exactly 1: no division,
// and the same value.
inline Vec3 unit_direction(const Vec3& direction, float length) {
  return length == 1.0f ? direction : direction * (1.0f / length);
}

// Evaluates face f into a cache entry. Kept out of line on purpose: inside gather_slots the
// compiler stops inlining the angle function (three calls per face); alone it inlines it.
template <typename Evaluator>
[[gnu::noinline]] void fill_entry(const Evaluator& evaluate, std::uint32_t f, FaceCache::Entry& entry) {
  entry.face = f;
  if (!evaluate(f, entry.direction, entry.length, entry.weight)) entry.length = 0;
  entry.unit = unit_direction(entry.direction, entry.length);  // once per face, not per corner
}

// Fills scratch.slots with the corners of vertex v in ascending corner order, their
// neighbours and terms. Counts a zero-area face once, at its first corner.
template <typename Evaluator>
void gather_slots(const Topology& topology, const Evaluator& evaluate, std::uint32_t v, bool want_units,
                  FaceCache& cache, FanScratch& scratch, FanCounts& counts) {
  const std::span<const std::uint32_t> indices = topology.indices();
  const std::span<const std::uint32_t> corners = topology.corners_of(v);
  scratch.resize(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    FanSlot& slot = scratch.slots[i];
    slot.corner = corners[i];
    slot.face = topology.face_of_corner(slot.corner);
    const std::size_t begin = evaluate.face_begin(slot.face), size = evaluate.face_size(slot.face);
    const std::size_t k = slot.corner - begin;
    const CornerNeighbours around = corner_neighbours(indices.data() + begin, size, k);
    scratch.next[i] = around.next, scratch.previous[i] = around.previous;
    if (size <= FaceCache::max_corners) {
      FaceCache::Entry& entry = cache.entries[slot.face & (FaceCache::capacity - 1)];
      if (entry.face != slot.face) fill_entry(evaluate, slot.face, entry);
      slot.direction = entry.direction, slot.length = entry.length, slot.weight = entry.weight[k];
      slot.unit = entry.unit;
    } else {
      cache.spare_weights.resize(size);
      if (!evaluate(slot.face, slot.direction, slot.length, cache.spare_weights.data())) slot.length = 0;
      slot.weight = cache.spare_weights[k];
      if (want_units && slot.length > 0) slot.unit = unit_direction(slot.direction, slot.length);
    }
    slot.usable = slot.length > 0;
    if (!slot.usable) {
      slot.direction = Vec3{}, slot.weight = 0;
      counts.degenerate_faces += k == 0;
    }
  }
}

// Runs per_vertex(v, scratch, counts) for every vertex in `only` (ascending), or for every
// vertex when `all` is true, skipping vertices without corners, with scratch.slots filled, in
// parallel for large meshes (one size rule: mesh_scan.hpp). Vertices are independent, so the
// partition changes nothing. Scratch is FanScratch or derived from it; each thread keeps one,
// with its face cache, for the whole call.
template <typename Scratch, typename Evaluator, typename PerVertex>
FanCounts for_vertices(const Topology& topology, const Evaluator& evaluate, bool want_units, bool all,
                       std::span<const std::uint32_t> only, const PerVertex& per_vertex) {
  struct Local {
    Scratch scratch;
    FaceCache cache;
  };
  const std::span<const std::uint32_t> offsets = topology.corner_offsets();
  auto run = [&](std::size_t first, std::size_t end, Local& local, FanCounts counts) {
    for (std::size_t i = first; i < end; ++i) {
      const std::uint32_t v = all ? std::uint32_t(i) : only[i];
      if (offsets[v] == offsets[v + 1]) continue;
      gather_slots(topology, evaluate, v, want_units, local.cache, local.scratch, counts);
      per_vertex(v, local.scratch, counts);
    }
    return counts;
  };
  const std::size_t count = all ? topology.vertex_count() : only.size();
  if (topology.face_count() < parallel_face_threshold || count < 4096) {
    Local local;
    return run(0, count, local, FanCounts{});
  }
  tbb::enumerable_thread_specific<Local> locals;
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, count, 4096), FanCounts{},
      [&](const tbb::blocked_range<std::size_t>& range, FanCounts counts) {
        return run(range.begin(), range.end(), locals.local(), counts);
      },
      [](FanCounts a, const FanCounts& b) { return a += b; });
}

template <typename Scratch, typename Evaluator, typename PerVertex>
FanCounts for_each_vertex(const Topology& topology, const Evaluator& evaluate, bool want_units,
                          const PerVertex& per_vertex) {
  return for_vertices<Scratch>(topology, evaluate, want_units, true, {}, per_vertex);
}

// Calls body(evaluator) with the evaluator for this mesh and weighting.
template <typename Body>
decltype(auto) with_evaluator(const MeshView& mesh, Weighting weighting, float scale, const Body& body) {
  if (!mesh.triangles_only()) return body(PolygonEvaluator{mesh, weighting, scale});
  return dispatch(weighting, [&]<Weighting W>() { return body(TriangleEvaluator<W>{mesh, scale}); });
}

}  // namespace nk::detail

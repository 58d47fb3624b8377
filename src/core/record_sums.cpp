// Weighted vertex sums of a triangle mesh in 16-byte records (docs/normals.md, Sums in 16-byte
// records).
//
// The scatter is bound by the core's loads and stores, not by memory (docs/benchmarks.md): with
// 12-byte sums each corner costs three scalar load-add-stores, plus an integer increment for the
// term counts of the cancellation test. Here each vertex's sum is one aligned record
// (x, y, z, number of terms) that a corner updates with one 16-byte load, add and store, the
// term count riding in the fourth lane as a float (exact to 2^24, above the bound's 2^20 limit).
// The records are scratch for one vertex range, owned by the task that sums the range, which
// then finishes it: bound, normalise, store. Each lane adds the same floats in the same face
// order as the 12-byte scatter, so sums and normals are bitwise the same
// (tests/core/bounded_cancellation_test.cpp).
#include "record_sums.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <vector>

#include <tbb/parallel_for.h>
#if defined(__SSE__)
#include <immintrin.h>
#endif

#include "lanes.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/threads.hpp"
#include "normalkit/topology.hpp"
#include "range_faces.hpp"
#include "touching_faces.hpp"
#include "triangle_batch.hpp"

namespace nk::detail {
namespace {

// Where one vertex range's sums go: records[v - first] for the vertices v in [first, end).
struct RangeTarget {
  Lanes* records;
  std::uint32_t first, end;
  bool owns(std::uint32_t v) const { return v >= first && v < end; }
};

// How the corners of a face add into the range's records. Inside: every corner is the range's, so
// none is tested (the common case's loop has no test at all: 6-8% of the call). Tested: a corner
// adds when the range owns it. Sunk: every corner adds, without a branch, into its record when
// the range owns it and else into a sink (Sinks) -- for the area terms of the listed faces of
// shared blocks (range_faces.hpp), whose corners in the range follow no pattern a branch
// predictor learns. Measured on the 5.2M sphere, two threads: the lists with Sunk area corners
// made a reused Topology's call 5-8% faster; Sunk corners in rescanned blocks made the call from
// scratch 2-4% slower, and in the batched weightings' groups gained nothing, so those are Tested.
enum class Corners { Inside, Tested, Sunk, Deferred };

// The corners a face-range task leaves to their vertices' owners (Corners::Deferred, face ranges
// below): each one term, its lane 3 holding the vertex number's bits instead of the count 1, in
// face order.
using Deferred = std::vector<Lanes>;

inline Lanes deferred_term(Lanes term, std::uint32_t v) {
  float bits;
  std::memcpy(&bits, &v, sizeof bits);
  term[3] = bits;
  return term;
}

// The sinks of Corners::Sunk: eight sets of three taken in turn, so that their read-modify-writes
// form no long chain. Nothing reads them.
struct Sinks {
  Lanes slot[3 * 8];
  std::size_t turn = 0;
  Lanes* next() { return slot + 3 * (turn++ & 7); }
};

// ---- Area weighting: the face vector itself, computed in the lanes --------------------------

// Position v as lanes (x, y, z, *): one 16-byte load that also reads the next vertex's x, except
// for the last vertex, which has no next.
inline Lanes load_position(const Vec3* positions, std::uint32_t v, std::uint32_t last) {
  return v != last ? load_lanes(positions, v) : Lanes{positions[v].x, positions[v].y, positions[v].z, 0};
}

// cross(e1, e2) lane by lane, the operations of cross() in corner_terms.hpp (so the same
// floats); lane 3 is unspecified.
inline Lanes cross_lanes(Lanes e1, Lanes e2) {
  const Lanes a = __builtin_shufflevector(e1, e1, 1, 2, 0, 3), b = __builtin_shufflevector(e2, e2, 2, 0, 1, 3);
  const Lanes c = __builtin_shufflevector(e1, e1, 2, 0, 1, 3), d = __builtin_shufflevector(e2, e2, 1, 2, 0, 3);
  return a * b - c * d;
}

// Whether lane 0, 1 or 2 of squares (the squared components of a face vector) is positive: the
// degenerate test of triangle_terms, !(|N|^2 > 0), without the horizontal sum -- a sum of
// nonnegative floats is positive exactly when one of them is, in any order.
inline bool any_positive_xyz(Lanes squares) {
#if defined(__SSE__)
  return (_mm_movemask_ps(_mm_cmpgt_ps(squares, _mm_setzero_ps())) & 0b111) != 0;
#else
  return squares[0] > 0 || squares[1] > 0 || squares[2] > 0;
#endif
}

// The area terms of the faces walk(visit) visits (visit(v), v a face's three indices, for faces
// with a corner in the range, in face order) added into the range's records; squares_max keeps
// the largest squared component of any term, lane by lane; C: how corners add (Corners).
// Guarded: a face may use the last vertex, whose position cannot be read with 16 bytes.
template <bool Guarded, Corners C, typename Walk>
void add_area_terms(const MeshView& mesh, const Walk& walk, float scale, const RangeTarget& target, Lanes& squares_max,
                    std::size_t& degenerate, Deferred* deferred = nullptr) {
  const Vec3* positions = mesh.positions.data();
  const std::uint32_t last = std::uint32_t(mesh.vertex_count() - 1);
  auto position = [&](std::uint32_t v) {
    if constexpr (Guarded) return load_position(positions, v, last);
    return load_lanes(positions, v);
  };
  const Lanes one_term{0, 0, 0, 1};
  Lanes largest = squares_max;  // a local copy stays in registers: stores to records cannot alias it
  const RangeTarget t = target;
  Sinks sinks;
  walk([&](const std::uint32_t* v) {
    const Lanes p0 = position(v[0]);
    const Lanes normal = cross_lanes((position(v[1]) - p0) * scale, (position(v[2]) - p0) * scale);
    const Lanes squares = normal * normal;
    if (!any_positive_xyz(squares)) {
      if (C == Corners::Deferred || t.owns(v[0])) ++degenerate;  // counted once: by the owner of corner 0
      return;
    }
    largest = squares > largest ? squares : largest;
    const Lanes term = __builtin_shufflevector(normal, one_term, 0, 1, 2, 7);
    if constexpr (C == Corners::Sunk) {
      Lanes* const sink = sinks.next();
      for (int k = 0; k < 3; ++k) *(t.owns(v[k]) ? t.records + (v[k] - t.first) : sink + k) += term;
    } else if constexpr (C == Corners::Deferred) {
      for (int k = 0; k < 3; ++k) {
        if (t.owns(v[k]))
          t.records[v[k] - t.first] += term;
        else
          deferred->push_back(deferred_term(term, v[k]));
      }
    } else {
      for (int k = 0; k < 3; ++k)
        if (C == Corners::Inside || t.owns(v[k])) t.records[v[k] - t.first] += term;
    }
  });
  squares_max = largest;
}

// The faces of [face_begin, face_end) with a corner in the range (all of them when Inside), 16
// at a time through for_touching_faces.
template <bool Inside>
auto block_walk(const MeshView& mesh, std::size_t face_begin, std::size_t face_end, const RangeTarget& t) {
  return [&mesh, face_begin, face_end, t](const auto& visit) {
    for_touching_faces(mesh.indices.data(), face_begin, face_end, Inside, t.first, t.end, visit);
  };
}

// The listed faces (a Topology's RangeFaces), each of which has a corner in the range.
inline auto listed_walk(const MeshView& mesh, std::span<const std::uint32_t> faces) {
  return [&mesh, faces](const auto& visit) {
    for (const std::uint32_t f : faces) visit(mesh.indices.data() + 3 * std::size_t(f));
  };
}

// An upper bound of every area term's length |N| = sqrt(fl(Nx^2 + Ny^2 + Nz^2)) as
// triangle_terms computes it, from the lane-wise largest squares M: |N|^2 <= M0 + M1 + M2, and
// the factor 1.001 covers the roundings of both sums and of the square roots (each below 2^-22
// relative).
inline float longest_area_term(Lanes squares_max) {
  return 1.001f * std::sqrt(squares_max[0] + squares_max[1] + squares_max[2]);
}

// ---- Every other weighting: the terms of 64 faces at a time from TriangleBatch --------------

// The terms of `count` <= TriangleBatch::capacity faces whose indices are `corners` (3 per
// face), added as add_area_terms adds them (Inside as Corners::Inside, else Tested; guarded as
// its Guarded); largest keeps the longest term (direction length times weight, as the exact
// length sums add them).
template <Weighting W, bool Inside>
void add_batched_group(const Vec3* positions, const std::uint32_t* corners, std::size_t count, bool guarded,
                       float scale, const RangeTarget& t, TriangleBatch& batch, float& largest_term,
                       std::size_t& degenerate, Deferred* deferred = nullptr) {
  float largest = largest_term;  // a local copy stays in registers: stores to records cannot alias it
  if (guarded)
    batch.load(positions, corners, count);
  else
    batch.load_wide(positions, corners, count);
  batch.compute<W>(count, scale);
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint32_t* v = corners + 3 * i;
    const Lanes direction{batch.dx[i], batch.dy[i], batch.dz[i], 1};
    if (!(batch.length[i] > 0)) {  // direction and weights are meaningless
      if (deferred || t.owns(v[0])) ++degenerate;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const bool owned = Inside || t.owns(v[k]);
      if (!owned && !deferred) continue;
      const float w = batch.weight(i, k);
      const Lanes term = direction * Lanes{w, w, w, 1};
      if (owned)
        t.records[v[k] - t.first] += term;
      else
        deferred->push_back(deferred_term(term, v[k]));
      largest = std::max(largest, batch.length[i] * w);
    }
  }
  largest_term = largest;
}

// The faces of one block with a corner in the range, 64 at a time (groups without one skipped).
template <Weighting W, bool Inside>
void add_batched_block(const MeshView& mesh, std::size_t face_begin, std::size_t face_end, bool guarded, float scale,
                       const RangeTarget& target, TriangleBatch& batch, float& largest_term, std::size_t& degenerate) {
  const std::uint32_t* indices = mesh.indices.data();
  const RangeTarget t = target;
  for (std::size_t f0 = face_begin; f0 < face_end; f0 += TriangleBatch::capacity) {
    const std::size_t count = std::min(TriangleBatch::capacity, face_end - f0);
    if (!Inside && !group_touches(indices, f0, f0 + count, t.first, t.end)) continue;
    add_batched_group<W, Inside>(mesh.positions.data(), indices + 3 * f0, count, guarded, scale, t, batch, largest_term,
                                 degenerate);
  }
}

// The listed faces, 64 at a time, their indices gathered into one group.
template <Weighting W>
void add_batched_listed(const MeshView& mesh, std::span<const std::uint32_t> faces, bool guarded, float scale,
                        const RangeTarget& target, TriangleBatch& batch, float& largest_term, std::size_t& degenerate) {
  const std::uint32_t* indices = mesh.indices.data();
  const RangeTarget t = target;
  std::uint32_t corners[3 * TriangleBatch::capacity];
  for (std::size_t i0 = 0; i0 < faces.size(); i0 += TriangleBatch::capacity) {
    const std::size_t count = std::min(TriangleBatch::capacity, faces.size() - i0);
    for (std::size_t i = 0; i < count; ++i)
      std::memcpy(corners + 3 * i, indices + 3 * std::size_t(faces[i0 + i]), 3 * sizeof(std::uint32_t));
    add_batched_group<W, false>(mesh.positions.data(), corners, count, guarded, scale, t, batch, largest_term,
                                degenerate);
  }
}

// ---- One vertex range -----------------------------------------------------------------------

struct RangeResult {
  std::size_t degenerate = 0;
  BoundCounts bound;
};

// The bound of bound_step on four records at once, in the lanes: r[0..3] transposed to x, y, z
// and k, the factors computed lane-wise with the same operations (so the same floats: vector
// square root and division round as the scalar ones do, and k is an exact integer in its float),
// the four scaled sums transposed back and stored as four Vec3s (three 16-byte stores), the four
// open flags as one 4-byte store. Left to the auto-vectoriser, the same loop became 64-record
// AVX-512 blocks that spilled most of their registers and took a fifth of the call on one thread.
#if defined(__SSE2__)
inline BoundCounts finish_four(const Lanes* r, float limit, float* normal, std::uint8_t* open) {
  using Mask = std::int32_t __attribute__((vector_size(16)));
  const auto [x, y, z, k] = transpose(r);
  const Lanes sum_length = _mm_sqrt_ps(x * x + y * y + z * z);
  const Lanes most = Lanes{} + float(max_bounded_corners), limits = Lanes{} + limit;
  const Mask none = k == Lanes{};
  const Mask decided = (k <= most) & (sum_length > limits * k);
  const Mask open_mask = ~decided & ~none;
  const Mask inverse = reinterpret_cast<Mask>(1.0f / sum_length), unit = reinterpret_cast<Mask>(Lanes{} + 1.0f);
  const Lanes factor = reinterpret_cast<Lanes>((decided & inverse) | (open_mask & unit));
  const Lanes nx = x * factor, ny = y * factor, nz = z * factor;
  const Lanes xy_low = __builtin_shufflevector(nx, ny, 0, 4, 1, 5),
              xy_high = __builtin_shufflevector(nx, ny, 2, 6, 3, 7);
  const Lanes out0 = __builtin_shufflevector(xy_low, nz, 0, 1, 4, 2);
  const Lanes y1z1 = __builtin_shufflevector(xy_low, nz, 3, 5, 3, 5);
  const Lanes out1 = __builtin_shufflevector(y1z1, xy_high, 0, 1, 4, 5);
  const Lanes out2 = __builtin_shufflevector(nz, xy_high, 2, 6, 7, 3);
  std::memcpy(normal, &out0, 16), std::memcpy(normal + 4, &out1, 16), std::memcpy(normal + 8, &out2, 16);
  const __m128i flags = _mm_packus_epi16(_mm_packs_epi32(__m128i(open_mask & 1), __m128i{}), __m128i{});
  const auto flag_bytes = std::uint32_t(_mm_cvtsi128_si32(flags));
  std::memcpy(open, &flag_bytes, 4);
  return {std::size_t(__builtin_popcount(_mm_movemask_ps(Lanes(none)))),
          std::size_t(__builtin_popcount(_mm_movemask_ps(Lanes(open_mask))))};
}
#endif

// out and undecided for the range from its records, with the bound's limit = bound_factor * L:
// four records at a time, the rest (and every record without SSE2) through store_bounded.
BoundCounts finish_range(const RangeTarget& target, float limit, Vec3* out, std::uint8_t* undecided) {
  const Lanes* records = target.records;
  const std::size_t count = target.end - target.first;
  float* normal = &out[target.first].x;
  std::uint8_t* open = undecided + target.first;
  BoundCounts counts;
  std::size_t n = 0;
#if defined(__SSE2__)
  for (; n + 4 <= count; n += 4) {
    const BoundCounts four = finish_four(records + n, limit, normal + 3 * n, open + n);
    counts.empty += four.empty, counts.undecided += four.undecided;
  }
#endif
  for (; n < count; ++n) {
    const Lanes r = records[n];
    const BoundStep step = store_bounded(r[0], r[1], r[2], std::uint32_t(r[3]), limit, normal + 3 * n, open + n);
    counts.empty += step.none, counts.undecided += step.open;
  }
  return counts;
}

// Sums the terms of the corners in the range into its records (zeroed here), then finishes it.
// listed: the range's RangeFaces list, or null (then shared blocks are rescanned).
template <Weighting W>
RangeResult sum_range(const MeshView& mesh, const BlockBounds& bounds, float scale, const RangeTarget& target,
                      const std::span<const std::uint32_t>* listed, Vec3* out, std::uint8_t* undecided) {
  RangeResult result;
  std::fill(target.records, target.records + (target.end - target.first), Lanes{});
  const std::uint32_t last = std::uint32_t(mesh.vertex_count() - 1);
  const std::size_t faces = mesh.face_count();
  const bool owns_all = target.first == 0 && target.end == mesh.vertex_count();
  Lanes squares_max{};
  float largest = 0;
  TriangleBatch batch;
  const std::uint32_t* next_listed = listed ? listed->data() : nullptr;
  for (std::size_t b = 0; b < bounds.block_count(); ++b) {
    if (!block_touches(bounds, b, target.first, target.end)) continue;
    const std::size_t face_begin = b * faces_per_block, face_end = std::min(faces, face_begin + faces_per_block);
    const bool inside = owns_all || block_inside(bounds, b, target.first, target.end);
    const bool guarded = bounds.max_vertex[b] == last;
    if (!inside && listed) {  // the block's listed faces: those with a corner in the range
      const std::uint32_t* const stop =
          std::lower_bound(next_listed, listed->data() + listed->size(), std::uint32_t(face_end));
      const std::span<const std::uint32_t> block_faces(next_listed, stop);
      next_listed = stop;
      if constexpr (W != Weighting::Area)
        add_batched_listed<W>(mesh, block_faces, guarded, scale, target, batch, largest, result.degenerate);
      else if (guarded)
        add_area_terms<true, Corners::Sunk>(mesh, listed_walk(mesh, block_faces), scale, target, squares_max,
                                            result.degenerate);
      else
        add_area_terms<false, Corners::Sunk>(mesh, listed_walk(mesh, block_faces), scale, target, squares_max,
                                             result.degenerate);
      continue;
    }
    if constexpr (W != Weighting::Area) {
      if (inside)
        add_batched_block<W, true>(mesh, face_begin, face_end, guarded, scale, target, batch, largest,
                                   result.degenerate);
      else
        add_batched_block<W, false>(mesh, face_begin, face_end, guarded, scale, target, batch, largest,
                                    result.degenerate);
    } else if (guarded)
      add_area_terms<true, Corners::Tested>(mesh, block_walk<false>(mesh, face_begin, face_end, target), scale, target,
                                            squares_max, result.degenerate);
    else if (inside)
      add_area_terms<false, Corners::Inside>(mesh, block_walk<true>(mesh, face_begin, face_end, target), scale, target,
                                             squares_max, result.degenerate);
    else
      add_area_terms<false, Corners::Tested>(mesh, block_walk<false>(mesh, face_begin, face_end, target), scale, target,
                                             squares_max, result.degenerate);
  }
  if constexpr (W == Weighting::Area) largest = longest_area_term(squares_max);
  result.bound = finish_range(target, bound_factor * largest, out, undecided);
  return result;
}

// ---- Face ranges: each face evaluated once, corners of earlier owners deferred ----------------

// A partition of the blocks into contiguous face ranges, and of the vertices by the range that
// uses them first: range r owns [own_from[r], own_from[r + 1]), where own_from[r] is one more
// than the largest index of the faces before it. No face before range r can use a vertex it
// owns (their indices are all below own_from[r]), and range r's own faces use only vertices
// below own_from[r + 1]. So a vertex's terms come from its owner's faces first, then from later
// ranges': the owner adds its corners as the scatter does, each later range keeps its corners of
// earlier owners in face order (Deferred), and after all ranges are summed each owner adds
// those, range by range, before it finishes. That is every vertex's terms in face order, so the
// bits of the vertex-range partition, with each face evaluated once instead of by every range
// it reaches into.
struct FaceRanges {
  std::vector<std::size_t> first_block;  // ranges() + 1 entries
  std::vector<std::uint32_t> own_from;   // ranges() + 1 entries, the last the vertex count
  std::size_t ranges() const { return first_block.size() - 1; }
};

// True when every corner of faces [g, g_end) is at least `first`.
inline bool group_at_least(const std::uint32_t* indices, std::size_t g, std::size_t g_end, std::uint32_t first) {
  std::uint32_t below = 0;
  for (std::size_t c = 3 * g; c < 3 * g_end; ++c) below |= std::uint32_t(indices[c] < first);
  return below == 0;
}

// Asks for the indices of faces [f, f + count) of the next block (of a mesh of `faces` faces),
// a multiple of 16 faces (three cache lines) from a 64-byte boundary, while this block is
// summed: the range's next index_range then reads them from the caches. Without it, that loop
// waited for memory as long as the separate check had taken (measured: no gain from folding the
// check in; with it, the call from scratch 11.7 -> 10.6 ms on the 5.2 M sphere, two threads).
inline void prefetch_next_block(const std::uint32_t* indices, std::size_t faces, std::size_t f, std::size_t count) {
  if (f + faces_per_block + count > faces) return;
  const std::uint32_t* next = indices + 3 * (f + faces_per_block);
  for (std::size_t c = 0; c < 3 * count; c += 16) __builtin_prefetch(next + c);
}

struct FaceRangeSums {
  Deferred deferred;
  float longest = 0;  // the longest term the range evaluated
  std::size_t degenerate = 0;
  BoundCounts bound;
};

// Range r's faces summed into the records of the vertices it owns (zeroed here), and those
// finished, as the vertex-range tasks finish theirs; the corners of earlier owners go to
// sums.deferred.
// The block bounds are given (`known`), or the indices are not checked yet (`found` not null):
// then the range sets each block's bounds in `found` itself, from the block's indices just
// before it sums them (so that they are read from memory once), and stops at a block with an
// index of `end` or more -- out of range, or a guessed own_from that is too small
// (checking_face_range_sums) -- setting `broken`.
template <Weighting W>
void sum_face_range(const MeshView& mesh, const BlockBounds& known, BlockBounds* found, std::atomic<bool>& broken,
                    float scale, const FaceRanges& ranges, std::size_t r, Lanes* records, Vec3* out,
                    std::uint8_t* undecided, FaceRangeSums& sums) {
  const std::uint32_t first = ranges.own_from[r], end = ranges.own_from[r + 1];
  std::fill(records + first, records + end, Lanes{});
  const std::uint32_t last = std::uint32_t(mesh.vertex_count() - 1);
  const std::size_t faces = mesh.face_count();
  const std::uint32_t* indices = mesh.indices.data();
  // Every corner of these faces is below `end`; the range owns those at or above `first`.
  const RangeTarget target{records + first, first, std::uint32_t(mesh.vertex_count())};
  TriangleBatch batch;
  Lanes squares_max{};
  for (std::size_t b = ranges.first_block[r]; b < ranges.first_block[r + 1]; ++b) {
    const std::size_t face_begin = b * faces_per_block, face_end = std::min(faces, face_begin + faces_per_block);
    IndexRange used{0, 0};
    if (found) {
      used = index_range(indices, 3 * face_begin, 3 * face_end);
      found->min_vertex[b] = used.min, found->max_vertex[b] = used.max;
      if (used.max >= end || broken.load(std::memory_order_relaxed)) {
        broken = true;
        return;
      }
    } else {
      used = {known.min_vertex[b], known.max_vertex[b]};
    }
    const bool guarded = used.max == last;
    const bool mixed = used.min < first;
    if constexpr (W != Weighting::Area) {
      for (std::size_t f0 = face_begin; f0 < face_end; f0 += TriangleBatch::capacity) {
        const std::size_t count = std::min(TriangleBatch::capacity, face_end - f0);
        prefetch_next_block(indices, faces, f0, TriangleBatch::capacity);
        if (!mixed || group_at_least(indices, f0, f0 + count, first))
          add_batched_group<W, true>(mesh.positions.data(), indices + 3 * f0, count, guarded, scale, target, batch,
                                     sums.longest, sums.degenerate);
        else
          add_batched_group<W, false>(mesh.positions.data(), indices + 3 * f0, count, guarded, scale, target, batch,
                                      sums.longest, sums.degenerate, &sums.deferred);
      }
    } else {
      constexpr std::size_t group = 16;
      auto faces_of = [&](std::size_t g, std::size_t g_end) {
        return [indices, faces, g, g_end](const auto& visit) {
          for (std::size_t f = g; f < g_end; ++f) {
            if (f % 16 == 0) prefetch_next_block(indices, faces, f, 16);
            visit(indices + 3 * f);
          }
        };
      };
      if (!mixed) {
        if (guarded)
          add_area_terms<true, Corners::Inside>(mesh, faces_of(face_begin, face_end), scale, target, squares_max,
                                                sums.degenerate);
        else
          add_area_terms<false, Corners::Inside>(mesh, faces_of(face_begin, face_end), scale, target, squares_max,
                                                 sums.degenerate);
        continue;
      }
      for (std::size_t g = face_begin; g < face_end; g += group) {
        const std::size_t g_end = std::min(face_end, g + group);
        const bool inside = group_at_least(indices, g, g_end, first);
        if (guarded && inside)
          add_area_terms<true, Corners::Inside>(mesh, faces_of(g, g_end), scale, target, squares_max, sums.degenerate);
        else if (guarded)
          add_area_terms<true, Corners::Deferred>(mesh, faces_of(g, g_end), scale, target, squares_max, sums.degenerate,
                                                  &sums.deferred);
        else if (inside)
          add_area_terms<false, Corners::Inside>(mesh, faces_of(g, g_end), scale, target, squares_max, sums.degenerate);
        else
          add_area_terms<false, Corners::Deferred>(mesh, faces_of(g, g_end), scale, target, squares_max,
                                                   sums.degenerate, &sums.deferred);
      }
    }
  }
  if constexpr (W == Weighting::Area) sums.longest = longest_area_term(squares_max);
  sums.bound = finish_range(RangeTarget{records + first, first, end}, bound_factor * sums.longest, out, undecided);
}

// The vertex's verdict as a BoundCounts of one vertex.
inline BoundCounts verdict(const Lanes& record, std::uint8_t open) { return {record[3] == 0, open}; }

// Owner r's deferred corners from the later ranges, in range order, each added into its
// vertex's record, which is then finished again, with L the longest term of the ranges that
// can reach the owner's vertices (r and later ones); counts is corrected by each vertex's
// change of verdict. Most vertices receive no deferred corner and keep the finish of their
// range's task, made while its records were still in the caches.
void add_deferred(const FaceRanges& ranges, std::size_t r, std::span<const FaceRangeSums> sums, Lanes* records,
                  Vec3* out, std::uint8_t* undecided, BoundCounts& counts) {
  const std::uint32_t first = ranges.own_from[r], end = ranges.own_from[r + 1];
  float longest = sums[r].longest;
  for (std::size_t later = r + 1; later < ranges.ranges(); ++later) longest = std::max(longest, sums[later].longest);
  const float limit = bound_factor * longest;
  for (std::size_t later = r + 1; later < ranges.ranges(); ++later) {
    for (const Lanes& entry : sums[later].deferred) {
      const float bits = entry[3];
      std::uint32_t v;
      std::memcpy(&v, &bits, sizeof v);
      if (v < first || v >= end) continue;
      const BoundCounts before = verdict(records[v], undecided[v]);
      const Lanes r4 = records[v] += Lanes{entry[0], entry[1], entry[2], 1};
      const BoundStep step = store_bounded(r4[0], r4[1], r4[2], std::uint32_t(r4[3]), limit, &out[v].x, undecided + v);
      counts.empty += step.none - before.empty;
      counts.undecided += step.open - before.undecided;
    }
  }
}

// The range of block b.
std::size_t range_of(const FaceRanges& ranges, std::size_t b) {
  return std::size_t(std::upper_bound(ranges.first_block.begin(), ranges.first_block.end(), b) -
                     ranges.first_block.begin()) -
         1;
}

// Whether the face ranges pay: on a mesh whose faces reach far back (a scan's face order) many
// corners would be deferred, and the owners of the first vertices would add most of them. On
// the 5.2 M sphere with 8 ranges 0.26% of the corners are deferred; on the subdivided elephant
// 30%, where the face ranges were 40% slower than the vertex ranges. So they are used when at
// most 1 in 20 of the corners of 32 sampled blocks would be (a limit between the two, not tuned).
bool face_ranges_pay(const MeshView& mesh, const FaceRanges& ranges) {
  constexpr std::size_t samples = 32;
  const std::size_t blocks = ranges.first_block.back(), faces = mesh.face_count();
  std::size_t deferred = 0, sampled = 0;
  for (std::size_t k = 0; k < samples; ++k) {
    const std::size_t b = (2 * k + 1) * blocks / (2 * samples), r = range_of(ranges, b);
    const std::size_t begin = 3 * b * faces_per_block, end = 3 * std::min(faces, (b + 1) * faces_per_block);
    for (std::size_t c = begin; c < end; ++c) deferred += mesh.indices[c] < ranges.own_from[r];
    sampled += end - begin;
  }
  return 20 * deferred <= sampled;
}

// Sums the ranges (known and found as for sum_face_range), then adds the deferred corners.
// Returns nothing when a range found the indices broken.
std::optional<BoundedSums> face_range_sums(const MeshView& mesh, const BlockBounds& known, BlockBounds* found,
                                           Weighting weighting, float scale, const FaceRanges& ranges,
                                           std::span<Vec3> out, std::uint8_t* undecided) {
  const LargeBuffer<Lanes> records = make_large_buffer<Lanes>(mesh.vertex_count());
  std::vector<FaceRangeSums> sums(ranges.ranges());
  std::atomic<bool> broken = false;
  tbb::parallel_for(
      std::size_t(0), ranges.ranges(),
      [&](std::size_t r) {
        dispatch(weighting, [&]<Weighting W>() {
          sum_face_range<W>(mesh, known, found, broken, scale, ranges, r, records.get(), out.data(), undecided,
                            sums[r]);
        });
      },
      tbb::simple_partitioner());
  if (broken) return std::nullopt;
  tbb::parallel_for(
      std::size_t(0), ranges.ranges(),
      [&](std::size_t r) { add_deferred(ranges, r, sums, records.get(), out.data(), undecided, sums[r].bound); },
      tbb::simple_partitioner());
  BoundedSums result;
  for (const FaceRangeSums& range : sums) {
    result.degenerate_faces += range.degenerate;
    result.bound.empty += range.bound.empty;
    result.bound.undecided += range.bound.undecided;
  }
  return result;
}

// The face ranges when the call would run on more than one thread.
std::optional<FaceRanges> parallel_face_ranges(const MeshView& mesh) {
  if (thread_count() == 1 || mesh.face_count() < parallel_face_threshold) return std::nullopt;
  const std::size_t blocks = (mesh.face_count() + faces_per_block - 1) / faces_per_block;
  const std::size_t count = std::min(blocks, 4 * thread_count());
  FaceRanges ranges;
  ranges.first_block.resize(count + 1);
  ranges.own_from.resize(count + 1);
  for (std::size_t r = 0; r <= count; ++r) ranges.first_block[r] = blocks * r / count;
  ranges.own_from[count] = std::uint32_t(mesh.vertex_count());
  return ranges;
}

// The face ranges of a mesh with known bounds, when they apply: own_from one more than the
// largest index before each range.
std::optional<FaceRanges> known_face_ranges(const MeshView& mesh, const BlockBounds& bounds) {
  std::optional<FaceRanges> ranges = parallel_face_ranges(mesh);
  if (!ranges) return std::nullopt;
  std::uint32_t used_end = 0;
  for (std::size_t r = 1; r < ranges->ranges(); ++r) {
    for (std::size_t b = ranges->first_block[r - 1]; b < ranges->first_block[r]; ++b)
      used_end = std::max(used_end, bounds.max_vertex[b] + 1);
    ranges->own_from[r] = used_end;
  }
  if (!face_ranges_pay(mesh, *ranges)) return std::nullopt;
  return ranges;
}

}  // namespace

bool face_ranges_apply(const MeshView& mesh, const BlockBounds& bounds) {
  return known_face_ranges(mesh, bounds).has_value();
}

std::optional<BoundedSums> checking_face_range_sums(const MeshView& mesh, Weighting weighting, float scale,
                                                    std::span<Vec3> out, std::uint8_t* undecided, BlockBounds& bounds) {
  std::optional<FaceRanges> ranges = parallel_face_ranges(mesh);
  if (!ranges) return std::nullopt;
  // Each own_from guessed from the block before the range: on a mesh in first-use order the
  // largest index so far is the newest vertex, which that block almost surely uses. A guess too
  // large only defers more corners; one too small is found by the range before (an index of its
  // own_from[r + 1] or more), and then the caller checks the indices and sums as usual.
  const std::uint32_t* indices = mesh.indices.data();
  const auto vertex_count = std::uint32_t(mesh.vertex_count());
  const std::size_t faces = mesh.face_count();
  auto block_range = [&](std::size_t b) {
    return index_range(indices, 3 * b * faces_per_block, 3 * std::min(faces, (b + 1) * faces_per_block));
  };
  for (std::size_t r = 1; r < ranges->ranges(); ++r)
    ranges->own_from[r] =
        std::max(ranges->own_from[r - 1], std::min(vertex_count, block_range(ranges->first_block[r] - 1).max + 1));
  if (!face_ranges_pay(mesh, *ranges)) return std::nullopt;
  const std::size_t blocks = ranges->first_block.back();
  bounds.min_vertex.resize(blocks);
  bounds.max_vertex.resize(blocks);
  return face_range_sums(mesh, bounds, &bounds, weighting, scale, *ranges, out, undecided);
}

BoundedSums record_sums_by_bound(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> out, std::uint8_t* undecided, const Topology* lists_of) {
  if (const std::optional<FaceRanges> ranges = known_face_ranges(mesh, bounds))
    return *face_range_sums(mesh, bounds, nullptr, weighting, scale, *ranges, out, undecided);
  BoundedSums sums;
  std::mutex mutex;
  const RangeFaces* listed = lists_of ? lists_of->range_faces() : nullptr;
  const VertexPartition partition = vertex_partition(mesh.vertex_count(), mesh.face_count(), bounds);
  // Lists made for another partition (a Topology first used on another thread count) are not used.
  if (listed && !(listed->partition == partition)) listed = nullptr;
  for_partition(partition, [&](std::size_t range, std::uint32_t first, std::uint32_t end) {
    if (first == end) return;
    const LargeBuffer<Lanes> records = make_large_buffer<Lanes>(end - first);
    const RangeTarget target{records.get(), first, end};
    const std::span<const std::uint32_t> faces = listed ? listed->of(range) : std::span<const std::uint32_t>();
    const std::span<const std::uint32_t>* range_faces = listed ? &faces : nullptr;
    const RangeResult r = dispatch(weighting, [&]<Weighting W>() {
      return sum_range<W>(mesh, bounds, scale, target, range_faces, out.data(), undecided);
    });
    std::lock_guard lock(mutex);
    sums.degenerate_faces += r.degenerate;
    sums.bound.empty += r.bound.empty;
    sums.bound.undecided += r.bound.undecided;
  });
  return sums;
}

}  // namespace nk::detail

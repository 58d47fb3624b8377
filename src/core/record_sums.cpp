// Weighted vertex sums of a triangle mesh in 16-byte records (docs/normals.md, Sums in 16-byte
// records).
//
// The scatter is bound by the core's loads and stores, not by memory (docs/benchmarks.md): with
// 12-byte sums each corner costs three scalar load-add-stores, plus an integer increment for the
// term counts of the cancellation test. Here each vertex's sum is one aligned record
// (x, y, z, number of terms) that a corner updates with one 16-byte load, add and store, the
// term count riding in the fourth lane as a float (exact to 2^24, above the bound's 2^20 limit).
// The records are scratch for one vertex range, owned by the task that sums the range, which
// then finishes it: bound, normalise, store, and zero each record again, so that the pool hands
// the block out next time without clearing it (make_zeroed_buffer). Each lane adds the same
// floats in the same face order as the 12-byte scatter, so sums and normals are bitwise the same
// (tests/core/bounded_cancellation_test.cpp).
#include "record_sums.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#if defined(__SSE__)
#include <immintrin.h>
#endif

#include "lanes.hpp"
#include "normalkit/huge_pages.hpp"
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
  // records[v - first], addressed as a shift of v added to the records' address moved back by
  // `first` records: two instructions per corner where records[v - first] took three and a
  // register copy (the area loop's 46 instructions per face became 40; one thread 3% faster).
  // Integer arithmetic, because the moved-back address may lie outside the array (as a pointer
  // it would not be valid; the integer cast back is what clang-tidy's no-int-to-ptr warns of,
  // measured here to be the faster form).
  Lanes& record(std::uint32_t v) const {
    const std::uintptr_t moved_back = reinterpret_cast<std::uintptr_t>(records) - std::uintptr_t(first) * sizeof(Lanes);
    // NOLINTNEXTLINE(performance-no-int-to-ptr)
    return *reinterpret_cast<Lanes*>(moved_back + std::uintptr_t(v) * sizeof(Lanes));
  }
};

// How the corners of a face add into the range's records. Inside: every corner is the range's, so
// none is tested (the common case's loop has no test at all: 6-8% of the call). Tested: a corner
// adds when the range owns it. (A third way, every corner adding into its record or else into a
// sink, chosen by a mask, made a reused Topology's call 13% slower: the branches of Tested are
// predicted well, since most faces reaching into a range lie in it whole or not at all.)
enum class Corners { Inside, Tested };

// ---- Area weighting: the face vector itself, computed in the lanes --------------------------

// Position v as lanes (x, y, z, *): one 16-byte load that also reads the next vertex's x, except
// for the last vertex, which has no next.
inline Lanes load_position(const Vec3* positions, std::uint32_t v, std::uint32_t last) {
  return v != last ? load_lanes(positions, v) : Lanes{positions[v].x, positions[v].y, positions[v].z, 0};
}

// cross(e1, e2) lane by lane, the operations of cross() in corner_terms.hpp (so the same
// floats): t = e1 * e2.yzx - e1.yzx * e2 holds (z, x, y) of the cross product, each component
// the same two products subtracted in the same order, and one more rotation puts it in place
// (three shuffles, not four). Lane 3 is unspecified.
inline Lanes cross_lanes(Lanes e1, Lanes e2) {
  const Lanes t = e1 * __builtin_shufflevector(e2, e2, 1, 2, 0, 3) - __builtin_shufflevector(e1, e1, 1, 2, 0, 3) * e2;
  return __builtin_shufflevector(t, t, 1, 2, 0, 3);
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

#if defined(__AVX__)
// Two faces' vectors side by side, face a in lanes 0-3 and face b in lanes 4-7 (add_area_terms'
// face pairs).
using PairLanes = float __attribute__((vector_size(32)));
inline PairLanes pair_of(Lanes a, Lanes b) { return PairLanes(_mm256_insertf128_ps(_mm256_castps128_ps256(a), b, 1)); }
inline Lanes low_of(PairLanes p) { return __builtin_shufflevector(p, p, 0, 1, 2, 3); }
inline Lanes high_of(PairLanes p) { return __builtin_shufflevector(p, p, 4, 5, 6, 7); }

// cross_lanes on both faces of a pair at once (the same operations, so the same floats).
inline PairLanes cross_pair(PairLanes e1, PairLanes e2) {
  const PairLanes t = e1 * __builtin_shufflevector(e2, e2, 1, 2, 0, 3, 5, 6, 4, 7) -
                      __builtin_shufflevector(e1, e1, 1, 2, 0, 3, 5, 6, 4, 7) * e2;
  return __builtin_shufflevector(t, t, 1, 2, 0, 3, 5, 6, 4, 7);
}
#endif

// The lane-wise smallest and largest coordinates of the positions the area terms read, when the
// sums keep them (record_sums_by_bound's `used`). Lane 3 is not a coordinate.
struct Extent {
  Lanes lo = Lanes{} + __builtin_inff(), hi = Lanes{} - __builtin_inff();
};

#if defined(__SSE__)
inline Lanes lanes_min(Lanes a, Lanes b) { return _mm_min_ps(a, b); }
inline Lanes lanes_max(Lanes a, Lanes b) { return _mm_max_ps(a, b); }
#else
inline Lanes lanes_min(Lanes a, Lanes b) { return b < a ? b : a; }
inline Lanes lanes_max(Lanes a, Lanes b) { return a < b ? b : a; }
#endif

// The area terms of the faces walk(inside, other) visits (for faces with a corner in the range,
// in face order: inside(v, n) for runs of n faces known to lie in it whole, other(v), whose
// corners are tested, for the rest, v a face's three indices) added into the range's records;
// squares_max keeps the largest squared component of any term, lane by lane. Guarded: a face may
// use the last vertex, whose position cannot be read with 16 bytes.
//
// Where AVX is compiled in, the faces of a run go two at a time through 256-bit registers
// (add_pair): each half does what add does for its face, lane by lane, and the six corners add in
// face order, so the sums are bitwise those of one face at a time, with 36 instructions per face
// instead of 40 (docs/normals.md, Sums in 16-byte records). KeepsExtent: extent also keeps the
// smallest and largest coordinates of every position read (docs/normals.md, The per-frame
// position check).
template <bool Guarded, bool KeepsExtent, typename Walk>
void add_area_terms(const MeshView& mesh, const Walk& walk, float scale, const RangeTarget& target, Lanes& squares_max,
                    std::size_t& degenerate, Extent& extent) {
  const Vec3* positions = mesh.positions.data();
  const std::uint32_t last = std::uint32_t(mesh.vertex_count() - 1);
  auto position = [&](std::uint32_t v) {
    if constexpr (Guarded) return load_position(positions, v, last);
    return load_lanes(positions, v);
  };
  const Lanes one_term{0, 0, 0, 1};
  Lanes largest = squares_max;  // a local copy stays in registers: stores to records cannot alias it
  const RangeTarget t = target;
  Lanes lo = extent.lo, hi = extent.hi;
  const auto add = [&]<Corners K>(const std::uint32_t* v) {
    const Lanes p0 = position(v[0]), p1 = position(v[1]), p2 = position(v[2]);
    if constexpr (KeepsExtent) {
      lo = lanes_min(lo, lanes_min(p0, lanes_min(p1, p2)));
      hi = lanes_max(hi, lanes_max(p0, lanes_max(p1, p2)));
    }
    const Lanes normal = cross_lanes((p1 - p0) * scale, (p2 - p0) * scale);
    const Lanes squares = normal * normal;
    if (!any_positive_xyz(squares)) {
      if (t.owns(v[0])) ++degenerate;  // counted once, by the owner of corner 0
      return;
    }
    largest = squares > largest ? squares : largest;
    const Lanes term = __builtin_shufflevector(normal, one_term, 0, 1, 2, 7);
    for (int k = 0; k < 3; ++k)
      if (K == Corners::Inside || t.owns(v[k])) t.record(v[k]) += term;
  };
#if defined(__AVX__)
  // Faces v[0..2] and v[3..5], every corner in the range. A degenerate face's squares are zero,
  // so taking the largest of them changes nothing.
  PairLanes largest_pair = pair_of(largest, largest);
  PairLanes lo_pair = pair_of(lo, lo), hi_pair = pair_of(hi, hi);
  const PairLanes scale_pair = PairLanes{} + scale;
  const PairLanes one_pair{0, 0, 0, 1, 0, 0, 0, 1};
  const auto add_pair = [&](const std::uint32_t* v) {
    const auto pair_position = [&](int k) {
      return PairLanes(_mm256_insertf128_ps(_mm256_castps128_ps256(position(v[k])), position(v[3 + k]), 1));
    };
    const PairLanes p0 = pair_position(0), p1 = pair_position(1), p2 = pair_position(2);
    if constexpr (KeepsExtent) {
      lo_pair = _mm256_min_ps(lo_pair, _mm256_min_ps(p0, _mm256_min_ps(p1, p2)));
      hi_pair = _mm256_max_ps(hi_pair, _mm256_max_ps(p0, _mm256_max_ps(p1, p2)));
    }
    const PairLanes normal = cross_pair((p1 - p0) * scale_pair, (p2 - p0) * scale_pair);
    const PairLanes squares = normal * normal;
    const int positive = _mm256_movemask_ps(_mm256_cmp_ps(squares, PairLanes{}, _CMP_GT_OQ));
    largest_pair = squares > largest_pair ? squares : largest_pair;
    const PairLanes term = __builtin_shufflevector(normal, one_pair, 0, 1, 2, 11, 4, 5, 6, 15);
    if (positive & 0b111) {
      const Lanes a = low_of(term);
      t.record(v[0]) += a, t.record(v[1]) += a, t.record(v[2]) += a;
    } else {
      ++degenerate;
    }
    if (positive & 0b1110000) {
      const Lanes b = high_of(term);
      t.record(v[3]) += b, t.record(v[4]) += b, t.record(v[5]) += b;
    } else {
      ++degenerate;
    }
  };
#endif
  const auto add_run = [&](const std::uint32_t* v, std::size_t count) {
    std::size_t f = 0;
#if defined(__AVX__)
    if constexpr (!Guarded)
      for (; f + 2 <= count; f += 2) add_pair(v + 3 * f);
#endif
    for (; f < count; ++f) add.template operator()<Corners::Inside>(v + 3 * f);
  };
  walk(add_run, [&](const std::uint32_t* v) { add.template operator()<Corners::Tested>(v); });
#if defined(__AVX__)
  const Lanes low = low_of(largest_pair), high = high_of(largest_pair);
  largest = low > largest ? low : largest;
  largest = high > largest ? high : largest;
  lo = lanes_min(lo, lanes_min(low_of(lo_pair), high_of(lo_pair)));
  hi = lanes_max(hi, lanes_max(low_of(hi_pair), high_of(hi_pair)));
#endif
  squares_max = largest;
  extent.lo = lo, extent.hi = hi;
}

// The faces of [face_begin, face_end) with a corner in the range: when Inside, all of them;
// else 16 at a time through for_touching_groups.
template <bool Inside>
auto block_walk(const MeshView& mesh, std::size_t face_begin, std::size_t face_end, const RangeTarget& t) {
  return [&mesh, face_begin, face_end, t](const auto& inside, const auto& other) {
    const std::uint32_t* indices = mesh.indices.data();
    if constexpr (Inside) {
      (void)t;  // every corner is the range's
      inside(indices + 3 * face_begin, face_end - face_begin);
    } else {
      for_touching_groups(indices, face_begin, face_end, t.first, t.end, inside, other);
    }
  };
}

// The listed faces (a Topology's RangeFaces), each of which has a corner in the range: those of
// whole spans need no test.
inline auto listed_walk(const MeshView& mesh, std::span<const FaceSpan> spans) {
  return [&mesh, spans](const auto& inside, const auto& other) {
    const std::uint32_t* indices = mesh.indices.data();
    for (const FaceSpan& span : spans) {
      if (span.whole)
        inside(indices + 3 * std::size_t(span.begin), std::size_t(span.end - span.begin));
      else
        for (std::size_t f = span.begin; f < span.end; ++f) other(indices + 3 * f);
    }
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
// length sums add them). Forced inline: with two callers of each form GCC stopped inlining it
// into the blocks' loop, which was 3% slower.
template <Weighting W, bool Inside>
[[gnu::always_inline]] inline void add_batched_group(const Vec3* positions, const std::uint32_t* corners,
                                                     std::size_t count, bool guarded, float scale, const RangeTarget& t,
                                                     TriangleBatch& batch, float& largest_term,
                                                     std::size_t& degenerate) {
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
      if (t.owns(v[0])) ++degenerate;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      if (!Inside && !t.owns(v[k])) continue;
      const float w = batch.weight(i, k);
      t.record(v[k]) += direction * Lanes{w, w, w, 1};
      largest = std::max(largest, batch.length[i] * w);
    }
  }
  largest_term = largest;
}

// The faces of one block with a corner in the range, 64 at a time: when not Inside, a group
// without one is skipped and one whose corners are all the range's summed with no test.
template <Weighting W, bool Inside>
void add_batched_block(const MeshView& mesh, std::size_t face_begin, std::size_t face_end, bool guarded, float scale,
                       const RangeTarget& target, TriangleBatch& batch, float& largest_term, std::size_t& degenerate) {
  const std::uint32_t* indices = mesh.indices.data();
  const RangeTarget t = target;
  for (std::size_t f0 = face_begin; f0 < face_end; f0 += TriangleBatch::capacity) {
    const std::size_t count = std::min(TriangleBatch::capacity, face_end - f0);
    if constexpr (!Inside) {
      const GroupReach reach = group_reach(indices, f0, f0 + count, t.first, t.end);
      if (reach == GroupReach::none) continue;
      if (reach == GroupReach::all) {
        add_batched_group<W, true>(mesh.positions.data(), indices + 3 * f0, count, guarded, scale, t, batch,
                                   largest_term, degenerate);
        continue;
      }
    }
    add_batched_group<W, Inside>(mesh.positions.data(), indices + 3 * f0, count, guarded, scale, t, batch, largest_term,
                                 degenerate);
  }
}

// add_batched_group<W, false> for faces gathered into a buffer, out of line: inlined into the
// gathering loop below, GCC 12 warned of a loop running to 2^64 / 12 in TriangleBatch::load.
template <Weighting W>
[[gnu::noinline]] void add_gathered_group(const Vec3* positions, const std::uint32_t* corners, std::size_t count,
                                          bool guarded, float scale, const RangeTarget& t, TriangleBatch& batch,
                                          float& largest_term, std::size_t& degenerate) {
  add_batched_group<W, false>(positions, corners, count, guarded, scale, t, batch, largest_term, degenerate);
}

// The listed faces, their indices gathered 64 at a time into one group, every corner tested
// (untested groups of the whole spans' faces gained nothing measurable).
template <Weighting W>
void add_batched_listed(const MeshView& mesh, std::span<const FaceSpan> spans, bool guarded, float scale,
                        const RangeTarget& target, TriangleBatch& batch, float& largest_term, std::size_t& degenerate) {
  const std::uint32_t* indices = mesh.indices.data();
  const RangeTarget t = target;
  std::uint32_t corners[3 * TriangleBatch::capacity];
  std::size_t count = 0;
  const auto add_gathered = [&] {
    add_gathered_group<W>(mesh.positions.data(), corners, std::min(count, TriangleBatch::capacity), guarded, scale, t,
                          batch, largest_term, degenerate);
    count = 0;
  };
  for (const FaceSpan& span : spans) {
    for (std::size_t f = span.begin; f < span.end; ++f) {
      std::memcpy(corners + 3 * count, indices + 3 * f, 3 * sizeof(std::uint32_t));
      if (++count == TriangleBatch::capacity) add_gathered();
    }
  }
  if (count != 0) add_gathered();
}

// ---- One vertex range -----------------------------------------------------------------------

struct RangeResult {
  PositionBox used;
  std::size_t degenerate = 0;
  BoundCounts bound;
};

// The bound of bound_step on four records at once, in the lanes: r[0..3] transposed to x, y, z
// and k, the factors computed lane-wise with the same operations (so the same floats: vector
// square root and division round as the scalar ones do, and k is an exact integer in its float),
// the four scaled sums transposed back and stored as four Vec3s (three 16-byte stores), the four
// open flags as one 4-byte store, the four records zeroed. Left to the auto-vectoriser, the same
// loop became 64-record AVX-512 blocks that spilled most of their registers and took a fifth of
// the call on one thread.
#if defined(__SSE2__)
inline BoundCounts finish_four(Lanes* r, float limit, float* normal, std::uint8_t* open) {
  using Mask = std::int32_t __attribute__((vector_size(16)));
  const auto [x, y, z, k] = transpose(r);
  r[0] = r[1] = r[2] = r[3] = Lanes{};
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

#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VL__)
// The lane indices that interleave 16 normals' x, y and z (AoS, 48 floats) as three 16-float
// stores, two two-source permutes each: pick[b] takes lane l of store b from x (j) or y (16 + j),
// j = (16 b + l) / 3 the normal it belongs to, and place[b] keeps those lanes (l) and takes z
// (16 + j) for the third component of each normal.
struct Interleave {
  std::int32_t pick[3][16], place[3][16];
};
constexpr Interleave interleave_indices() {
  Interleave t{};
  for (int b = 0; b < 3; ++b)
    for (int l = 0; l < 16; ++l) {
      const int i = 16 * b + l, j = i / 3, c = i % 3;
      t.pick[b][l] = c == 1 ? 16 + j : j;
      t.place[b][l] = c == 2 ? 16 + j : l;
    }
  return t;
}
inline constexpr Interleave interleave = interleave_indices();

// finish_four on sixteen records, in 512-bit registers: the same operations lane by lane (so the
// same floats), the sixteen records transposed with four two-source permutes and four 256-bit
// half shuffles, the normals interleaved back with six permutes into three 64-byte stores, the
// open flags one 16-byte store, the records zeroed with four 64-byte stores. Measured against
// four finish_four calls: see docs/normals.md, Sums in 16-byte records.
inline BoundCounts finish_sixteen(Lanes* r, float limit, float* normal, std::uint8_t* open) {
  float* const p = reinterpret_cast<float*>(r);
  const __m512 r0 = _mm512_loadu_ps(p), r1 = _mm512_loadu_ps(p + 16), r2 = _mm512_loadu_ps(p + 32),
               r3 = _mm512_loadu_ps(p + 48);
  for (std::size_t i = 0; i < 64; i += 16) _mm512_storeu_ps(p + i, _mm512_setzero_ps());
  // xy: x of the 8 records of two registers, then their y; zk likewise.
  const __m512i xy_lanes = _mm512_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28, 1, 5, 9, 13, 17, 21, 25, 29);
  const __m512i zk_lanes = _mm512_setr_epi32(2, 6, 10, 14, 18, 22, 26, 30, 3, 7, 11, 15, 19, 23, 27, 31);
  const __m512 xy_low = _mm512_permutex2var_ps(r0, xy_lanes, r1), xy_high = _mm512_permutex2var_ps(r2, xy_lanes, r3);
  const __m512 zk_low = _mm512_permutex2var_ps(r0, zk_lanes, r1), zk_high = _mm512_permutex2var_ps(r2, zk_lanes, r3);
  const __m512 x = __builtin_shufflevector(xy_low, xy_high, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
  const __m512 y =
      __builtin_shufflevector(xy_low, xy_high, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
  const __m512 z = __builtin_shufflevector(zk_low, zk_high, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
  const __m512 k =
      __builtin_shufflevector(zk_low, zk_high, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
  // The zero-masked square root with every lane kept: GCC 12's _mm512_sqrt_ps reads an
  // "undefined" register its own -Wmaybe-uninitialized then reports.
  const __m512 sum_length = _mm512_maskz_sqrt_ps(__mmask16(0xffff), x * x + y * y + z * z);
  const __m512 ones = _mm512_set1_ps(1.0f);
  const __mmask16 none = _mm512_cmp_ps_mask(k, _mm512_setzero_ps(), _CMP_EQ_OQ);
  const __mmask16 decided = _mm512_cmp_ps_mask(k, _mm512_set1_ps(float(max_bounded_corners)), _CMP_LE_OQ) &
                            _mm512_cmp_ps_mask(sum_length, _mm512_set1_ps(limit) * k, _CMP_GT_OQ);
  const __mmask16 open_mask = __mmask16(~decided & ~none);
  const __m512 factor = _mm512_mask_div_ps(_mm512_maskz_mov_ps(open_mask, ones), decided, ones, sum_length);
  const __m512 nx = x * factor, ny = y * factor, nz = z * factor;
  for (std::size_t b = 0; b < 3; ++b) {
    const __m512 xy = _mm512_permutex2var_ps(nx, _mm512_loadu_si512(interleave.pick[b]), ny);
    _mm512_storeu_ps(normal + 16 * b, _mm512_permutex2var_ps(xy, _mm512_loadu_si512(interleave.place[b]), nz));
  }
  _mm_storeu_si128(reinterpret_cast<__m128i*>(open), _mm_maskz_mov_epi8(open_mask, _mm_set1_epi8(1)));
  return {std::size_t(__builtin_popcount(none)), std::size_t(__builtin_popcount(open_mask))};
}
#endif

// out and undecided for the range from its records, with the bound's limit = bound_factor * L,
// each record zeroed once read: sixteen records at a time where AVX-512 is compiled in, then
// four, the rest (and every record without SSE2) through store_bounded.
BoundCounts finish_range(const RangeTarget& target, float limit, Vec3* out, std::uint8_t* undecided) {
  Lanes* const records = target.records;
  const std::size_t count = target.end - target.first;
  float* normal = &out[target.first].x;
  std::uint8_t* open = undecided + target.first;
  BoundCounts counts;
  std::size_t n = 0;
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VL__)
  for (; n + 16 <= count; n += 16) {
    const BoundCounts sixteen = finish_sixteen(records + n, limit, normal + 3 * n, open + n);
    counts.empty += sixteen.empty, counts.undecided += sixteen.undecided;
  }
#endif
#if defined(__SSE2__)
  for (; n + 4 <= count; n += 4) {
    const BoundCounts four = finish_four(records + n, limit, normal + 3 * n, open + n);
    counts.empty += four.empty, counts.undecided += four.undecided;
  }
#endif
  for (; n < count; ++n) {
    const Lanes r = records[n];
    records[n] = Lanes{};
    const BoundStep step = store_bounded(r[0], r[1], r[2], std::uint32_t(r[3]), limit, normal + 3 * n, open + n);
    counts.empty += step.none, counts.undecided += step.open;
  }
  return counts;
}

// Sums the terms of the corners in the range into its records (zero when it starts), then
// finishes it, leaving them zero again.
// listed: the range's RangeFaces list, or null (then shared blocks are rescanned).
// KeepsExtent (area weighting only): result.used is the box of the positions its faces read.
template <Weighting W, bool KeepsExtent>
RangeResult sum_range(const MeshView& mesh, const BlockBounds& bounds, float scale, const RangeTarget& target,
                      const std::span<const FaceSpan>* listed, Vec3* out, std::uint8_t* undecided) {
  RangeResult result;
  const std::uint32_t last = std::uint32_t(mesh.vertex_count() - 1);
  const std::size_t faces = mesh.face_count();
  const bool owns_all = target.first == 0 && target.end == mesh.vertex_count();
  Lanes squares_max{};
  Extent extent;
  float largest = 0;
  TriangleBatch batch;
  const FaceSpan* next_listed = listed ? listed->data() : nullptr;
  for (std::size_t b = 0; b < bounds.block_count(); ++b) {
    if (!block_touches(bounds, b, target.first, target.end)) continue;
    const std::size_t face_begin = b * faces_per_block, face_end = std::min(faces, face_begin + faces_per_block);
    const bool inside = owns_all || block_inside(bounds, b, target.first, target.end);
    const bool guarded = bounds.max_vertex[b] == last;
    if (!inside && listed) {  // the block's listed faces: those with a corner in the range
      const FaceSpan* const stop =
          std::partition_point(next_listed, listed->data() + listed->size(),
                               [face_end](const FaceSpan& span) { return span.begin < face_end; });
      const std::span<const FaceSpan> block_faces(next_listed, stop);
      next_listed = stop;
      if constexpr (W != Weighting::Area)
        add_batched_listed<W>(mesh, block_faces, guarded, scale, target, batch, largest, result.degenerate);
      else if (guarded)
        add_area_terms<true, KeepsExtent>(mesh, listed_walk(mesh, block_faces), scale, target, squares_max,
                                          result.degenerate, extent);
      else
        add_area_terms<false, KeepsExtent>(mesh, listed_walk(mesh, block_faces), scale, target, squares_max,
                                           result.degenerate, extent);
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
      add_area_terms<true, KeepsExtent>(mesh, block_walk<false>(mesh, face_begin, face_end, target), scale, target,
                                        squares_max, result.degenerate, extent);
    else if (inside)
      add_area_terms<false, KeepsExtent>(mesh, block_walk<true>(mesh, face_begin, face_end, target), scale, target,
                                         squares_max, result.degenerate, extent);
    else
      add_area_terms<false, KeepsExtent>(mesh, block_walk<false>(mesh, face_begin, face_end, target), scale, target,
                                         squares_max, result.degenerate, extent);
  }
  if constexpr (W == Weighting::Area) largest = longest_area_term(squares_max);
  if constexpr (KeepsExtent)
    for (int i = 0; i < 3; ++i) result.used.lo[i] = extent.lo[i], result.used.hi[i] = extent.hi[i];
  result.bound = finish_range(target, bound_factor * largest, out, undecided);
  return result;
}

}  // namespace

BoundedSums record_sums_by_bound(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> out, std::uint8_t* undecided, const RangeFaces* listed,
                                 PositionBox* used) {
  BoundedSums sums;
  std::mutex mutex;
  const VertexPartition partition = vertex_partition(mesh.vertex_count(), mesh.face_count(), bounds);
  // Lists made for another partition (a Topology first used on another thread count) are not used.
  if (listed && !(listed->partition == partition)) listed = nullptr;
  for_partition(partition, [&](std::size_t range, std::uint32_t first, std::uint32_t end) {
    if (first == end) return;
    LargeBuffer<Lanes> records = make_zeroed_buffer<Lanes>(end - first);
    const RangeTarget target{records.get(), first, end};
    const std::span<const FaceSpan> faces = listed ? listed->of(range) : std::span<const FaceSpan>();
    const std::span<const FaceSpan>* range_faces = listed ? &faces : nullptr;
    const RangeResult r = dispatch(weighting, [&]<Weighting W>() {
      if constexpr (W == Weighting::Area)
        if (used) return sum_range<W, true>(mesh, bounds, scale, target, range_faces, out.data(), undecided);
      return sum_range<W, false>(mesh, bounds, scale, target, range_faces, out.data(), undecided);
    });
    restored_zero(records);  // finish_range zeroed every record it read
    std::lock_guard lock(mutex);
    if (used) used->join(r.used);
    sums.degenerate_faces += r.degenerate;
    sums.bound.empty += r.bound.empty;
    sums.bound.undecided += r.bound.undecided;
  });
  return sums;
}

}  // namespace nk::detail

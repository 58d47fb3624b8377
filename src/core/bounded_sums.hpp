// Internal to src/core: the cancellation test decided by a bound, without each vertex's sum of
// term lengths (docs/normals.md, The cancellation test without length sums).
//
// The test compares |sum of v's terms| with 1e-4 times the sum of their lengths. When v has k
// terms and no term of the mesh is longer than L, the k lengths sum in float to less than 2 k L
// (recursive summation of k nonnegative terms rounds up by at most (1 + 2^-24)^k, k <= 2^20), so
// a vertex with |sum| > 2 * 1e-4 * k * L cannot be cancelled, and gets sum / |sum| as it would
// with the exact sum. The scatter then only needs L and k: one read-modify-write per corner
// fewer than the lengths, and no square root per face for area weighting. The vertices the bound
// leaves undecided -- cancelled ones, and those whose terms are about 5000 times shorter than
// the mesh's longest -- take the exact decision from their exact length sums, which the callers
// compute as the scatter would (same term function, same face order), so the result is bitwise
// the same. Vertex normals from scratch (vertex_normals.cpp) count k in the scatter; a Topology
// knows it (topology_vertex_normals.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "corner_terms.hpp"
#include "vertex_sums.hpp"

namespace nk::detail {

// Term counts for which k lengths of at most L are sure to sum to less than 2 k L in float.
inline constexpr std::uint32_t max_bounded_corners = std::uint32_t(1) << 20;
// A vertex is decided without its exact length sum when |sum| > bound_factor * k * L.
inline constexpr float bound_factor = 2 * cancellation_threshold;
// More undecided vertices than one in undecided_share: the callers redo the sums with their
// lengths instead, which costs less than that many exact sums.
inline constexpr std::size_t undecided_share = 4;

struct BoundCounts {
  std::size_t empty = 0;      // vertices with k = 0: their sums stay zero
  std::size_t undecided = 0;  // flagged in `undecided`, their sums left as they are
};

// The bound on one vertex whose k = count terms sum to (x, y, z), with limit = bound_factor * L:
// the sum is multiplied by `factor` -- 1 / |sum| when decided, 1 when left open for the exact
// decision, 0 when it has no terms (`none`).
struct BoundStep {
  float factor;
  std::uint32_t none, open;  // 0 or 1; 32-bit like the float lanes of the loops using it
};
inline BoundStep bound_step(float x, float y, float z, std::uint32_t count, float limit) {
  const float sum_length = std::sqrt(x * x + y * y + z * z);
  const bool none = count == 0;
  const bool decided = (count <= max_bounded_corners) & (sum_length > limit * float(count));
  const float kept = none ? 0.0f : 1.0f;
  return {decided ? 1.0f / sum_length : kept, none, std::uint32_t(!decided & !none)};
}

// bound_step, with the sum scaled by its factor into normal[0..2] and the open flag into *open:
// the body of the bound's loops (normalise_by_bound, record_sums.cpp's finish_range).
inline BoundStep store_bounded(float x, float y, float z, std::uint32_t count, float limit, float* normal,
                               std::uint8_t* open) {
  const BoundStep step = bound_step(x, y, z, count, limit);
  normal[0] = x * step.factor;
  normal[1] = y * step.factor;
  normal[2] = z * step.factor;
  *open = std::uint8_t(step.open);
  return step;
}

// How normalise_by_bound reads k: terms[n], or terms[n + 1] - terms[n] from a Topology's offsets.
enum class TermCounts { counts, offsets };

// Normalises each sums[n] the bound decides (k from `terms` as C says; `largest` is L), leaves
// zero the sums of vertices with no terms, and flags the rest in undecided[n], their sums kept
// for the exact decision. Branch-free on plain floats and restrict pointers (a byte store could
// otherwise alias anything), like finish_vertex_normals, so that the loop vectorises.
template <TermCounts C>
BoundCounts normalise_by_bound(std::span<Vec3> sums, float largest, const std::uint32_t* terms,
                               std::uint8_t* undecided) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, sums.size(), 1 << 14), BoundCounts{},
      [&](const tbb::blocked_range<std::size_t>& range, BoundCounts c) {
        float* __restrict sum = &sums[0].x;
        std::uint8_t* __restrict open = undecided;
        const std::uint32_t* __restrict k = terms;
        const float limit = bound_factor * largest;
        const std::size_t end = range.end();  // the byte stores below could alias range
        std::uint32_t empty = 0, undecided_here = 0;
        for (std::size_t n = range.begin(); n < end; ++n) {
          const std::uint32_t count = C == TermCounts::counts ? k[n] : k[n + 1] - k[n];
          const float x = sum[3 * n], y = sum[3 * n + 1], z = sum[3 * n + 2];
          const BoundStep step = store_bounded(x, y, z, count, limit, sum + 3 * n, open + n);
          empty += step.none;
          undecided_here += step.open;
        }
        c.empty += empty, c.undecided += undecided_here;
        return c;
      },
      [](BoundCounts a, const BoundCounts& b) {
        return BoundCounts{a.empty + b.empty, a.undecided + b.undecided};
      });
}

// The exact decision (finish_vertex_normals') for each vertex flagged in `undecided`, from
// total(n, weights), its exact length sum (weights: scratch for face_terms, one per thread): its
// sum normalised, or it counted isolated or cancelled in `diagnostics`, the cancelled ones then
// given the normal of their largest face in `summed`, the mesh the sums are numbered as.
template <typename Total>
void decide_undecided(const MeshView& summed, Weighting weighting, float scale, std::span<Vec3> sums,
                      const std::uint8_t* undecided, const Total& total, Diagnostics& diagnostics) {
  const std::size_t count = sums.size();
  std::vector<std::uint8_t> cancelled(count, 0);
  struct Exact {
    std::size_t isolated = 0, cancelled = 0;
    std::vector<float> weights;
  };
  tbb::enumerable_thread_specific<Exact> exact;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    Exact& e = exact.local();
    for (std::size_t n = r.begin(); n < r.end(); ++n) {
      if (!undecided[n]) continue;
      const Vec3 sum = sums[n];
      const SumDecision d = decide_sum(std::sqrt(sum.x * sum.x + sum.y * sum.y + sum.z * sum.z), total(n, e.weights));
      sums[n] = sum * d.factor;
      e.isolated += d.isolated;
      e.cancelled += d.cancelled;
      cancelled[n] = d.cancelled != 0;
    }
  });
  std::size_t cancelled_count = 0;
  for (const Exact& e : exact) {
    diagnostics.isolated_vertices += e.isolated;
    diagnostics.cancelled_vertices += e.cancelled;
    cancelled_count += e.cancelled;
  }
  if (cancelled_count != 0) fall_back_to_largest_face(summed, weighting, scale, sums, cancelled);
}

}  // namespace nk::detail

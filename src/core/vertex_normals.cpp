// Vertex normals: normalise(sum over the vertex's corners of w(c) * n(face(c))).
//
// Scatter, partitioned by vertex: each task owns a contiguous range of vertices and walks the
// faces, in face order, of the blocks that touch its range, adding the terms of the corners it
// owns. Every vertex therefore sums its terms in ascending face order whatever the partition,
// so 1, 2 and N threads give bitwise-identical results, with no atomics and no per-thread
// copies of the output. A face whose corners fall in two ranges is evaluated by both tasks.
// For the cancellation test each vertex's terms are counted, not their lengths summed
// (bounded_sums.hpp, normals_with_counts below): on a triangle mesh by the 16-byte record sums of
// record_sums.cpp, on a polygon mesh by the scatter here. The scatter here also makes the sums
// with lengths (the reference, and the rare redo), triangle terms 64 faces at a time in SIMD
// (triangle_batch.hpp) for the weightings where that pays, one face at a time for Area and
// Uniform.
#include <cassert>
#include <cmath>
#include <mutex>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "bounded_sums.hpp"
#include "corner_terms.hpp"
#include "normalkit/error.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/topology.hpp"
#include "normalkit/weld.hpp"
#include "record_sums.hpp"
#include "touching_faces.hpp"
#include "triangle_batch.hpp"
#include "vertex_order.hpp"
#include "vertex_sums.hpp"

namespace nk::detail {
namespace {

// What the scatter keeps beside each vertex's sum, for the cancellation test (docs/normals.md):
// the sum of its terms' lengths (`lengths`), or only the largest length of any term (the bound
// of bounded_sums.hpp), with the number of terms per vertex (`counts`) when the caller does not
// know them already as a Topology does.
enum class Tally { lengths, largest, counts };

struct SumTarget {
  Vec3* sums;
  float* magnitudes;      // Tally::lengths
  std::uint32_t* counts;  // Tally::counts
  float largest = 0;      // Tally::largest and Tally::counts

  template <Tally T>
  void add(std::uint32_t v, const Vec3& direction, float direction_length, float weight) {
    sums[v] += direction * weight;
    const float magnitude = direction_length * weight;
    if constexpr (T == Tally::lengths) {
      magnitudes[v] += magnitude;
    } else {
      largest = std::max(largest, magnitude);
      if constexpr (T == Tally::counts) ++counts[v];
    }
  }
};

// Adds one triangle's terms, with their lengths, to the corners in [first, end) (all of them
// when `all`).
inline void add_triangle(const std::uint32_t* v, const Vec3& direction, float direction_length, const float* weight,
                         bool all, std::uint32_t first, std::uint32_t end, SumTarget& target) {
  for (int k = 0; k < 3; ++k) {
    if (!all && !(v[k] >= first && v[k] < end)) continue;
    target.add<Tally::lengths>(v[k], direction, direction_length, weight[k]);
  }
}

// Faces [face_begin, face_end) of one block, one face at a time (Area, Uniform).
template <Weighting W>
void accumulate_block_scalar(const Vec3* positions, const std::uint32_t* indices, std::size_t face_begin,
                             std::size_t face_end, bool inside, float scale, std::uint32_t first, std::uint32_t end,
                             SumTarget& shared_target, std::size_t& degenerate) {
  SumTarget target = shared_target;  // a local copy stays in registers: stores to sums cannot alias it
  for_touching_faces(indices, face_begin, face_end, inside, first, end, [&](const std::uint32_t* v) {
    FaceTerms<3> terms;
    if (!triangle_terms<W>(positions[v[0]], positions[v[1]], positions[v[2]], scale, terms)) {
      if (v[0] >= first && v[0] < end) ++degenerate;  // counted once, by the owner of corner 0
      return;
    }
    add_triangle(v, terms.direction, terms.direction_length, terms.weight, inside, first, end, target);
  });
}

// The same through TriangleBatch, 64 faces at a time (every other weighting).
template <Weighting W>
void accumulate_block_batched(const Vec3* positions, const std::uint32_t* indices, std::size_t face_begin,
                              std::size_t face_end, bool inside, float scale, std::uint32_t first, std::uint32_t end,
                              SumTarget& shared_target, std::size_t& degenerate) {
  SumTarget target = shared_target;  // as in accumulate_block_scalar
  TriangleBatch batch;
  for (std::size_t f0 = face_begin; f0 < face_end; f0 += TriangleBatch::capacity) {
    const std::size_t count = std::min(TriangleBatch::capacity, face_end - f0);
    if (!inside && !group_touches(indices, f0, f0 + count, first, end)) continue;
    batch.load(positions, indices + 3 * f0, count);
    batch.compute<W>(count, scale);
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint32_t* v = indices + 3 * (f0 + i);
      if (!inside && !touches(v, first, end)) continue;
      if (!(batch.length[i] > 0)) {
        if (v[0] >= first && v[0] < end) ++degenerate;
        continue;
      }
      const float weight[3] = {batch.w0[i], batch.w1[i], batch.w2[i]};
      add_triangle(v, batch.direction(i), batch.length[i], weight, inside, first, end, target);
    }
  }
}

template <Weighting W>
void accumulate_triangles(const MeshView& mesh, const BlockBounds& bounds, float scale, SumTarget& target,
                          std::uint32_t first, std::uint32_t end, std::size_t& degenerate) {
  const std::size_t faces = mesh.face_count();
  const bool owns_all = first == 0 && end == mesh.vertex_count();
  for (std::size_t b = 0; b < bounds.block_count(); ++b) {
    if (!block_touches(bounds, b, first, end)) continue;
    const std::size_t face_begin = b * faces_per_block, face_end = std::min(faces, face_begin + faces_per_block);
    const bool inside = owns_all || block_inside(bounds, b, first, end);
    if constexpr (batch_pays<W>) {
      accumulate_block_batched<W>(mesh.positions.data(), mesh.indices.data(), face_begin, face_end, inside, scale,
                                  first, end, target, degenerate);
    } else {
      accumulate_block_scalar<W>(mesh.positions.data(), mesh.indices.data(), face_begin, face_end, inside, scale, first,
                                 end, target, degenerate);
    }
  }
}

// For each face of the blocks that reach into [first, end) with a corner in that range for which
// wanted(v) holds, in face order: its terms from face_terms (the one term function of every
// path), then visit(corner, size, direction, direction_length, weights), or degenerate(corner)
// when it has none. The polygon scatter and the exact length sums of normals_with_counts.
template <typename Wanted, typename Degenerate, typename Visit>
void for_face_terms(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                    std::uint32_t first, std::uint32_t end, const Wanted& wanted, const Degenerate& degenerate,
                    const Visit& visit) {
  const std::size_t faces = mesh.face_count();
  std::vector<float> weights;
  for (std::size_t b = 0; b < bounds.block_count(); ++b) {
    if (!block_touches(bounds, b, first, end)) continue;
    const std::size_t face_end = std::min(faces, (b + 1) * faces_per_block);
    for (std::size_t f = b * faces_per_block; f < face_end; ++f) {
      const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
      const std::uint32_t* corner = mesh.indices.data() + begin;
      bool touches = false;
      for (std::size_t k = 0; k < size; ++k) touches |= corner[k] >= first && corner[k] < end && wanted(corner[k]);
      if (!touches) continue;
      auto position = [&](std::size_t k) { return mesh.positions[corner[k]]; };
      weights.resize(size);
      Vec3 direction;
      float direction_length = 0;
      if (!face_terms(weighting, size, position, scale, direction, direction_length, weights.data())) {
        degenerate(corner);
        continue;
      }
      visit(corner, size, direction, direction_length, weights.data());
    }
  }
}

void accumulate_polygons(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                         SumTarget& target, std::uint32_t first, std::uint32_t end, std::size_t& degenerate) {
  auto any = [](std::uint32_t) { return true; };
  auto count_degenerate = [&](const std::uint32_t* corner) {
    if (corner[0] >= first && corner[0] < end) ++degenerate;
  };
  for_face_terms(mesh, bounds, weighting, scale, first, end, any, count_degenerate,
                 [&](const std::uint32_t* corner, std::size_t size, const Vec3& direction, float direction_length,
                     const float* weights) {
                   for (std::size_t k = 0; k < size; ++k) {
                     if (!(corner[k] >= first && corner[k] < end)) continue;
                     if (target.magnitudes)
                       target.add<Tally::lengths>(corner[k], direction, direction_length, weights[k]);
                     else if (target.counts)
                       target.add<Tally::counts>(corner[k], direction, direction_length, weights[k]);
                     else
                       target.add<Tally::largest>(corner[k], direction, direction_length, weights[k]);
                   }
                 });
}

}  // namespace

SumResult accumulate_vertex_sums(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> sums, std::span<float> magnitudes, std::span<std::uint32_t> counts) {
  SumResult result;
  std::mutex mutex;
  const Tally tally = !magnitudes.empty() ? Tally::lengths : !counts.empty() ? Tally::counts : Tally::largest;
  for_vertex_ranges(mesh.vertex_count(), mesh.face_count(), bounds, [&](std::uint32_t first, std::uint32_t end) {
    // Each task clears its own range: in parallel, and the first touch of fresh pages happens
    // on the thread that then uses them.
    std::fill(sums.begin() + first, sums.begin() + end, Vec3{});
    if (tally == Tally::lengths) std::fill(magnitudes.begin() + first, magnitudes.begin() + end, 0.0f);
    if (tally == Tally::counts) std::fill(counts.begin() + first, counts.begin() + end, 0u);
    SumTarget target{sums.data(), tally == Tally::lengths ? magnitudes.data() : nullptr,
                     tally == Tally::counts ? counts.data() : nullptr};
    std::size_t degenerate = 0;
    // Triangle meshes have a scatter of their own for the sums with lengths; their counted and
    // bounded sums are record_sums_by_bound's (record_sums.hpp), so here they would only come
    // from a new caller, and take the polygon walk, which gives the same bits.
    if (mesh.triangles_only() && tally == Tally::lengths) {
      dispatch(weighting,
               [&]<Weighting W>() { accumulate_triangles<W>(mesh, bounds, scale, target, first, end, degenerate); });
    } else {
      accumulate_polygons(mesh, bounds, weighting, scale, target, first, end, degenerate);
    }
    std::lock_guard lock(mutex);
    result.degenerate_faces += degenerate;
    result.largest_term = std::max(result.largest_term, target.largest);
  });
  return result;
}

// The normal of the face with the largest weight at each cancelled vertex (first in face order
// on ties). Rare, so a plain sequential pass.
void fall_back_to_largest_face(const MeshView& mesh, Weighting weighting, float scale, std::span<Vec3> out,
                               const std::vector<std::uint8_t>& cancelled) {
  std::vector<float> best(out.size(), -1.0f);
  std::vector<float> weights;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
    const std::uint32_t* corner = mesh.indices.data() + begin;
    bool wanted = false;
    for (std::size_t k = 0; k < size; ++k) wanted |= cancelled[corner[k]] != 0;
    if (!wanted) continue;
    auto position = [&](std::size_t k) { return mesh.positions[corner[k]]; };
    weights.resize(size);
    Vec3 direction;
    float direction_length = 0;
    if (!polygon_terms(weighting, size, position, scale, direction, direction_length, weights.data())) continue;
    const Vec3 unit = direction * (1.0f / direction_length);
    for (std::size_t k = 0; k < size; ++k) {
      const std::uint32_t v = corner[k];
      const float magnitude = direction_length * weights[k];
      if (cancelled[v] && magnitude > best[v]) best[v] = magnitude, out[v] = unit;
    }
  }
}

void finish_vertex_normals(const MeshView& mesh, Weighting weighting, float scale, std::span<Vec3> sums,
                           std::span<const float> magnitudes, Diagnostics& diagnostics) {
  struct Counts {
    std::size_t isolated = 0, cancelled = 0;
  };
  std::vector<std::uint8_t> cancelled_flags;
  const Counts counts = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, sums.size(), 1 << 14), Counts{},
      [&](const tbb::blocked_range<std::size_t>& range, Counts c) {
        // Branch-free and on plain floats, so that the loop vectorises.
        float* __restrict sum = &sums[0].x;
        const float* __restrict magnitude = magnitudes.data();
        std::uint32_t isolated = 0, cancelled = 0;  // 32-bit, like the float lanes
        for (std::size_t v = range.begin(); v < range.end(); ++v) {
          const float total = magnitude[v];
          const float x = sum[3 * v], y = sum[3 * v + 1], z = sum[3 * v + 2];
          const float sum_length = std::sqrt(x * x + y * y + z * z);
          const SumDecision d = decide_sum(sum_length, total);  // sums are finite
          sum[3 * v] = x * d.factor;
          sum[3 * v + 1] = y * d.factor;
          sum[3 * v + 2] = z * d.factor;
          isolated += d.isolated;
          cancelled += d.cancelled;
        }
        c.isolated += isolated, c.cancelled += cancelled;
        return c;
      },
      [](Counts a, const Counts& b) {
        return Counts{a.isolated + b.isolated, a.cancelled + b.cancelled};
      });
  diagnostics.isolated_vertices = counts.isolated;
  diagnostics.cancelled_vertices = counts.cancelled;
  if (counts.cancelled == 0) return;
  cancelled_flags.assign(sums.size(), 0);
  for (std::size_t v = 0; v < sums.size(); ++v) cancelled_flags[v] = magnitudes[v] > 0 && sums[v] == Vec3{};
  fall_back_to_largest_face(mesh, weighting, scale, sums, cancelled_flags);
}

void enforce_strict(const NormalOptions& options, const Diagnostics& d) {
  if (!options.strict || d.total() == 0) return;
  throw Error("strict: " + std::to_string(d.degenerate_faces) + " degenerate faces, " +
              std::to_string(d.isolated_vertices) + " isolated vertices, " + std::to_string(d.cancelled_vertices) +
              " vertices whose normal sum cancels");
}

Diagnostics normals_with_lengths(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                 std::span<Vec3> out) {
  Diagnostics diagnostics;
  // Not initialised: accumulate_vertex_sums clears it in parallel.
  const LargeBuffer<float> magnitudes = make_large_buffer<float>(out.size());
  const std::span<float> magnitude_span(magnitudes.get(), out.size());
  diagnostics.degenerate_faces =
      accumulate_vertex_sums(mesh, bounds, weighting, scale, out, magnitude_span).degenerate_faces;
  finish_vertex_normals(mesh, weighting, scale, out, magnitude_span, diagnostics);
  return diagnostics;
}

namespace {

// magnitudes[v] = the sum of v's term lengths, for each v flagged in `wanted`, as the scatter
// with lengths adds them (same term function, ascending face order); other entries untouched.
void exact_lengths(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                   const std::uint8_t* wanted, float* magnitudes) {
  for_vertex_ranges(mesh.vertex_count(), mesh.face_count(), bounds, [&](std::uint32_t first, std::uint32_t end) {
    for (std::uint32_t v = first; v < end; ++v)
      if (wanted[v]) magnitudes[v] = 0;
    auto flagged = [wanted](std::uint32_t v) { return wanted[v] != 0; };
    for_face_terms(
        mesh, bounds, weighting, scale, first, end, flagged, [](const std::uint32_t*) {},
        [&](const std::uint32_t* corner, std::size_t size, const Vec3&, float direction_length, const float* weights) {
          for (std::size_t k = 0; k < size; ++k)
            if (corner[k] >= first && corner[k] < end && wanted[corner[k]])
              magnitudes[corner[k]] += direction_length * weights[k];
        });
  });
}

}  // namespace

BoundedSums sums_by_bound(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                          std::span<Vec3> out, std::uint8_t* undecided, const std::uint32_t* corner_offsets,
                          const RangeFaces* listed, PositionBox* used) {
  if (mesh.triangles_only()) return record_sums_by_bound(mesh, bounds, weighting, scale, out, undecided, listed, used);
  assert(!used);
  if (corner_offsets) {
    const SumResult sums = accumulate_vertex_sums(mesh, bounds, weighting, scale, out, {});
    return {sums.degenerate_faces,
            normalise_by_bound<TermCounts::offsets>(out, sums.largest_term, corner_offsets, undecided)};
  }
  const std::size_t vertices = out.size();
  const LargeBuffer<std::uint32_t> counts = make_large_buffer<std::uint32_t>(vertices);
  const SumResult sums = accumulate_vertex_sums(mesh, bounds, weighting, scale, out, {}, {counts.get(), vertices});
  return {sums.degenerate_faces,
          normalise_by_bound<TermCounts::counts>(out, sums.largest_term, counts.get(), undecided)};
}

// From scratch, the sum of term lengths per vertex costs a floating-point read-modify-write per
// corner and, for area weighting, a square root per face; an integer count of the terms lets the
// bound of bounded_sums.hpp decide almost every vertex instead (measured in docs/normals.md, The
// cancellation test without length sums).
Diagnostics normals_with_counts(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                                std::span<Vec3> out, BoundReport* report) {
  const std::size_t vertices = out.size();
  Diagnostics diagnostics;
  const LargeBuffer<std::uint8_t> undecided = make_large_buffer<std::uint8_t>(vertices);
  const BoundedSums sums = sums_by_bound(mesh, bounds, weighting, scale, out, undecided.get());
  diagnostics.degenerate_faces = sums.degenerate_faces;
  const BoundCounts bound = sums.bound;
  if (report) report->undecided = bound.undecided;
  if (bound.undecided > vertices / undecided_share) {
    if (report) report->redone = true;
    return normals_with_lengths(mesh, bounds, weighting, scale, out);
  }
  diagnostics.isolated_vertices = bound.empty;  // no term: their sums stayed zero
  if (bound.undecided == 0) return diagnostics;
  const LargeBuffer<float> magnitudes = make_large_buffer<float>(vertices);
  exact_lengths(mesh, bounds, weighting, scale, undecided.get(), magnitudes.get());
  const float* totals = magnitudes.get();
  decide_undecided(
      mesh, weighting, scale, out, undecided.get(), [totals](std::size_t n, std::vector<float>&) { return totals[n]; },
      diagnostics);
  return diagnostics;
}

Diagnostics normals_on_renumbered_copy(const MeshView& mesh, std::span<const std::uint32_t> new_to_old,
                                       std::span<const std::uint32_t> indices, const BlockBounds& bounds,
                                       std::span<Vec3> out, const OrderedNormals& compute) {
  const std::size_t vertices = mesh.vertex_count();
  const LargeBuffer<Vec3> positions = make_large_buffer<Vec3>(vertices);
  const LargeBuffer<Vec3> normals = make_large_buffer<Vec3>(vertices);
  const tbb::blocked_range<std::size_t> all(0, vertices, 1 << 14);
  tbb::parallel_for(all, [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t n = range.begin(); n < range.end(); ++n) positions[n] = mesh.positions[new_to_old[n]];
  });
  const MeshView renumbered{{positions.get(), vertices}, indices, mesh.face_offsets};
  const Diagnostics diagnostics = compute(renumbered, bounds, {normals.get(), vertices});
  tbb::parallel_for(all, [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t n = range.begin(); n < range.end(); ++n) out[new_to_old[n]] = normals[n];
  });
  return diagnostics;
}

}  // namespace nk::detail

namespace nk {
namespace {

Diagnostics compute(const MeshView& mesh, const detail::BlockBounds& bounds, float scale, std::span<Vec3> out,
                    const NormalOptions& options) {
  auto in_given_order = [&](const MeshView& m, const detail::BlockBounds& b, std::span<Vec3> o) {
    return detail::normals_with_counts(m, b, options.weighting, scale, o);
  };
  if (!detail::visits_vertices_poorly(mesh)) return in_given_order(mesh, bounds, out);
  const std::size_t vertices = mesh.vertex_count(), corners = mesh.indices.size();
  const LargeBuffer<std::uint32_t> new_to_old = make_large_buffer<std::uint32_t>(vertices);
  const LargeBuffer<std::uint32_t> indices = make_large_buffer<std::uint32_t>(corners);
  detail::first_use_order(mesh.indices, vertices, {new_to_old.get(), vertices}, {indices.get(), corners});
  const std::span<const std::uint32_t> renumbered(indices.get(), corners);
  return detail::normals_on_renumbered_copy(mesh, {new_to_old.get(), vertices}, renumbered,
                                            detail::check_indices({mesh.positions, renumbered, mesh.face_offsets}), out,
                                            in_given_order);
}

}  // namespace

Diagnostics vertex_normals(const MeshView& mesh, std::span<Vec3> out, const NormalOptions& options) {
  const float scale = detail::check_positions(mesh.positions);
  detail::check_faces(mesh);
  const detail::BlockBounds bounds = detail::check_indices(mesh);
  detail::check_output_size(out.size(), mesh.vertex_count(), "vertices");
  Diagnostics diagnostics;
  if (!options.weld) {
    diagnostics = compute(mesh, bounds, scale, out, options);
  } else {
    // Adjacency over welded vertices: each corner points at the first vertex with its
    // position; that vertex's normal is then copied to every vertex sharing the position.
    const Weld weld = weld_vertices(mesh.positions);
    std::vector<std::uint32_t> indices(mesh.indices.size());
    for (std::size_t c = 0; c < indices.size(); ++c) indices[c] = weld.representatives[weld.remap[mesh.indices[c]]];
    const MeshView welded{mesh.positions, indices, mesh.face_offsets};
    diagnostics = compute(welded, detail::check_indices(welded), scale, out, options);
    for (std::size_t v = 0; v < out.size(); ++v) out[v] = out[weld.representatives[weld.remap[v]]];
    // Vertices merged into another are not isolated: only count representatives.
    diagnostics.isolated_vertices -= weld.merged();
    diagnostics.welded_vertices = weld.merged();
  }
  detail::enforce_strict(options, diagnostics);
  return diagnostics;
}

std::vector<Vec3> vertex_normals(const MeshView& mesh, const NormalOptions& options) {
  std::vector<Vec3> out(mesh.vertex_count());
  vertex_normals(mesh, out, options);
  return out;
}

}  // namespace nk

// Vertex normals over a Topology: the per-frame path (docs/normals.md, Topology reuse).
//
// The cancellation test of docs/normals.md compares each vertex's |sum of terms| with the sum of
// the terms' lengths, which the from-scratch path adds up per vertex: a fourth
// read-modify-write per corner, and 4 bytes of fresh scratch per vertex on every call. A
// Topology knows how many terms each vertex has (its corner count k), so here the scatter keeps
// only the largest term length L of the mesh. The k lengths are each at most L, and their float
// sum is below 2 k L for k <= 2^20 (recursive summation of k nonnegative terms rounds up by at
// most (1 + 2^-24)^k); so a vertex with |sum| > 2 * 1e-4 * k * L cannot be cancelled, and gets
// sum / |sum| as it would from scratch (a vertex without corners keeps its zero sum: isolated).
// Only the others -- isolated and cancelled vertices, and those whose terms are about 5000
// times shorter than the mesh's longest -- add up their term lengths exactly, over their
// corners in the Topology's lists (ascending corner order, the order the scatter adds them)
// with the scatter's own term function, and take the from-scratch decision. Same terms, same
// order, same decision: the result is bitwise that of nk::vertex_normals. When more than a quarter of the vertices stay
// undecided (a mesh of degenerate faces, or term lengths spread over four orders of magnitude), the sums are redone
// with their magnitudes instead, which costs less than that many exact sums.
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "corner_terms.hpp"
#include "normalkit/error.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/topology.hpp"
#include "vertex_sums.hpp"

namespace nk::detail {
namespace {

// Corner counts for which k lengths of at most L are sure to sum to less than 2 k L in float.
constexpr std::uint32_t max_bounded_corners = std::uint32_t(1) << 20;
// A vertex is decided without its exact length sum when |sum| > bound_factor * k * L.
constexpr float bound_factor = 2 * cancellation_threshold;
// More undecided vertices than one in undecided_share: redo the sums with magnitudes.
constexpr std::size_t undecided_share = 4;

// The sum of the lengths of v's terms, as the scatter sums them (vertex_normals.cpp): over v's
// corners in ascending order, each face's terms from face_terms (corner_terms.hpp).
float exact_magnitude(const Topology& topology, const MeshView& mesh, Weighting weighting, float scale, std::uint32_t v,
                      std::vector<float>& weights) {
  float total = 0;
  for (const std::uint32_t c : topology.corners_of(v)) {
    const std::size_t f = topology.face_of_corner(c);
    const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
    const std::uint32_t* corner = mesh.indices.data() + begin;
    auto position = [&](std::size_t k) { return mesh.positions[corner[k]]; };
    weights.resize(size);
    Vec3 direction;
    float direction_length = 0;
    if (face_terms(weighting, size, position, scale, direction, direction_length, weights.data()))
      total += direction_length * weights[c - begin];
  }
  return total;
}

// Normalises sums (numbered as `summed`, whose vertex n has offsets[n + 1] - offsets[n] corners;
// vertex_of(n) is its Topology vertex) with the bound of the top of this file, and the
// undecided vertices with their exact length sums, as finish_vertex_normals would. Returns
// false, with sums unusable, when too many are undecided.
template <typename VertexOf>
bool finish_with_bound(const Topology& topology, const MeshView& mesh, const MeshView& summed,
                       const std::uint32_t* offsets, const VertexOf& vertex_of, Weighting weighting, float scale,
                       float largest, std::span<Vec3> sums, Diagnostics& diagnostics, BoundReport& report) {
  const std::size_t count = sums.size();
  const LargeBuffer<std::uint8_t> undecided = make_large_buffer<std::uint8_t>(count);
  struct Counts {
    std::size_t unused = 0, undecided = 0;
  };
  // Branch-free on plain floats, like finish_vertex_normals, so that the loop vectorises; an
  // undecided sum is multiplied by 1, i.e. kept for the exact pass.
  const Counts first = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, count, 1 << 14), Counts{},
      [&](const tbb::blocked_range<std::size_t>& range, Counts c) {
        float* __restrict sum = &sums[0].x;
        std::uint8_t* __restrict open = undecided.get();
        const std::uint32_t* __restrict corner_offsets = offsets;
        const float limit = bound_factor * largest;
        const std::size_t end = range.end();  // the byte stores below could alias range
        std::uint32_t unused = 0, undecided_here = 0;
        for (std::size_t n = range.begin(); n < end; ++n) {
          const std::uint32_t corners = corner_offsets[n + 1] - corner_offsets[n];
          const float x = sum[3 * n], y = sum[3 * n + 1], z = sum[3 * n + 2];
          const float sum_length = std::sqrt(x * x + y * y + z * z);
          const bool none = corners == 0;  // no term: the sum stayed zero, so does the normal
          const bool decided = (corners <= max_bounded_corners) & (sum_length > limit * float(corners));
          const float kept = none ? 0.0f : 1.0f;
          const float factor = decided ? 1.0f / sum_length : kept;
          sum[3 * n] = x * factor;
          sum[3 * n + 1] = y * factor;
          sum[3 * n + 2] = z * factor;
          open[n] = !decided & !none;
          unused += none;
          undecided_here += !decided & !none;
        }
        c.unused += unused, c.undecided += undecided_here;
        return c;
      },
      [](Counts a, const Counts& b) {
        return Counts{a.unused + b.unused, a.undecided + b.undecided};
      });
  report.undecided = first.undecided;
  if (first.undecided > count / undecided_share) return false;
  diagnostics.isolated_vertices = first.unused;
  diagnostics.cancelled_vertices = 0;
  if (first.undecided == 0) return true;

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
      const float total = exact_magnitude(topology, mesh, weighting, scale, std::uint32_t(vertex_of(n)), e.weights);
      // finish_vertex_normals' decision.
      const Vec3 sum = sums[n];
      const SumDecision d = decide_sum(std::sqrt(sum.x * sum.x + sum.y * sum.y + sum.z * sum.z), total);
      sums[n] = sum * d.factor;
      e.isolated += d.isolated;
      e.cancelled += d.cancelled;
      cancelled[n] = d.cancelled != 0;
    }
  });
  for (const Exact& e : exact) {
    diagnostics.isolated_vertices += e.isolated;
    diagnostics.cancelled_vertices += e.cancelled;
  }
  if (diagnostics.cancelled_vertices != 0) fall_back_to_largest_face(summed, weighting, scale, sums, cancelled);
  return true;
}

// Vertex normals of the Topology's mesh `mesh` summed over `summed` (the same mesh, or its
// renumbered copy with vertex_of mapping back), into out in summed's numbering.
template <typename VertexOf>
Diagnostics bounded_normals(const Topology& topology, const MeshView& mesh, const MeshView& summed,
                            const BlockBounds& bounds, const std::uint32_t* offsets, const VertexOf& vertex_of,
                            Weighting weighting, float scale, std::span<Vec3> out, BoundReport& report) {
  Diagnostics diagnostics;
  const SumResult sums = accumulate_vertex_sums(summed, bounds, weighting, scale, out, {});
  diagnostics.degenerate_faces = sums.degenerate_faces;
  if (finish_with_bound(topology, mesh, summed, offsets, vertex_of, weighting, scale, sums.largest_term, out,
                        diagnostics, report))
    return diagnostics;
  report.redone = true;
  return normals_in_given_order(summed, bounds, weighting, scale, out);
}

}  // namespace

Diagnostics vertex_normals_of_checked(const Topology& topology, std::span<const Vec3> positions, float scale,
                                      std::span<Vec3> out, const NormalOptions& options, BoundReport* report) {
  BoundReport unreported;
  BoundReport& r = report ? *report : unreported;
  const MeshView mesh = topology.view(positions);
  const Weighting weighting = options.weighting;
  Diagnostics diagnostics;
  if (topology.first_use_order().empty()) {
    const BlockBounds bounds = block_bounds(topology.block_min_vertex(), topology.block_max_vertex());
    auto same = [](std::size_t n) { return n; };
    diagnostics =
        bounded_normals(topology, mesh, mesh, bounds, topology.corner_offsets().data(), same, weighting, scale, out, r);
  } else {
    const std::span<const std::uint32_t> order = topology.first_use_order();
    auto original = [order](std::size_t n) { return std::size_t(order[n]); };
    diagnostics = normals_on_renumbered_copy(
        mesh, order, topology.first_use_indices(),
        block_bounds(topology.first_use_block_min_vertex(), topology.first_use_block_max_vertex()), out,
        [&](const MeshView& summed, const BlockBounds& bounds, std::span<Vec3> o) {
          return bounded_normals(topology, mesh, summed, bounds, topology.first_use_corner_offsets().data(), original,
                                 weighting, scale, o, r);
        });
  }
  if (topology.welded()) {
    const auto canonical = topology.canonical();
    for (std::size_t v = 0; v < out.size(); ++v) out[v] = out[canonical[v]];
    diagnostics.isolated_vertices -= topology.welded_vertices();
    diagnostics.welded_vertices = topology.welded_vertices();
  }
  return diagnostics;
}

}  // namespace nk::detail

namespace nk {

Diagnostics vertex_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                           const NormalOptions& options) {
  detail::check_position_count(positions.size(), topology.vertex_count());
  detail::check_output_size(out.size(), topology.vertex_count(), "vertices");
  Diagnostics diagnostics =
      detail::vertex_normals_of_checked(topology, positions, detail::check_positions(positions), out, options);
  detail::enforce_strict(options, diagnostics);
  return diagnostics;
}

}  // namespace nk

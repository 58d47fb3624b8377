// Vertex normals over a Topology: the per-frame path (docs/normals.md, Topology reuse).
//
// The cancellation test is decided by the bound of bounded_sums.hpp: the scatter keeps only the
// largest term length L, and each vertex's term count k is at most its corner count, which the
// Topology holds. The vertices the bound leaves undecided add up their term lengths exactly, over
// their corners in the Topology's lists (ascending corner order, the order the scatter adds them)
// with the scatter's own term function, and take the from-scratch decision: the result is
// bitwise that of nk::vertex_normals. When more than a quarter of the vertices stay undecided
// (term lengths spread over four orders of magnitude) the sums are redone with their lengths.
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bounded_sums.hpp"
#include "corner_terms.hpp"
#include "normalkit/error.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/topology.hpp"
#include "record_sums.hpp"
#include "vertex_sums.hpp"

namespace nk::detail {
namespace {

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

// The scale of the per-frame positions (per_frame_normals), from the box of the positions the
// sums read (used) and of the vertices no face uses: that box is the box of every position,
// unless one is not finite. Each face with an Inf or NaN among its corners has a vector whose
// components come out Inf, NaN or zero, so it is degenerate or leaves the vertices it adds to
// undecided (their sums are not finite, or the range's longest term is infinite), and then the
// positions are checked as check_positions does. That throws nk::Error for the first bad one,
// with out zeroed: the sums have read it.
float scale_after_sums(const Topology& topology, std::span<const Vec3> positions, PositionBox used,
                       const BoundedSums& sums, std::span<Vec3> out) {
  for (const std::uint32_t v : topology.unused_vertices()) used.add(v, positions[v]);
  if (used.first_bad == PositionBox::none && sums.degenerate_faces == 0 && sums.bound.undecided == 0)
    return box_scale(used);
  try {
    return check_positions(positions);
  } catch (const Error&) {
    std::fill(out.begin(), out.end(), Vec3{});
    throw;
  }
}

enum class Summed { normalised, too_many_undecided, other_scale };

// The sums of `summed` (the Topology's mesh `mesh`, or its renumbered copy with vertex_of(n)
// the Topology vertex of n; its vertex n has offsets[n + 1] - offsets[n] corners) into out,
// normalised by the bound of bounded_sums.hpp, and the undecided vertices with their exact
// length sums, as finish_vertex_normals would. With out unusable when too many are undecided,
// or when the positions are unchecked (checked given: a triangle mesh's, area weighting; it
// receives their scale) and `scale`, a guess, is not theirs.
template <typename VertexOf>
Summed bounded_sums(const Topology& topology, const MeshView& mesh, const MeshView& summed, const BlockBounds& bounds,
                    const std::uint32_t* offsets, const VertexOf& vertex_of, Weighting weighting, float scale,
                    std::span<Vec3> out, Diagnostics& diagnostics, BoundReport& report, float* checked) {
  const std::size_t count = out.size();
  const LargeBuffer<std::uint8_t> undecided = make_large_buffer<std::uint8_t>(count);
  PositionBox used;
  const BoundedSums sums = sums_by_bound(summed, bounds, weighting, scale, out, undecided.get(), offsets,
                                         topology.range_faces(), checked ? &used : nullptr);
  if (checked) {
    *checked = scale_after_sums(topology, summed.positions, used, sums, out);
    if (*checked != scale) return Summed::other_scale;
  }
  diagnostics.degenerate_faces = sums.degenerate_faces;
  const BoundCounts first = sums.bound;
  report.undecided = first.undecided;
  if (first.undecided > count / undecided_share) return Summed::too_many_undecided;
  diagnostics.isolated_vertices = first.empty;
  diagnostics.cancelled_vertices = 0;
  if (first.undecided == 0) return Summed::normalised;

  decide_undecided(
      summed, weighting, scale, out, undecided.get(),
      [&](std::size_t n, std::vector<float>& weights) {
        return exact_magnitude(topology, mesh, weighting, scale, std::uint32_t(vertex_of(n)), weights);
      },
      diagnostics);
  return Summed::normalised;
}

// Vertex normals of the Topology's mesh `mesh` summed over `summed` (the same mesh, or its
// renumbered copy with vertex_of mapping back), into out in summed's numbering; none when the
// positions were unchecked (checked given) and have another scale.
template <typename VertexOf>
std::optional<Diagnostics> bounded_normals(const Topology& topology, const MeshView& mesh, const MeshView& summed,
                                           const BlockBounds& bounds, const std::uint32_t* offsets,
                                           const VertexOf& vertex_of, Weighting weighting, float scale,
                                           std::span<Vec3> out, BoundReport& report, float* checked) {
  Diagnostics diagnostics;
  switch (bounded_sums(topology, mesh, summed, bounds, offsets, vertex_of, weighting, scale, out, diagnostics, report,
                       checked)) {
    case Summed::normalised: return diagnostics;
    case Summed::other_scale: return std::nullopt;
    case Summed::too_many_undecided: break;
  }
  report.redone = true;
  return normals_with_lengths(summed, bounds, weighting, scale, out);
}

// vertex_normals_of_checked, or with checked (for a triangle mesh in the Topology's own
// numbering, area weighting) the positions unchecked, scale a guess, and none when it was wrong
// (*checked then holds their scale).
std::optional<Diagnostics> normals_over(const Topology& topology, std::span<const Vec3> positions, float scale,
                                        std::span<Vec3> out, const NormalOptions& options, BoundReport* report,
                                        float* checked) {
  BoundReport unreported;
  BoundReport& r = report ? *report : unreported;
  const MeshView mesh = topology.view(positions);
  const Weighting weighting = options.weighting;
  std::optional<Diagnostics> diagnostics;
  if (topology.first_use_order().empty()) {
    const BlockBounds bounds = block_bounds(topology);
    auto same = [](std::size_t n) { return n; };
    diagnostics = bounded_normals(topology, mesh, mesh, bounds, topology.corner_offsets().data(), same, weighting,
                                  scale, out, r, checked);
    if (!diagnostics) return std::nullopt;
  } else {
    const std::span<const std::uint32_t> order = topology.first_use_order();
    auto original = [order](std::size_t n) { return std::size_t(order[n]); };
    diagnostics = normals_on_renumbered_copy(
        mesh, order, topology.first_use_indices(), first_use_block_bounds(topology), out,
        [&](const MeshView& summed, const BlockBounds& bounds, std::span<Vec3> o) {
          return *bounded_normals(topology, mesh, summed, bounds, topology.first_use_corner_offsets().data(), original,
                                  weighting, scale, o, r, nullptr);
        });
  }
  if (topology.welded()) {
    const auto canonical = topology.canonical();
    for (std::size_t v = 0; v < out.size(); ++v) out[v] = out[canonical[v]];
    diagnostics->isolated_vertices -= topology.welded_vertices();
    diagnostics->welded_vertices = topology.welded_vertices();
  }
  return diagnostics;
}

}  // namespace

// A per-frame call checks its positions as check_positions does. But for area weighting on a
// triangle mesh in its own numbering, the sums keep the box of the positions they read, and start
// with the scale of the Topology's last positions: when these turn out to have another scale, the
// sums are made again with theirs. That saves the separate pass over the positions, ~0.6 ms of
// 6.8 on the 5.2 M sphere (docs/normals.md, The per-frame position check). Same result, same
// error, but out is zeroed when it throws. (The other weightings keep the separate pass: keeping
// the box of their batches cost more than it saved.)
Diagnostics per_frame_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                              const NormalOptions& options, float* scale) {
  const float hint = topology.scale_hint();
  float checked = 0;
  std::optional<Diagnostics> diagnostics;
  if (hint > 0 && options.weighting == Weighting::Area && topology.face_offsets().empty() &&
      topology.first_use_order().empty())
    diagnostics = normals_over(topology, positions, hint, out, options, nullptr, &checked);
  else
    checked = check_positions(positions);
  if (scale) *scale = checked;
  if (diagnostics) return *diagnostics;
  if (checked != hint) topology.set_scale_hint(checked);
  return *normals_over(topology, positions, checked, out, options, nullptr, nullptr);
}

Diagnostics vertex_normals_of_checked(const Topology& topology, std::span<const Vec3> positions, float scale,
                                      std::span<Vec3> out, const NormalOptions& options, BoundReport* report) {
  return *normals_over(topology, positions, scale, out, options, report, nullptr);
}

}  // namespace nk::detail

namespace nk {

Diagnostics vertex_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                           const NormalOptions& options) {
  detail::check_position_count(positions.size(), topology.vertex_count());
  detail::check_output_size(out.size(), topology.vertex_count(), "vertices");
  Diagnostics diagnostics = detail::per_frame_normals(topology, positions, out, options);
  detail::enforce_strict(options, diagnostics);
  return diagnostics;
}

}  // namespace nk

// Internal to src/core: the corner-normal shortcut for vertices that are one smooth fan.
//
// On most meshes most vertices have no sharp edge: their corners form one fan and take the
// vertex normal, bitwise (corners.hpp). Grouping them one by one (smooth_fans.hpp) is what
// makes corner normals cost many times a vertex normal, so corner_pass first decides, without
// grouping, which vertices are certainly one fan, gives their corners the vertex normal in one
// pass over the faces, and groups only the rest. A vertex takes the shortcut when
//
//   - its corners form one manifold fan, closed or open (fan_shapes below: a property of the
//     indices alone), and
//   - every face at it is usable (nonzero area), not flat, of the same nonzero smoothing group
//     as the others, and no edge at it is listed sharp, and
//   - every unit face normal n at it lies within a cone around its vertex normal u:
//     n . u >= cos(c), c = min(T/2 - margin, 80 degrees) with T the crease threshold as
//     compared (corners.hpp: the user's angle plus the tolerance).
//
// Then any two faces at the vertex are less than 2c <= T - 2 margin apart, so no crease test
// at it can find a sharp edge, and the weighted sum cannot cancel (all terms have a component
// of at least cos(80 degrees) along u, far above the 1e-4 of the cancellation test). The
// margin (1e-3 rad) is far above the float error of the dot products for thresholds of 1 degree
// and more; below 1 degree the cone test would be decided by rounding, so crease thresholds
// under 1 degree skip the shortcut. Every other vertex goes through the grouping, which then
// decides exactly as before: the shortcut changes no result and no count, only the time.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "normalkit/corners.hpp"
#include "normalkit/mesh.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "smooth_fans.hpp"

namespace nk::detail {

// fan_shapes() values per vertex.
inline constexpr std::uint8_t shape_needs_grouping = 0;  // not one manifold fan: group its corners
inline constexpr std::uint8_t shape_unused = 0xff;       // no corners
// Otherwise one manifold fan: shape_one_fan + the number of its boundary edges (v, w) with
// v < w (each undirected edge is counted by its smaller vertex).
inline constexpr std::uint8_t shape_one_fan = 1;

// Per vertex of the topology, from its indices alone: whether its corners form one fan of
// faces joined across edges that each have exactly two faces, traversed in opposite
// directions, with no face visiting the vertex twice (and at most 16 corners).
// Triangle meshes with at least `min_staged_corners` corners (in a cache-friendly vertex order)
// stage their corners' neighbours first (one_fan_vertices.cpp); smaller meshes read them through
// the adjacency: their index buffer stays in the caches, and the staging's fresh memory costs
// more than it saves (measured on the 1.3 M sphere: 21 ms read directly, 36 ms staged, two
// threads). The parameter is for tests, which check both ways.
inline constexpr std::size_t default_min_staged_corners = std::size_t(1) << 23;
std::vector<std::uint8_t> fan_shapes(const Topology& topology,
                                     std::size_t min_staged_corners = default_min_staged_corners);

// What the shortcut did, for corner_pass.
struct OneFanResult {
  std::vector<std::uint32_t> grouped;  // the vertices left to group, ascending
  std::size_t fans = 0;                // vertices that took the shortcut (one fan each)
  std::size_t boundary_edges = 0;      // the boundary edges those vertices count
};

// Whether the rules allow the shortcut at all (crease thresholds under 1 degree do not).
bool one_fan_shortcut_applies(const SharpRules& rules);

// cos(c), c the half-angle of the cone at the top of this file.
float one_fan_cone_cos(const SharpRules& rules);

// Writes every corner as if its vertex were one fan: the vertex normal into `normals` and the
// vertex's first corner into `fan_of_corner` (either may be empty), and returns the vertices
// for which that is not certain (see the top of this file); their corners must be overwritten
// by the grouping. The positions are checked by the vertex normals (per_frame_normals), and
// `scale` receives their scale, check_positions(positions).
OneFanResult one_fan_shortcut(const Topology& topology, std::span<const Vec3> positions, float& scale,
                              Weighting weighting, const SharpRules& rules, std::span<Vec3> normals,
                              std::span<std::uint32_t> fan_of_corner);

// Groups the corners of vertex v, with scratch.slots filled in ascending corner order (as
// fan_terms.hpp's gather_slots fills them), into fans, and writes each corner's fan normal to
// normals[corner].
void group_and_write(std::uint32_t v, const SharpRules& rules, FanScratch& scratch, FanCounts& counts,
                     std::span<Vec3> normals);

// Groups the vertices in `only` (ascending; every vertex instead when `all`), writes their
// corners' normals and fan ids where those spans are not empty, and returns the counts.
FanCounts group_vertices(const Topology& topology, std::span<const Vec3> positions, Weighting weighting, float scale,
                         const SharpRules& rules, std::span<Vec3> normals, std::span<std::uint32_t> fan_of_corner,
                         bool all, std::span<const std::uint32_t> only);

// The public diagnostics of a corner call from its counts; nk::Error when `strict` and any
// fan or face was degenerate.
CornerDiagnostics corner_diagnostics(const FanCounts& counts, const SharpRules& rules, std::size_t welded_vertices,
                                     bool strict);

// corner_normals (normals not empty) and corner_fans (fan_of_corner not empty), with the
// shortcut on or off: off is the plain grouping of every vertex, for the tests that check the
// shortcut changes no result and no count.
CornerDiagnostics corner_pass(const Topology& topology, std::span<const Vec3> positions, Weighting weighting,
                              const CornerOptions& options, std::span<Vec3> normals,
                              std::span<std::uint32_t> fan_of_corner, bool shortcut);

}  // namespace nk::detail

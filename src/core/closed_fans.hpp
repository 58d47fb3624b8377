// Internal to src/core: corner normals from scratch without a Topology, where every vertex is
// certainly one closed smooth fan.
//
// corner_normals(topology, ...) learns which vertices are one manifold fan from the Topology's
// vertex -> corner lists (one_fan_vertices.hpp). From scratch, building those lists and walking
// every vertex's corners cost more than three vertex-normal calls on the 5.2 M sphere
// (docs/benchmarks.md), so corner_normals(mesh, ...) first tries to reach the same certainty in
// face order, with sums a scatter can keep, like vertex normals do:
//
//   1. the vertex normals u: the sums of nk::vertex_normals, normalised as it normalises them,
//      which gives its bits wherever its sum neither cancels nor is empty (closed_fans.cpp:
//      such a vertex never passes the cone test below, so its fallback is not needed);
//   2. one pass over the faces. Every corner gets its vertex's u. A vertex fails when a face
//      at it is degenerate, has a unit normal outside the cone n . u >= cos c of
//      one_fan_vertices.hpp, or turns by less than the margin below; otherwise each corner,
//      a wedge from its next vertex to its previous one, adds
//        link      += h(next) - h(previous) (mod 2^64), h a fixed 64-bit mixer of the vertex index;
//        crossings += 1 when the wedge crosses the vertex's reference ray: with the side value
//                     s(w) = (w - v) . r for r = (-u.y, u.x, 0) when u.x^2 + u.y^2 >= 1/4, else
//                     (0, -u.z, u.y) (both exactly orthogonal to u), when s(next) < 0 <= s(previous);
//        failures  += 1 when the corner failed;
//      all of it in one 64-bit word per vertex, link + crossings + 2^32 failures (mod 2^64)
//      (closed_fans.cpp: FanState), whose update is one add, so threads split the faces any way
//      and add up their words;
//   3. a vertex takes its vertex normal, as one fan, when it did not fail, link == 0 and
//      crossings == 1. Why that is one closed manifold fan: link == 0 means every neighbour w
//      is as often the next vertex of a corner at v as it is the previous one (unless sums of
//      h collide, below), so the wedges chain into closed cycles around v. Every face is
//      inside the cone, so in the projection onto the plane normal to u every wedge turns the
//      same way by less than pi, and a closed cycle of such wedges goes around v a whole
//      number w >= 1 of times, crossing the line s = 0 on one of its two half-lines exactly w
//      times (the half-line where the turn takes s from negative to non-negative). One crossing
//      is therefore one cycle that goes around once, which passes each neighbour once (a second
//      visit would close a second cycle): every edge (v, w) has exactly two faces, wound
//      oppositely, and they form one fan. That is the closed shape of one_fan_vertices.hpp;
//      open fans (boundary vertices), bowties and non-manifold edges fail the test and are
//      grouped. A vertex with no corners keeps a zero word and is neither.
//   4. the failed vertices are grouped exactly as corner_normals(topology, ...) does: while
//      they are at most 1/8 of all, from one pass over the faces that evaluates each face at
//      one of them once and lists their corners, counting-sorted into ascending corner order
//      (closed_fans.cpp, group_listed); else over a full Topology; nothing when there are none.
//
// Exactness. The count involves no approximation: each neighbour's side value is computed
// from the same bits at every corner of v (an edge vector is the rounded difference of two
// positions, and the one seen from the other end is its exact negation), so the test reads
// one fixed polygon. Rounding in the side values moves the polygon's points by at most about
// 1e-7 of their distance to v; a corner fails unless u . N, the twice-area of its face's
// projection, is at least 1e-4 times its face's largest squared edge (min_turn), which keeps
// every wedge turning the same way under such a move. So the count is the exact winding number
// of a polygon of positive turns, at any number of corners. The word holds it exactly where the
// link closes: crossings and failures are each fewer than 2^32 (a mesh has fewer corners), so
// crossings + 2^32 failures is below 2^64, and the word is 1 exactly when there is one crossing
// and no failure. The link test is exact in one direction (a closed fan always sums to 0) and
// probabilistic in the other: a vertex whose neighbours do not pair up passes only if its link
// sum equals 1 - crossings - 2^32 failures mod 2^64, a collision of the sums of h over its next
// and over its previous vertices, about 2^-64 per vertex for meshes not constructed against
// this fixed h. Such a vertex would get its vertex normal, which still lies within the cone of
// all its faces, instead of its fans' normals. (So would a vertex with corners whose word ended
// at zero, taken for one without corners: with link == 0 that needs no crossing and no failure,
// impossible by the winding argument, so it needs the same kind of collision.)
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include "normalkit/corners.hpp"
#include "normalkit/mesh.hpp"

namespace nk::detail {

// What corner_normals_without_topology did, for tests.
struct ClosedFanReport {
  bool applied = false;
  std::size_t grouped = 0;     // vertices with corners left to the grouping
  bool in_face_order = false;  // they were grouped from one pass over the faces, not a Topology
};

// corner_normals(mesh, out, options) by the method above, or nullopt, having written nothing,
// when the method does not apply: polygon faces, welding, smoothing groups, flat faces or listed
// sharp edges, a crease threshold under 1 degree, or a vertex order so scattered that
// vertex_normals renumbers (vertex_order.hpp). Throws what corner_normals throws, in the same
// order, for invalid input.
std::optional<CornerDiagnostics> corner_normals_without_topology(const MeshView& mesh, std::span<Vec3> out,
                                                                 const CornerOptions& options,
                                                                 ClosedFanReport* report = nullptr);

}  // namespace nk::detail

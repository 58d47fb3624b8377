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
//   2. one pass over the faces, partitioned by vertex ranges as vertex normals are (so each
//      vertex sums in ascending face order, the same for any thread count). Every corner gets
//      its vertex's u. A vertex is marked when a face at it is degenerate or has a unit normal
//      outside the cone n . u >= cos c of one_fan_vertices.hpp; otherwise each corner adds
//        link  += h(next) - h(previous) (mod 2^64), h a fixed 64-bit mixer of the vertex index;
//        angle += its angle in the plane normal to u: atan2(u . N, e1p . e2p), with N the face's
//                 e1 x e2 and e1p, e2p its two edges at v projected onto that plane;
//   3. a vertex takes its vertex normal, as one fan, when it is not marked, link == 0 and
//      |angle - 2 pi| < pi. Why that is one closed manifold fan: link == 0 means every neighbour
//      w is as often the next vertex of a corner at v as it is the previous one (unless sums of
//      h collide, below), so the corners, each a wedge from its next to its previous vertex,
//      chain into closed cycles around v. Every face is inside the cone, so in the projection
//      every wedge turns the same way by less than pi, and a closed cycle of wedges turns by
//      2 pi times a whole number >= 1. A sum of 2 pi is therefore one cycle that goes around
//      once, which passes each neighbour once (a second visit would close a second cycle):
//      every edge (v, w) has exactly two faces, wound oppositely, and they form one fan. That
//      is the closed shape of one_fan_vertices.hpp; open fans (boundary vertices), bowties and
//      non-manifold edges fail the test and are grouped.
//   4. the marked and failed vertices are grouped exactly as corner_normals(topology, ...) does,
//      over corner lists of only those vertices while they are at most 1/8 of all
//      (detail::listed_vertex_topology), else over a full Topology; nothing when there are none.
//
// Error bounds. The angles are fast_angle (within 2.8e-7 rad) of x = e1p . e2p and y = u . N,
// which are within about 1e-6 |e1| |e2| of their exact values (float rounding, and u of unit
// length to 1e-7). A corner whose projected edges have |e1p| |e2p| = sqrt(x^2 + y^2) below 1% of
// |e1| |e2| is marked (inside the cone that product is at least cos(80 deg)^2 = 3%), so each
// angle is within 1e-4 rad, and with at most 4,095 corners a vertex (more are grouped) the sum
// is within 0.5 rad of its exact value, rounding of the sum included: far inside the pi that
// separates 2 pi from 0 and 4 pi. The link test is exact in one direction (a closed fan always
// sums to 0) and probabilistic in the other: a vertex whose neighbours do not pair up passes
// only if the sums of h over its next and over its previous vertices collide mod 2^64, about
// 2^-64 per vertex for meshes not constructed against this fixed h. Such a vertex would get its
// vertex normal, which still lies within the cone of all its faces, instead of its fans' normals.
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
  std::size_t grouped = 0;  // vertices with corners left to the grouping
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

// Orientation repair: make the winding of faces agree, then make each part face outward.
//
// Two faces that share an edge agree when they traverse it in opposite directions. Within each
// component (faces connected across manifold edges, i.e. edges with exactly two faces), one
// search from the component's lowest face decides, face by face, whether each must be reversed
// to agree with its neighbours. The search cannot cross a non-manifold edge (three or more
// faces: which two should agree?), and on a non-orientable surface (a Möbius strip) some edge
// must stay in disagreement however the faces are flipped; both are reported, not hidden.
//
// Then each component as a whole faces one way or the other, chosen by OrientOptions::facing:
//
//   Outward  the way that makes the signed volume  V = 1/6 sum over faces of det(p0-c, p1-c, p2-c)
//            (polygons as fans from their first corner) positive, c the component's area centroid.
//            For a closed component this is the enclosed volume (divergence theorem), whatever
//            c is: outward is unambiguous. For an open one it is the volume of the cones from c
//            to the faces, positive when the faces look away from c on the whole: a hemisphere,
//            a cup, a box without lid face out of their convex side. It fails for surfaces seen
//            from their concave side by design (a bowl meant to be looked into, a room, a valley
//            of a terrain: they turn to face out of the hollow), and it is undecided for flat or
//            saddle-like patches, where V is near 0. Open components whose
//            |score| = 3 |V| / (area * radius) is below OrientOptions::min_open_score (a sphere
//            scores 1, a flat disc 0) fall back to KeepMajority, as do non-orientable components.
//   KeepMajority  the way that reverses less face area (ties: fewer faces, then the first
//            face's way): consistency with the least change to the input.
//
// Flipping a face reverses its corner order and keeps its first corner in place:
// (c0, c1, ..., c[k-1]) becomes (c0, c[k-1], ..., c1), so corner 0 stays corner 0. The same
// permutation applies to every per-corner array. Faces keep their order.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "normalkit/mesh.hpp"

namespace nk {

enum class Facing { Outward, KeepMajority };

struct OrientOptions {
  Facing facing = Facing::Outward;
  // Open components scoring below this keep their majority facing (see the top of the file).
  double min_open_score = 0.01;
};

// What chose the facing of a component.
enum class FacingRule : std::uint8_t {
  EnclosedVolume,  // closed and orientable: the sign of the enclosed volume
  ConeVolume,      // open: the sign of the cone volume from the area centroid
  Majority,        // KeepMajority asked for, non-orientable, or too flat to tell
};

struct OrientedComponent {
  std::uint32_t first_face = 0;  // the lowest face, where the search started
  std::size_t face_count = 0;
  std::size_t flipped_faces = 0;
  bool closed = false;     // every edge of its faces has exactly two faces (both in this component)
  bool orientable = true;  // false: it has conflict edges
  FacingRule decided_by = FacingRule::Majority;
  double area = 0;
  double volume = 0;                 // signed volume V (see above) after orientation
  double score = 0;                  // 3 V / (area * radius), radius the largest distance of a corner from c
  std::array<double, 3> centroid{};  // c: area centroid of its faces
};

struct OrientReport {
  std::size_t flipped_faces = 0;
  std::size_t boundary_edges = 0;             // edges of one face only
  std::vector<OrientedComponent> components;  // ordered by first face
  std::vector<std::uint32_t> face_component;  // per face: index into components
  // Undirected edges {a, b}, a < b, sorted. Non-manifold: used by three or more faces, not crossed.
  // Conflict: manifold edges whose two faces still disagree after repair (non-orientable components).
  std::vector<std::array<std::uint32_t, 2>> non_manifold_edges;
  std::vector<std::array<std::uint32_t, 2>> conflict_edges;
};

struct Orientation {
  std::vector<std::uint8_t> flip;  // per face: 1 = reverse its winding
  OrientReport report;
};

// Validates the mesh (nk::Error naming the first bad element) and decides the flips; changes
// nothing. Edges from a vertex to itself are ignored, and so is an edge a face uses twice (a
// collapsed face): such a face does not link its neighbours, and its component counts as open.
Orientation orient_faces(const MeshView& mesh, const OrientOptions& options = {});

// Applies the flip permutation to one per-corner array (indices, or any attribute index array
// parallel to them). face_offsets as in MeshView (empty: triangles). Sizes are checked.
void flip_corners(std::span<std::uint32_t> corner_values, std::span<const std::uint32_t> face_offsets,
                  std::span<const std::uint8_t> flip);

// Flips faces of a Mesh: indices, normal_indices and texcoord_indices, and every face list
// property that holds the same number (>= 1) of values per corner on every face (such as a PLY
// per-face `texcoord` list), permuted in groups of that size. Normal values are not changed:
// recompute normals after a repair.
void flip_faces(Mesh& mesh, std::span<const std::uint8_t> flip);

// orient_faces, then flip_faces.
OrientReport orient(Mesh& mesh, const OrientOptions& options = {});

}  // namespace nk

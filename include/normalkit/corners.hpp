// Corner normals: one normal per face corner, so that a mesh can be smooth in one place and
// sharp in another.
//
// A vertex normal gives every face at a vertex the same direction, which rounds off the edges
// of a cube. Corner normals split the corners of each vertex into smooth fans: two corners of
// vertex v are in one fan when their faces share an edge (v, w) that is not sharp, and the
// relation is transitive (a corner is smoothed with every face reachable around v without
// crossing a sharp edge). Each fan's normal is the normalised weighted sum of its corners'
// terms, with the same terms and in the same order (ascending corner index) as
// nk::vertex_normals; a vertex whose fans are all one gives exactly its vertex normal.
//
// What makes an edge sharp (SharpFeatures, all combinable):
//   - crease angle: the angle between the unit normals of the edge's two faces is greater than
//     crease_angle_degrees + 1e-4 degrees (so a cube at threshold 90 stays smooth on every run);
//   - smoothing groups (OBJ "s N"): faces of different groups, or of group 0 ("s off"), never
//     share a normal;
//   - a list of sharp edges given as unordered vertex pairs;
//   - flat faces (Blender's sharp_face): every edge of a flat face is sharp, so its corners get
//     the face normal and it adds nothing to its neighbours;
//   - non-manifold edges (more than two faces), on by default.
// A boundary edge has one face and separates nothing. Formulas, choices and sources:
// docs/sharp-features.md.
//
// Also here: weighted_normals, the rule of Blender's Weighted Normal modifier (faces ranked by
// area or angle, the i-th rank weighted by k^-i), on vertices or on the same smooth fans.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "normalkit/mesh.hpp"
#include "normalkit/normals.hpp"

namespace nk {

class Topology;

// Where the surface is not smooth. Every span is either empty (that source is off) or has one
// entry per face (smoothing_groups, flat_faces); nk::Error otherwise.
struct SharpFeatures {
  // An edge whose faces' normals differ by more than this (in [0, 180]) is sharp. None: off.
  std::optional<float> crease_angle_degrees;
  // Per face; faces share a normal only when they have the same nonzero group. Groups are
  // numbers compared for equality (OBJ), not bit masks (3ds Max).
  std::span<const std::uint32_t> smoothing_groups;
  // Edges {a, b} (either order) that are sharp. Pairs that are no edge of the mesh are counted
  // in SharpEdgeCounts::unmatched_listed; an index out of range is an nk::Error.
  std::span<const std::array<std::uint32_t, 2>> sharp_edges;
  // Per face, nonzero = flat.
  std::span<const std::uint8_t> flat_faces;
  // Edges with more than two faces separate all of them. Off: each pair of faces around such
  // an edge is judged by the other sources, as if the edge were manifold.
  bool sharp_non_manifold = true;
};

struct CornerOptions {
  Weighting weighting = Weighting::Angle;
  SharpFeatures sharp;
  // Vertices with identical positions are one vertex (UV-seam duplicates shade smoothly).
  // The Topology overloads take this from Topology::build and ignore it here.
  bool weld = false;
  // Turn degenerate_faces, isolated_fans or cancelled_fans into an nk::Error.
  bool strict = false;
};

// Undirected edges (of the welded mesh, when welding) by why they are sharp. An edge can have
// several reasons; `sharp` counts each edge once.
struct SharpEdgeCounts {
  std::size_t sharp = 0;  // edges with >= 2 faces across which some pair is not smoothed
  std::size_t by_crease_angle = 0;
  std::size_t by_smoothing_group = 0;
  std::size_t by_list = 0;  // listed edges that have >= 2 faces
  std::size_t by_flat_face = 0;
  std::size_t non_manifold = 0;      // edges with > 2 faces (sharp when sharp_non_manifold)
  std::size_t boundary = 0;          // edges with one face: they bound a fan and separate nothing
  std::size_t unmatched_listed = 0;  // distinct sharp_edges pairs that are no edge of the mesh
};

struct CornerDiagnostics {
  std::size_t fans = 0;              // smooth fans over all vertices (the vertices a split would make)
  std::size_t degenerate_faces = 0;  // zero area: weight 0; their corners take their fan's normal
  std::size_t isolated_fans = 0;     // fans of zero-area faces only: normal (0,0,0)
  std::size_t cancelled_fans = 0;    // |sum| <= 1e-4 * sum of |terms|: the largest-weight face's normal
  std::size_t welded_vertices = 0;
  SharpEdgeCounts edges;

  std::size_t total() const { return degenerate_faces + isolated_fans + cancelled_fans; }
};

// One normal per corner, in index order. `out` must have indices.size() entries.
CornerDiagnostics corner_normals(const MeshView& mesh, std::span<Vec3> out, const CornerOptions& options = {});
std::vector<Vec3> corner_normals(const MeshView& mesh, const CornerOptions& options = {});

// The per-frame path: new positions over a topology built once (no index validation, no
// adjacency rebuild). Bitwise equal to the MeshView version with the same weld.
CornerDiagnostics corner_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                                 const CornerOptions& options = {});

// The fans themselves, for splitting vertices: fan_of_corner[c] = smallest corner index in c's
// fan, so two corners of a vertex share a normal exactly when they share this number.
// options.weighting is not used; zero-area faces join fans as for corner_normals.
CornerDiagnostics corner_fans(const MeshView& mesh, std::span<std::uint32_t> fan_of_corner,
                              const CornerOptions& options = {});
CornerDiagnostics corner_fans(const Topology& topology, std::span<const Vec3> positions,
                              std::span<std::uint32_t> fan_of_corner, const CornerOptions& options = {});

// ---- Blender's Weighted Normal modifier -------------------------------------------------------
//
// Around each vertex (or each smooth fan, with keep_sharp) the corners are sorted by their mode
// value m (largest first, ties by corner index) and ranked: a corner starts a new rank when
// its value is more than `threshold` below the first value of the current rank. The normal is
//
//     normalise( sum over corners c of  m(c) * k^(-rank(c)) * n(face(c)) )
//
// with n the unit face normal and k from `weight` (Blender's mapping, exactly):
//     k = weight / 50         for 2 <= weight <= 52   (50: k = 1, the plain m-weighted average)
//     k = (weight - 50) / 2   for 53 <= weight <= 99  (larger faces dominate ever more)
//     k = 32767 (weight 100), 1/32767 (weight 1)
// Face influence: when face_strength is given, only the corners of the strongest faces
// around the vertex (fan) contribute. Details and the few deliberate differences from Blender
// (deterministic tie order, reflex polygon corners, fallbacks): docs/sharp-features.md.

enum class WeightedNormalMode {
  FaceArea,          // m = face area (model units squared; threshold in the same units)
  CornerAngle,       // m = the corner's angle in radians
  FaceAreaAndAngle,  // m = area * angle
};

struct WeightedNormalOptions {
  WeightedNormalMode mode = WeightedNormalMode::FaceArea;
  int weight = 50;          // 1..100
  float threshold = 0.01f;  // >= 0, in units of m
  // Off: one normal per vertex, whatever the sharp features. On: one per smooth fan of `sharp`.
  bool keep_sharp = false;
  SharpFeatures sharp;
  // Per face (empty: off). Higher is stronger; Blender's Set Strength uses 0 weak, 1 medium, 2 strong.
  std::span<const std::uint8_t> face_strength;
  bool weld = false;
  bool strict = false;
};

// One normal per corner, in index order. `out` must have indices.size() entries.
CornerDiagnostics weighted_normals(const MeshView& mesh, std::span<Vec3> out,
                                   const WeightedNormalOptions& options = {});
std::vector<Vec3> weighted_normals(const MeshView& mesh, const WeightedNormalOptions& options = {});
CornerDiagnostics weighted_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                                   const WeightedNormalOptions& options = {});

// Blender's k for a weight in 1..100 (nk::Error outside).
double weighted_normal_base(int weight);

}  // namespace nk

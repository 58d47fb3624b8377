// Face normals and vertex normals under every published weighting.
//
// A vertex normal is the normalised sum over the corners c at the vertex of w(c) * n(face(c)),
// where n is the unit face normal and w the corner weight of the chosen Weighting. Each sum
// runs over the vertex's corners in ascending corner order whatever the thread count, so
// results are bitwise identical for 1, 2 and N threads. Formulas and sources: docs/normals.md.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "normalkit/mesh.hpp"

namespace nk {

class Topology;

// Corner weights. e1, e2 are the two edges of the corner's own face leaving the vertex,
// alpha the corner angle atan2(|e1 x e2|, e1 . e2), A the face area, n the unit face normal.
enum class Weighting {
  Uniform,                // w = 1: unit face normals averaged (Gouraud 1971; "MWE")
  Angle,                  // w = alpha (Thuermer & Wuethrich 1998; "MWA")
  Area,                   // w = A: the unnormalised cross product ("MWAAT")
  Max,                    // w = sin(alpha) / (|e1| |e2|): sum of (e1 x e2)/(|e1|^2 |e2|^2) (Max 1999; "MWSELR")
  InverseEdgeLength,      // w = 1 / (|e1| |e2|) ("MWELR")
  InverseSqrtEdgeLength,  // w = 1 / sqrt(|e1| |e2|) ("MWRELR")
  AreaAngle,              // w = A * alpha (Blender "Face Area and Angle", Unity "Area and Angle")
};

struct NormalOptions {
  Weighting weighting = Weighting::Angle;
  // Vertices with identical positions (+0 == -0) share one normal (UV-seam duplicates shade
  // smoothly). Off: adjacency follows the indices as given.
  bool weld = false;
  // Turn any degenerate count in Diagnostics into an nk::Error.
  bool strict = false;
};

// What was degenerate but valid. No output value is ever NaN or Inf.
struct Diagnostics {
  std::size_t degenerate_faces = 0;    // zero area (zero normal): weight 0 in every sum
  std::size_t isolated_vertices = 0;   // no corner with nonzero weight: normal is (0,0,0)
  std::size_t cancelled_vertices = 0;  // |sum| <= 1e-4 * sum of |terms| (two-sided sheets):
                                       // normal of the largest-weight face at the vertex
  std::size_t welded_vertices = 0;     // vertices that shared another's position (weld on)

  std::size_t total() const { return degenerate_faces + isolated_vertices + cancelled_vertices; }
};

// Relative size below which a vertex's weighted sum counts as cancelled (see Diagnostics).
inline constexpr float cancellation_threshold = 1e-4f;

// Unit face normals: triangles by the normalised cross product of two edge vectors; polygons
// (n-gons, concave, non-planar) by Newell's method. Zero-area faces get (0,0,0) and are counted.
// `out` must have face_count() entries.
Diagnostics face_normals(const MeshView& mesh, std::span<Vec3> out, const NormalOptions& options = {});
std::vector<Vec3> face_normals(const MeshView& mesh, const NormalOptions& options = {});

// Vertex normals. `out` must have vertex_count() entries.
Diagnostics vertex_normals(const MeshView& mesh, std::span<Vec3> out, const NormalOptions& options = {});
std::vector<Vec3> vertex_normals(const MeshView& mesh, const NormalOptions& options = {});

// Recompute for new positions over a topology built once (the per-frame path): no index
// validation and no adjacency rebuild. positions.size() must equal topology.vertex_count().
// options.weld is a property of the topology (Topology::build) and is ignored here. A non-finite
// coordinate throws nk::Error as from scratch; under area weighting on a triangle mesh the sums
// have then already begun, and `out` is left zero (docs/normals.md, Topology reuse).
Diagnostics vertex_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                           const NormalOptions& options = {});

// Name of a weighting as the CLI spells it ("area-angle"), and back; parse throws nk::Error.
const char* to_string(Weighting weighting);
Weighting parse_weighting(std::string_view name);

}  // namespace nk

// Double-precision reference for face and vertex normals, the yardstick of the core tests.
//
// Written from the definitions in include/normalkit/normals.hpp and the foundation issue, not
// from src/core: a vertex normal is the normalised sum over the vertex's corners c of
// w(c) * n(face(c)), with n the unit face normal (normalised cross product for triangles,
// Newell's method for polygons) and w the corner weight of the Weighting, computed from the two
// edges e1, e2 of the corner's own face that leave the vertex:
//
//   Uniform 1            Angle alpha = atan2(|e1 x e2|, e1 . e2) (inside the polygon: 2pi - that
//   Area A (face area)   at a reflex corner)     Max |e1 x e2| / (|e1|^2 |e2|^2)
//   InverseEdgeLength 1/(|e1||e2|)   InverseSqrtEdgeLength 1/sqrt(|e1||e2|)   AreaAngle A*alpha
//
// Zero-area faces weigh nothing; a vertex with no weighted corner is isolated (0,0,0); a vertex
// whose sum cancels (|sum| <= 1e-4 * sum of |terms|) takes the normal of its largest-weight face.
// Everything is evaluated in double on the float positions as stored, so the only difference
// from nk:: is nk's own rounding.
//
// Also here: small mesh builders and comparisons shared by the core test files.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "normalkit/mesh.hpp"
#include "normalkit/normals.hpp"

namespace nk::reference {

struct D3 {
  double x = 0, y = 0, z = 0;
};
inline D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline D3 operator-(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline D3 operator-(D3 a) { return {-a.x, -a.y, -a.z}; }
inline D3 operator*(double s, D3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline D3 cross(D3 a, D3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double length(D3 a) { return std::hypot(a.x, a.y, a.z); }
inline D3 normalized(D3 a) {
  const double l = length(a);
  return l > 0 ? (1.0 / l) * a : D3{};
}
inline D3 to_d(Vec3 v) { return {double(v.x), double(v.y), double(v.z)}; }
inline Vec3 to_f(D3 v) { return {float(v.x), float(v.y), float(v.z)}; }

// Angle in degrees between two directions (0 when both are zero, 90 when only one is).
inline double angle_deg(D3 a, D3 b) {
  const double la = length(a), lb = length(b);
  if (la == 0 && lb == 0) return 0;
  if (la == 0 || lb == 0) return 90;
  return std::atan2(length(cross(a, b)), dot(a, b)) * 180.0 / std::numbers::pi;
}
inline double angle_deg(Vec3 a, D3 b) { return angle_deg(to_d(a), b); }

// Twice the area times the unit normal: the cross product of two edges for a triangle, Newell's
// sum for a polygon (on coordinates relative to the first corner, which changes nothing exactly
// and keeps double rounding small far from the origin).
inline D3 face_area_vector(const MeshView& mesh, std::size_t f) {
  const std::size_t b = mesh.face_begin(f), e = mesh.face_end(f);
  const D3 origin = to_d(mesh.positions[mesh.indices[b]]);
  if (e - b == 3) {
    const D3 p1 = to_d(mesh.positions[mesh.indices[b + 1]]) - origin;
    const D3 p2 = to_d(mesh.positions[mesh.indices[b + 2]]) - origin;
    return cross(p1, p2);
  }
  D3 n;
  for (std::size_t c = b; c < e; ++c) {
    const D3 p = to_d(mesh.positions[mesh.indices[c]]) - origin;
    const D3 q = to_d(mesh.positions[mesh.indices[c + 1 < e ? c + 1 : b]]) - origin;
    n.x += (p.y - q.y) * (p.z + q.z);
    n.y += (p.z - q.z) * (p.x + q.x);
    n.z += (p.x - q.x) * (p.y + q.y);
  }
  return n;
}
inline D3 face_normal(const MeshView& mesh, std::size_t f) { return normalized(face_area_vector(mesh, f)); }

inline std::vector<D3> face_normals(const MeshView& mesh) {
  std::vector<D3> out(mesh.face_count());
  for (std::size_t f = 0; f < out.size(); ++f) out[f] = face_normal(mesh, f);
  return out;
}

// Weight of one corner: e1 = next - vertex, e2 = previous - vertex within the face, n the face's
// unit normal, area the face area, polygon: the face has more than three corners.
inline double corner_weight(Weighting weighting, D3 e1, D3 e2, D3 n, double area, bool polygon) {
  const D3 c = cross(e1, e2);
  const double s = length(c), d = dot(e1, e2);
  double alpha = std::atan2(s, d);
  if (polygon && dot(c, n) < 0) alpha = 2 * std::numbers::pi - alpha;  // reflex corner
  const double l1 = length(e1), l2 = length(e2);
  switch (weighting) {
    case Weighting::Uniform: return 1;
    case Weighting::Angle: return alpha;
    case Weighting::Area: return area;
    case Weighting::Max: return l1 * l2 > 0 ? s / (l1 * l1 * l2 * l2) : 0;
    case Weighting::InverseEdgeLength: return l1 * l2 > 0 ? 1 / (l1 * l2) : 0;
    case Weighting::InverseSqrtEdgeLength: return l1 * l2 > 0 ? 1 / std::sqrt(l1 * l2) : 0;
    case Weighting::AreaAngle: return area * alpha;
  }
  return 0;
}

struct VertexResult {
  std::vector<D3> normals;
  // |sum| / sum of |terms| per vertex (1: all terms agree, 0: cancelled or isolated).
  std::vector<double> agreement;
  std::size_t degenerate_faces = 0, isolated_vertices = 0, cancelled_vertices = 0, welded_vertices = 0;
};

// Canonical vertex of each vertex: the first vertex with bitwise the same position.
inline std::vector<std::uint32_t> weld_map(std::span<const Vec3> positions, std::size_t* welded = nullptr) {
  std::map<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>, std::uint32_t> first;
  std::vector<std::uint32_t> canonical(positions.size());
  std::size_t count = 0;
  for (std::uint32_t v = 0; v < positions.size(); ++v) {
    const Vec3 p = positions[v];
    auto [it, inserted] = first.try_emplace(
        {std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y), std::bit_cast<std::uint32_t>(p.z)}, v);
    canonical[v] = it->second;
    if (!inserted) ++count;
  }
  if (welded) *welded = count;
  return canonical;
}

inline VertexResult vertex_normals(const MeshView& mesh, Weighting weighting, bool weld = false) {
  const std::size_t nv = mesh.vertex_count();
  VertexResult r;
  std::vector<std::uint32_t> canonical(nv);
  for (std::uint32_t v = 0; v < nv; ++v) canonical[v] = v;
  if (weld) canonical = weld_map(mesh.positions, &r.welded_vertices);
  std::vector<D3> sum(nv);
  std::vector<double> terms(nv, 0.0), best_weight(nv, -1.0);
  std::vector<D3> best_normal(nv);
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const D3 a = face_area_vector(mesh, f);
    const double twice_area = length(a);
    if (twice_area == 0) {
      ++r.degenerate_faces;
      continue;
    }
    const D3 n = (1.0 / twice_area) * a;
    const std::size_t b = mesh.face_begin(f), e = mesh.face_end(f), k = e - b;
    for (std::size_t i = 0; i < k; ++i) {
      const std::uint32_t v = mesh.indices[b + i];
      const D3 p = to_d(mesh.positions[v]);
      const D3 next = to_d(mesh.positions[mesh.indices[b + (i + 1) % k]]);
      const D3 prev = to_d(mesh.positions[mesh.indices[b + (i + k - 1) % k]]);
      const double w = corner_weight(weighting, next - p, prev - p, n, twice_area / 2, k > 3);
      const std::uint32_t cv = canonical[v];
      sum[cv] = sum[cv] + w * n;
      terms[cv] += std::abs(w);
      if (w > best_weight[cv]) {
        best_weight[cv] = w;
        best_normal[cv] = n;
      }
    }
  }
  r.normals.resize(nv);
  r.agreement.assign(nv, 0.0);
  for (std::size_t v = 0; v < nv; ++v) {
    if (canonical[v] != v) continue;
    const double l = length(sum[v]);
    if (terms[v] == 0) {
      ++r.isolated_vertices;
    } else if (l <= 1e-4 * terms[v]) {
      ++r.cancelled_vertices;
      r.normals[v] = best_normal[v];
    } else {
      r.normals[v] = (1.0 / l) * sum[v];
      r.agreement[v] = l / terms[v];
    }
  }
  for (std::size_t v = 0; v < nv; ++v) {
    r.normals[v] = r.normals[canonical[v]];
    r.agreement[v] = r.agreement[canonical[v]];
  }
  return r;
}

inline constexpr Weighting all_weightings[] = {Weighting::Uniform,
                                               Weighting::Angle,
                                               Weighting::Area,
                                               Weighting::Max,
                                               Weighting::InverseEdgeLength,
                                               Weighting::InverseSqrtEdgeLength,
                                               Weighting::AreaAngle};

inline const char* weighting_label(Weighting w) {
  switch (w) {
    case Weighting::Uniform: return "Uniform";
    case Weighting::Angle: return "Angle";
    case Weighting::Area: return "Area";
    case Weighting::Max: return "Max";
    case Weighting::InverseEdgeLength: return "InverseEdgeLength";
    case Weighting::InverseSqrtEdgeLength: return "InverseSqrtEdgeLength";
    case Weighting::AreaAngle: return "AreaAngle";
  }
  return "?";
}

// ---- small mesh builders ----------------------------------------------------------------------

// A triangle soup with the same faces: three new vertices per triangle.
inline Mesh deindex(const Mesh& mesh) {
  Mesh soup;
  soup.positions.reserve(mesh.indices.size());
  for (std::uint32_t i : mesh.indices) {
    soup.indices.push_back(std::uint32_t(soup.positions.size()));
    soup.positions.push_back(mesh.positions[i]);
  }
  soup.face_offsets = mesh.face_offsets;
  return soup;
}

// Unit cube [0,1]^3 with vertex v at (v&1, (v>>1)&1, (v>>2)&1), as 6 outward-facing quads.
inline Mesh cube_quads() {
  Mesh m;
  for (int v = 0; v < 8; ++v) m.positions.push_back({float(v & 1), float((v >> 1) & 1), float((v >> 2) & 1)});
  m.indices = {0, 2, 3, 1,   // z = 0, normal -z
               4, 5, 7, 6,   // z = 1, +z
               0, 1, 5, 4,   // y = 0, -y
               2, 6, 7, 3,   // y = 1, +y
               0, 4, 6, 2,   // x = 0, -x
               1, 3, 7, 5};  // x = 1, +x
  m.face_offsets = {0, 4, 8, 12, 16, 20, 24};
  return m;
}

// Each quad (a,b,c,d) of cube_quads() split along the diagonal a-c (split_ac) or b-d.
inline Mesh cube_triangles(const bool split_ac[6]) {
  const Mesh q = cube_quads();
  Mesh m;
  m.positions = q.positions;
  for (int f = 0; f < 6; ++f) {
    const std::uint32_t* c = &q.indices[4 * f];
    if (split_ac[f])
      m.indices.insert(m.indices.end(), {c[0], c[1], c[2], c[0], c[2], c[3]});
    else
      m.indices.insert(m.indices.end(), {c[0], c[1], c[3], c[1], c[2], c[3]});
  }
  return m;
}

// Point on the unit sphere at polar angle theta from +z and azimuth phi (computed in double).
inline D3 sphere_point(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

// Icosphere-like mesh with every vertex moved along the sphere by a random tangential offset
// of up to `amount` (in units of the radius) and projected back: vertices stay on the unit sphere
// (up to float rounding), the rings become irregular.
inline Mesh jitter_on_sphere(const Mesh& mesh, double amount, std::uint64_t seed) {
  Mesh m = mesh;
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Vec3& p : m.positions) {
    const D3 n = normalized(to_d(p));
    const D3 helper = std::abs(n.x) < 0.9 ? D3{1, 0, 0} : D3{0, 1, 0};
    const D3 t1 = normalized(cross(n, helper)), t2 = cross(n, t1);
    double a, b;
    do {
      a = u(random);
      b = u(random);
    } while (a * a + b * b > 1);
    p = to_f(normalized(n + amount * a * t1 + amount * b * t2));
  }
  return m;
}

// Vertices renumbered by new_of_old[old], faces unchanged.
inline Mesh permute_vertices(const Mesh& m, const std::vector<std::uint32_t>& new_of_old) {
  Mesh p = m;
  for (std::size_t v = 0; v < m.positions.size(); ++v) p.positions[new_of_old[v]] = m.positions[v];
  for (std::uint32_t& i : p.indices) i = new_of_old[i];
  return p;
}

inline std::vector<std::uint32_t> random_permutation(std::size_t n, std::uint64_t seed) {
  std::vector<std::uint32_t> p(n);
  std::iota(p.begin(), p.end(), 0u);
  std::mt19937_64 random(seed);
  std::shuffle(p.begin(), p.end(), random);
  return p;
}

// Index of the first element that differs bitwise (size when none; 0 when the sizes differ).
inline std::size_t first_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(Vec3)) != 0) return i;
  return a.size();
}

}  // namespace nk::reference

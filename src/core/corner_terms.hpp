// Internal to src/core: the term each face corner adds to its vertex's normal sum.
//
// A vertex normal is normalise(sum over corners c of w(c) * n(face(c))). We write each term as
// direction * weight, where direction is either the unit face normal n or the unnormalised
// face vector N = 2 A n (cross product of two edges for a triangle, Newell's vector for a
// polygon), whichever makes the weight cheapest:
//
//   Uniform               n * 1                      (Gouraud 1971)
//   Angle                 n * alpha                  (Thuermer & Wuethrich 1998)
//   Area                  N * 1                      (area weighting; 2A n)
//   AreaAngle             N * alpha                  (Blender / Unity "area and angle")
//   Max                   N / (|e1|^2 |e2|^2)        (Max 1999: sin(alpha) / (|e1||e2|) * n, since |N| = |e1 x e2|)
//   InverseEdgeLength     n / (|e1| |e2|)
//   InverseSqrtEdgeLength n / sqrt(|e1| |e2|)
//
// alpha = atan2(|e1 x e2|, e1 . e2) with e1, e2 the corner's own two edges (fast_angle below). Edges are
// multiplied by an exact power-of-two `scale` (mesh_scan.hpp) so that none of these products
// overflows or underflows for meshes of any size; weights are clamped to max_weight, which
// only edges shorter than ~1e-15 of the mesh extent reach.
// The magnitude |direction| * weight of each term is summed too: a vertex whose sum is much
// shorter than that total has cancelling terms (a two-sided sheet).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "normalkit/mesh.hpp"
#include "normalkit/normals.hpp"

namespace nk::detail {

inline constexpr float max_weight = 1e30f;

inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator*(const Vec3& a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3& operator+=(Vec3& a, const Vec3& b) {
  a.x += b.x, a.y += b.y, a.z += b.z;
  return a;
}
inline float dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(const Vec3& a) { return std::sqrt(dot(a, a)); }

// atan2(y, x) for y >= 0, i.e. the angle in [0, pi] between two edges with |e1 x e2| = y and
// e1 . e2 = x. Branch-free and several times cheaper than atan2f: reduce to t = min/max in [0, 1],
// then to |u| <= tan(pi/8) by atan(t) = pi/4 + atan((t - 1)/(t + 1)), where the Taylor series
// to u^15 has truncation error below tan(pi/8)^17 / 17 < 2e-8 rad. Measured against double
// atan2 over 10^7 random arguments and the unit circle, the float result is within 2.8e-7 rad (1.6e-5 degrees)
// (tests/core/fast_angle_test.cpp), about one float ulp of pi.
// One division: the reduced argument (t - 1)/(t + 1) with t = n/d is (n - d)/(n + d), and whether
// to reduce (t > tan(pi/8)) is decided on n and d directly. (Two divisions per angle were the
// cost of angle weighting: six per triangle.)
inline float fast_angle(float y, float x) {
  const float ax = std::fabs(x);
  const bool steep = y > ax;
  const float numerator = steep ? ax : y, denominator = steep ? y : ax;
  const bool reduce = numerator > 0.41421356f * denominator;
  const float top = reduce ? numerator - denominator : numerator;
  const float bottom = reduce ? numerator + denominator : denominator;
  const float u = bottom > 0 ? top / bottom : 0.0f;
  const float u2 = u * u;
  float series = -1.0f / 15;
  series = series * u2 + 1.0f / 13;
  series = series * u2 - 1.0f / 11;
  series = series * u2 + 1.0f / 9;
  series = series * u2 - 1.0f / 7;
  series = series * u2 + 1.0f / 5;
  series = series * u2 - 1.0f / 3;
  series = series * u2 + 1.0f;
  float angle = u * series + (reduce ? std::numbers::pi_v<float> / 4 : 0.0f);
  angle = steep ? std::numbers::pi_v<float> / 2 - angle : angle;
  return x < 0 ? std::numbers::pi_v<float> - angle : angle;
}

inline bool uses_unit_direction(Weighting w) {
  return w == Weighting::Uniform || w == Weighting::Angle || w == Weighting::InverseEdgeLength ||
         w == Weighting::InverseSqrtEdgeLength;
}

// The terms of one face: direction (unit or not), its length, and one weight per corner.
template <std::size_t Capacity>
struct FaceTerms {
  Vec3 direction;
  float direction_length = 0;  // 1 for unit directions, |N| otherwise; 0 for a degenerate face
  float weight[Capacity];
};

inline float clamp_weight(float w) { return std::min(w, max_weight); }

// Triangle p0 p1 p2. Returns false for a zero-area face, whose terms are then meaningless (they
// may be Inf or NaN) and must be ignored. Branch-free on purpose: triangle_batch.hpp runs it over
// 64 faces at a time and the compiler turns that loop into SIMD code, which only a body without
// early exits allows.
template <Weighting W>
inline bool triangle_terms(const Vec3& p0, const Vec3& p1, const Vec3& p2, float scale, FaceTerms<3>& terms) {
  const Vec3 e01 = (p1 - p0) * scale, e02 = (p2 - p0) * scale;
  const Vec3 normal = cross(e01, e02);
  const float area2 = length(normal);  // |e1 x e2|, the same at every corner of a triangle
  if constexpr (W == Weighting::Uniform || W == Weighting::Angle || W == Weighting::InverseEdgeLength ||
                W == Weighting::InverseSqrtEdgeLength) {
    terms.direction = normal * (1.0f / area2);
    terms.direction_length = 1;
  } else {
    terms.direction = normal;
    terms.direction_length = area2;
  }
  if constexpr (W == Weighting::Uniform || W == Weighting::Area) {
    terms.weight[0] = terms.weight[1] = terms.weight[2] = 1;
  } else if constexpr (W == Weighting::Angle || W == Weighting::AreaAngle) {
    const Vec3 e12 = (p2 - p1) * scale;
    terms.weight[0] = fast_angle(area2, dot(e01, e02));
    terms.weight[1] = fast_angle(area2, -dot(e01, e12));
    terms.weight[2] = fast_angle(area2, dot(e02, e12));
  } else {
    const Vec3 e12 = (p2 - p1) * scale;
    const float l01 = dot(e01, e01), l02 = dot(e02, e02), l12 = dot(e12, e12);
    const float q0 = l01 * l02, q1 = l01 * l12, q2 = l02 * l12;  // (|e1||e2|)^2 per corner
    if constexpr (W == Weighting::Max) {
      terms.weight[0] = clamp_weight(1.0f / q0);
      terms.weight[1] = clamp_weight(1.0f / q1);
      terms.weight[2] = clamp_weight(1.0f / q2);
    } else if constexpr (W == Weighting::InverseEdgeLength) {
      terms.weight[0] = clamp_weight(1.0f / std::sqrt(q0));
      terms.weight[1] = clamp_weight(1.0f / std::sqrt(q1));
      terms.weight[2] = clamp_weight(1.0f / std::sqrt(q2));
    } else {
      terms.weight[0] = clamp_weight(1.0f / std::sqrt(std::sqrt(q0)));
      terms.weight[1] = clamp_weight(1.0f / std::sqrt(std::sqrt(q1)));
      terms.weight[2] = clamp_weight(1.0f / std::sqrt(std::sqrt(q2)));
    }
  }
  return area2 > 0;
}

// Newell's vector of a polygon, from vertices relative to its first (translation does not change
// it, and relative coordinates keep float precision for meshes far from the origin). It equals
// 2 A n for planar polygons and is the standard normal of non-planar ones (Newell; Sutherland,
// Sproull & Schumacker 1974).
template <typename Position>
inline Vec3 newell_vector(std::size_t corner_count, const Position& position, float scale) {
  const Vec3 origin = position(0);
  Vec3 sum{};
  Vec3 previous = (position(1) - origin) * scale;
  for (std::size_t k = 2; k < corner_count; ++k) {
    const Vec3 current = (position(k) - origin) * scale;
    sum += cross(previous, current);
    previous = current;
  }
  return sum;
}

// Weight of corner k of a polygon: its own two edges, the angle measured inside the polygon
// (2 pi - atan2 value at a reflex corner, where e1 x e2 opposes the polygon normal).
template <typename Position>
inline float polygon_corner_weight(Weighting weighting, std::size_t corner_count, std::size_t k,
                                   const Position& position, const Vec3& polygon_normal, float scale) {
  if (weighting == Weighting::Uniform || weighting == Weighting::Area) return 1;
  const Vec3 p = position(k);
  const Vec3 e1 = (position((k + 1) % corner_count) - p) * scale;
  const Vec3 e2 = (position((k + corner_count - 1) % corner_count) - p) * scale;
  const Vec3 c = cross(e1, e2);
  const float sine_length = length(c);
  const float q = dot(e1, e1) * dot(e2, e2);
  switch (weighting) {
    case Weighting::Angle:
    case Weighting::AreaAngle: {
      const float angle = fast_angle(sine_length, dot(e1, e2));
      return dot(c, polygon_normal) < 0 ? 2 * std::numbers::pi_v<float> - angle : angle;
    }
    case Weighting::Max: return clamp_weight(sine_length / q);
    case Weighting::InverseEdgeLength: return clamp_weight(1.0f / std::sqrt(q));
    case Weighting::InverseSqrtEdgeLength: return clamp_weight(1.0f / std::sqrt(std::sqrt(q)));
    default: return 1;
  }
}

// All terms of a polygon with `corner_count` >= 3 corners. Returns false for a zero-area face.
// For Max on polygons the direction is the unit normal and the weight sin(alpha)/(|e1||e2|).
template <typename Position>
inline bool polygon_terms(Weighting weighting, std::size_t corner_count, const Position& position, float scale,
                          Vec3& direction, float& direction_length, float* weights) {
  const Vec3 newell = newell_vector(corner_count, position, scale);
  const float newell_length = length(newell);
  if (!(newell_length > 0)) return false;
  const bool unit = uses_unit_direction(weighting) || weighting == Weighting::Max;
  direction = unit ? newell * (1.0f / newell_length) : newell;
  direction_length = unit ? 1.0f : newell_length;
  for (std::size_t k = 0; k < corner_count; ++k)
    weights[k] = polygon_corner_weight(weighting, corner_count, k, position, newell, scale);
  return true;
}

// The decision every path takes on a finished sum of terms (docs/normals.md, Degenerate but
// valid input), from |sum| and `total`, the sum of the terms' lengths: no term of nonzero
// length (isolated), |sum| <= cancellation_threshold * total (cancelled), or else the unit
// normal sum * factor. Vertex normals, the Topology path's exact pass and corner fans all
// decide here, which is what makes their results bitwise the same. Branch-free, so that loops
// over plain floats that call it still vectorise.
struct SumDecision {
  std::uint32_t isolated, cancelled;  // 0 or 1; 32-bit like the float lanes of such loops
  float factor;                       // 1 / |sum|, or 0 when isolated or cancelled
};
inline SumDecision decide_sum(float sum_length, float total) {
  const bool isolated = !(total > 0);
  const bool cancelled = !isolated & !(sum_length > cancellation_threshold * total);
  return {isolated, cancelled, (isolated | cancelled) ? 0.0f : 1.0f / sum_length};
}

// Calls f.template operator()<W>() with the weighting as a compile-time constant.
template <typename F>
decltype(auto) dispatch(Weighting weighting, F&& f) {
  switch (weighting) {
    case Weighting::Uniform: return f.template operator()<Weighting::Uniform>();
    case Weighting::Angle: return f.template operator()<Weighting::Angle>();
    case Weighting::Area: return f.template operator()<Weighting::Area>();
    case Weighting::Max: return f.template operator()<Weighting::Max>();
    case Weighting::InverseEdgeLength: return f.template operator()<Weighting::InverseEdgeLength>();
    case Weighting::InverseSqrtEdgeLength: return f.template operator()<Weighting::InverseSqrtEdgeLength>();
    case Weighting::AreaAngle: return f.template operator()<Weighting::AreaAngle>();
  }
  return f.template operator()<Weighting::Angle>();
}

// The terms of any face with `size` >= 3 corners: triangle_terms for a triangle, polygon_terms
// otherwise. Every polygon-mesh path (the scatter, the fan grouping, the Topology path's exact
// length sums) evaluates faces through this one function, so they get the same bits.
template <typename Position>
inline bool face_terms(Weighting weighting, std::size_t size, const Position& position, float scale, Vec3& direction,
                       float& direction_length, float* weights) {
  if (size != 3) return polygon_terms(weighting, size, position, scale, direction, direction_length, weights);
  FaceTerms<3> t;
  const bool ok = dispatch(
      weighting, [&]<Weighting W>() { return triangle_terms<W>(position(0), position(1), position(2), scale, t); });
  if (!ok) return false;
  direction = t.direction, direction_length = t.direction_length;
  weights[0] = t.weight[0], weights[1] = t.weight[1], weights[2] = t.weight[2];
  return true;
}

}  // namespace nk::detail

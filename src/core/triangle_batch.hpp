// Internal to src/core: the terms of up to 64 triangles at once, computed with SIMD.
//
// triangle_terms (corner_terms.hpp) evaluated one face at a time is scalar code: for the angle
// and edge-length weightings its divisions, square roots and the fast_angle polynomial cost
// several times the memory traffic of the face. Evaluated here over a batch held as structure of
// arrays, the same branch-free function becomes one vectorised loop (16 faces per AVX-512
// instruction), which brings every weighting within 2x of area weighting (docs/benchmarks.md).
// It is the same arithmetic in the same order, so the terms are bitwise those of triangle_terms.
//
// Area and Uniform terms are a cross product and at most one square root: for them the scalar
// loop is faster than staging positions through the batch (measured, see vertex_normals.cpp).
#pragma once

#include <cstddef>
#include <cstdint>

#include "corner_terms.hpp"
#include "lanes.hpp"

namespace nk::detail {

template <Weighting W>
inline constexpr bool batch_pays = !(W == Weighting::Area || W == Weighting::Uniform);

struct alignas(64) TriangleBatch {
  static constexpr std::size_t capacity = 64;

  // Corner positions of each triangle, by coordinate.
  float x0[capacity], y0[capacity], z0[capacity];
  float x1[capacity], y1[capacity], z1[capacity];
  float x2[capacity], y2[capacity], z2[capacity];
  // Terms: direction, its length (0 for a zero-area face, whose other entries are then
  // meaningless), and one weight per corner.
  float dx[capacity], dy[capacity], dz[capacity], length[capacity];
  float w0[capacity], w1[capacity], w2[capacity];

  // Positions of `count` <= capacity triangles whose corner indices start at `indices`.
  void load(const Vec3* positions, const std::uint32_t* indices, std::size_t count) {
    load_from(positions, indices, 0, count);
  }

  // Triangles [begin, count) of load.
  void load_from(const Vec3* positions, const std::uint32_t* indices, std::size_t begin, std::size_t count) {
    for (std::size_t i = begin; i < count; ++i) {
      const Vec3 &p0 = positions[indices[3 * i]], &p1 = positions[indices[3 * i + 1]],
                 &p2 = positions[indices[3 * i + 2]];
      x0[i] = p0.x, y0[i] = p0.y, z0[i] = p0.z;
      x1[i] = p1.x, y1[i] = p1.y, z1[i] = p1.z;
      x2[i] = p2.x, y2[i] = p2.y, z2[i] = p2.z;
    }
  }

  // load, for triangles none of whose indices is the last vertex: each position read with one
  // 16-byte load (x, y, z and the next vertex's x), four triangles' corners transposed into
  // the arrays at a time -- 12 loads and 18 shuffles per four triangles instead of 36 scalar
  // loads and stores.
  void load_wide(const Vec3* positions, const std::uint32_t* indices, std::size_t count) {
    float* const xs[3] = {x0, x1, x2};
    float* const ys[3] = {y0, y1, y2};
    float* const zs[3] = {z0, z1, z2};
    std::size_t i = 0;
    for (; i + 4 <= count; i += 4)
      for (int k = 0; k < 3; ++k) {
        const Lanes corners[4] = {
            load_lanes(positions, indices[3 * i + k]), load_lanes(positions, indices[3 * i + 3 + k]),
            load_lanes(positions, indices[3 * i + 6 + k]), load_lanes(positions, indices[3 * i + 9 + k])};
        store_transposed(corners, xs[k] + i, ys[k] + i, zs[k] + i);
      }
    if (i < count) load_from(positions, indices, i, count);
  }

  template <Weighting W>
  void compute(std::size_t count, float scale) {
    for (std::size_t i = 0; i < count; ++i) {
      FaceTerms<3> t;
      const bool ok = triangle_terms<W>({x0[i], y0[i], z0[i]}, {x1[i], y1[i], z1[i]}, {x2[i], y2[i], z2[i]}, scale, t);
      dx[i] = t.direction.x, dy[i] = t.direction.y, dz[i] = t.direction.z;
      length[i] = ok ? t.direction_length : 0.0f;
      w0[i] = t.weight[0], w1[i] = t.weight[1], w2[i] = t.weight[2];
    }
  }

  Vec3 direction(std::size_t i) const { return {dx[i], dy[i], dz[i]}; }
  float weight(std::size_t i, int corner) const { return corner == 0 ? w0[i] : corner == 1 ? w1[i] : w2[i]; }
};

}  // namespace nk::detail

// Internal to src/core: four float lanes (the GCC and Clang vector extension), and the two moves
// every 16-byte path of the kernels makes with them: a Vec3 read with one 16-byte load, and four
// such reads transposed into structure-of-arrays form (record_sums.cpp, triangle_batch.hpp,
// closed_fans.cpp; docs/normals.md, Sums in 16-byte records).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "normalkit/mesh.hpp"

namespace nk::detail {

using Lanes = float __attribute__((vector_size(16)));

// array[v] as lanes (x, y, z, the next record's x): one 16-byte load, so array[v + 1] must exist.
inline Lanes load_lanes(const Vec3* array, std::uint32_t v) {
  Lanes p;
  std::memcpy(&p, array + v, sizeof p);
  return p;
}

// The four records r[0..3] transposed: lane j of x is r[j]'s lane 0, of y its lane 1, and so on.
struct Transposed {
  Lanes x, y, z, w;
};
inline Transposed transpose(const Lanes* r) {
  const Lanes ab = __builtin_shufflevector(r[0], r[1], 0, 4, 1, 5),
              cd = __builtin_shufflevector(r[2], r[3], 0, 4, 1, 5);
  const Lanes ab_zw = __builtin_shufflevector(r[0], r[1], 2, 6, 3, 7);
  const Lanes cd_zw = __builtin_shufflevector(r[2], r[3], 2, 6, 3, 7);
  return {__builtin_shufflevector(ab, cd, 0, 1, 4, 5), __builtin_shufflevector(ab, cd, 2, 3, 6, 7),
          __builtin_shufflevector(ab_zw, cd_zw, 0, 1, 4, 5), __builtin_shufflevector(ab_zw, cd_zw, 2, 3, 6, 7)};
}

// Lanes 0-2 of the four records r[0..3] as their x, y and z side by side, four floats each.
inline void store_transposed(const Lanes* r, float* xs, float* ys, float* zs) {
  const Transposed t = transpose(r);
  std::memcpy(xs, &t.x, sizeof t.x), std::memcpy(ys, &t.y, sizeof t.y), std::memcpy(zs, &t.z, sizeof t.z);
}

// Lanes 0-2 of the twelve records c[0..11] written to out as 36 consecutive floats (twelve
// Vec3s), with nine 16-byte stores instead of 36 scalar ones: every four records' x, y, z fill
// three lanes' worth (closed_fans.cpp and one_fan_vertices.cpp write corner normals so).
inline void store_packed_twelve(const Lanes* c, float* out) {
  for (std::size_t i = 0; i < 12; i += 4) {
    const Lanes l0 = __builtin_shufflevector(c[i], c[i + 1], 0, 1, 2, 4);
    const Lanes l1 = __builtin_shufflevector(c[i + 1], c[i + 2], 1, 2, 4, 5);
    const Lanes l2 = __builtin_shufflevector(c[i + 2], c[i + 3], 2, 4, 5, 6);
    std::memcpy(out + 3 * i, &l0, sizeof l0);
    std::memcpy(out + 3 * i + 4, &l1, sizeof l1);
    std::memcpy(out + 3 * i + 8, &l2, sizeof l2);
  }
}

}  // namespace nk::detail

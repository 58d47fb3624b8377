// Internal to src/core: four float lanes (the GCC and Clang vector extension), and the two moves
// every 16-byte path of the kernels makes with them: a Vec3 read with one 16-byte load, and four
// such reads transposed into structure-of-arrays form (record_sums.cpp, triangle_batch.hpp,
// closed_fans.cpp; docs/normals.md, Sums in 16-byte records).
#pragma once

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

// Lanes 0-2 of the four records r[0..3] as their x, y and z side by side, four floats each.
inline void store_transposed(const Lanes* r, float* xs, float* ys, float* zs) {
  const Lanes ab = __builtin_shufflevector(r[0], r[1], 0, 4, 1, 5),
              cd = __builtin_shufflevector(r[2], r[3], 0, 4, 1, 5);
  const Lanes ab_z = __builtin_shufflevector(r[0], r[1], 2, 6, 3, 7);
  const Lanes cd_z = __builtin_shufflevector(r[2], r[3], 2, 6, 3, 7);
  const Lanes x4 = __builtin_shufflevector(ab, cd, 0, 1, 4, 5), y4 = __builtin_shufflevector(ab, cd, 2, 3, 6, 7);
  const Lanes z4 = __builtin_shufflevector(ab_z, cd_z, 0, 1, 4, 5);
  std::memcpy(xs, &x4, sizeof x4), std::memcpy(ys, &y4, sizeof y4), std::memcpy(zs, &z4, sizeof z4);
}

}  // namespace nk::detail

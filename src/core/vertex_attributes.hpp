// Internal to src/core: what split_vertices, merge_identical_vertices and apply_weld share when
// they compare vertex attributes bit by bit and build a mesh's per-vertex arrays anew.
#pragma once

#include <bit>
#include <cstdint>
#include <span>
#include <vector>

#include "normalkit/mesh.hpp"

namespace nk::detail {

// Bits of a float or double with -0.0 as +0.0: equal bits <=> same value (NaNs compare by
// payload).
inline std::uint32_t canonical_bits(float value) { return value == 0.0f ? 0u : std::bit_cast<std::uint32_t>(value); }
inline std::uint64_t canonical_bits(double value) { return value == 0.0 ? 0u : std::bit_cast<std::uint64_t>(value); }

// Mixes 64 bits into well-spread 64 bits (the finaliser of MurmurHash3 / splitmix64).
inline std::uint64_t mix(std::uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}

// result[n] = values[new_to_old[n]].
template <typename T>
std::vector<T> gather(const std::vector<T>& values, std::span<const std::uint32_t> new_to_old) {
  std::vector<T> result(new_to_old.size());
  for (std::size_t n = 0; n < new_to_old.size(); ++n) result[n] = values[new_to_old[n]];
  return result;
}

// A per-vertex property gathered the same way; a list property's lists are copied whole.
inline void gather_property(Property& property, std::span<const std::uint32_t> new_to_old) {
  if (!property.is_list) {
    property.values = gather(property.values, new_to_old);
    return;
  }
  std::vector<double> values;
  std::vector<std::uint32_t> offsets{0};
  offsets.reserve(new_to_old.size() + 1);
  for (const std::uint32_t old_vertex : new_to_old) {
    const std::uint32_t begin = property.list_offsets[old_vertex], end = property.list_offsets[old_vertex + 1];
    values.insert(values.end(), property.values.begin() + begin, property.values.begin() + end);
    offsets.push_back(std::uint32_t(values.size()));
  }
  property.values = std::move(values);
  property.list_offsets = std::move(offsets);
}

}  // namespace nk::detail

// Internal to src/core: what split_vertices, merge_identical_vertices, apply_weld, flip_faces and
// renumber_faces share when they check a mesh's per-element arrays, compare vertex attributes bit
// by bit and build per-vertex or per-face arrays anew.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "normalkit/error.hpp"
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

// Whether a property holds one value, or one list, per element of `count` (vertices or faces).
inline bool holds_one_per_element(const Property& property, std::size_t count) {
  if (!property.is_list) return property.values.size() == count;
  return property.list_offsets.size() == count + 1 && property.list_offsets.back() == property.values.size() &&
         std::is_sorted(property.list_offsets.begin(), property.list_offsets.end());
}

// A per-corner stream (normal_indices, texcoord_indices) is empty or has one entry per corner;
// else nk::Error "CALLER: NAME has N entries, but there are M corners".
inline void require_per_corner(const std::vector<std::uint32_t>& values, std::size_t corners, const char* caller,
                               const char* name) {
  if (!values.empty() && values.size() != corners)
    throw Error(std::string(caller) + ": " + name + " has " + std::to_string(values.size()) +
                " entries, but there are " + std::to_string(corners) + " corners");
}

// A per-face array of `size` entries is empty or has one entry per face; else nk::Error "WHAT has
// N entries, but the mesh has M faces".
inline void require_per_face(std::size_t size, std::size_t faces, const std::string& what) {
  if (size != 0 && size != faces)
    throw Error(what + " has " + std::to_string(size) + " entries, but the mesh has " + std::to_string(faces) +
                " faces");
}

// The inverse of new_to_old, which must be a permutation of [0, count) of `elements` ("vertices",
// "faces"); else nk::Error naming the caller and the first entry that is out of range or repeated.
inline std::vector<std::uint32_t> inverse_permutation(std::span<const std::uint32_t> new_to_old, std::size_t count,
                                                      const char* caller, const char* elements) {
  constexpr std::uint32_t unset = 0xffffffffu;
  if (new_to_old.size() != count)
    throw Error(std::string(caller) + ": the order has " + std::to_string(new_to_old.size()) +
                " entries, but the mesh has " + std::to_string(count) + " " + elements);
  std::vector<std::uint32_t> old_to_new(count, unset);
  for (std::size_t n = 0; n < count; ++n) {
    const std::uint32_t old = new_to_old[n];
    if (old >= count || old_to_new[old] != unset)
      throw Error(std::string(caller) + ": entry " + std::to_string(n) + " of the order is " + std::to_string(old) +
                  (old >= count ? ", out of range" : ", which an earlier entry already names"));
    old_to_new[old] = std::uint32_t(n);
  }
  return old_to_new;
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

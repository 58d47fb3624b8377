// Internal to src/core: walking the faces of a block that reach into a task's vertex range
// (the scatters of vertex_normals.cpp and record_sums.cpp).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace nk::detail {

// True when a corner of triangle v lies in [first, end).
inline bool touches(const std::uint32_t* v, std::uint32_t first, std::uint32_t end) {
  return (v[0] >= first && v[0] < end) || (v[1] >= first && v[1] < end) || (v[2] >= first && v[2] < end);
}

// How many corners of faces [g, g_end) lie in [first, end): none, some or all of them. A task
// rescans every block that reaches into its vertex range, and on a mesh in first-use order most
// of such a block's faces are another range's, with a few that reach back to old vertices (on
// the 5.2 M sphere with 8 ranges, 1.37 block visits per block). One unsigned compare per index,
// which the compiler vectorises, lets the loops below skip those faces a group at a time instead
// of testing each, and the batched weightings no longer evaluate them at all
// (docs/benchmarks.md); a group wholly in the range needs no test of its corners.
enum class GroupReach { none, some, all };
inline GroupReach group_reach(const std::uint32_t* indices, std::size_t g, std::size_t g_end, std::uint32_t first,
                              std::uint32_t end) {
  const std::uint32_t span = end - first;
  std::uint32_t in = 0;
  for (std::size_t c = 3 * g; c < 3 * g_end; ++c) in += std::uint32_t(indices[c] - first < span);
  return in == 0 ? GroupReach::none : in == 3 * (g_end - g) ? GroupReach::all : GroupReach::some;
}

// True when a corner of faces [g, g_end) lies in [first, end).
inline bool group_touches(const std::uint32_t* indices, std::size_t g, std::size_t g_end, std::uint32_t first,
                          std::uint32_t end) {
  return group_reach(indices, g, g_end, first, end) != GroupReach::none;
}

// Calls visit(v), v the face's three indices, for each face of [face_begin, face_end) with a
// corner in [first, end) (every face when `inside`), in face order: 16 faces at a time through
// group_touches, then face by face.
template <typename Visit>
inline void for_touching_faces(const std::uint32_t* indices, std::size_t face_begin, std::size_t face_end, bool inside,
                               std::uint32_t first, std::uint32_t end, const Visit& visit) {
  constexpr std::size_t group = 16;
  for (std::size_t g = face_begin; g < face_end; g += group) {
    const std::size_t g_end = std::min(face_end, g + group);
    if (!inside && !group_touches(indices, g, g_end, first, end)) continue;
    for (std::size_t f = g; f < g_end; ++f) {
      const std::uint32_t* v = indices + 3 * f;
      if (inside || touches(v, first, end)) visit(v);
    }
  }
}

// for_touching_faces for a block that is not inside the range, telling each face's visit
// whether its whole group of 16 lies in the range: inside(v, n) for such a group, v the first
// face's indices and n its faces (no corner needs a test), tested(v) for each other face with a
// corner in the range.
template <typename Inside, typename Tested>
inline void for_touching_groups(const std::uint32_t* indices, std::size_t face_begin, std::size_t face_end,
                                std::uint32_t first, std::uint32_t end, const Inside& inside, const Tested& tested) {
  constexpr std::size_t group = 16;
  for (std::size_t g = face_begin; g < face_end; g += group) {
    const std::size_t g_end = std::min(face_end, g + group);
    const GroupReach reach = group_reach(indices, g, g_end, first, end);
    if (reach == GroupReach::none) continue;
    if (reach == GroupReach::all) {
      inside(indices + 3 * g, g_end - g);
      continue;
    }
    for (std::size_t f = g; f < g_end; ++f) {
      const std::uint32_t* v = indices + 3 * f;
      if (touches(v, first, end)) tested(v);
    }
  }
}

}  // namespace nk::detail

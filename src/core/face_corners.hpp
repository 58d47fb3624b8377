// Internal to src/core: a corner's two neighbours in its face, the other ends of the two face
// edges at its vertex (fan grouping, fan shapes, orientation repair).
#pragma once

#include <cstddef>
#include <cstdint>

namespace nk::detail {

struct CornerNeighbours {
  std::uint32_t next, previous;
};

// Corner k of the face whose `size` corner indices start at `face`.
inline CornerNeighbours corner_neighbours(const std::uint32_t* face, std::size_t size, std::size_t k) {
  return {face[k + 1 == size ? 0 : k + 1], face[k == 0 ? size - 1 : k - 1]};
}

}  // namespace nk::detail

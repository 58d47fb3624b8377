// Internal to src/core: what corner normals keep in a Topology between calls
// (Topology::corner_cache). Created by Topology::build and shared by copies of the Topology,
// which have the same indices.
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include "normalkit/huge_pages.hpp"
#include "normalkit/mesh.hpp"

namespace nk {

struct CornerCache {
  // Per vertex: its fan shape (one_fan_vertices.hpp), a property of the indices, worked out once.
  std::once_flag shapes_once;
  std::vector<std::uint8_t> shapes;

  // Scratch of the one-fan shortcut, one vertex normal and one flag per vertex: kept so that
  // the per-frame call does not fault in fresh pages each time (on the VMs measured, ~10 ms
  // for the 31 MB of the 5.2 M-triangle sphere). One call at a time holds it; a concurrent call
  // over the same Topology allocates its own.
  std::mutex scratch_mutex;
  LargeBuffer<Vec3> axis;
  LargeBuffer<std::uint8_t> grouped;
};

}  // namespace nk

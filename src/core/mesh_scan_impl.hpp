// Template part of mesh_scan.hpp.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace nk::detail {

template <typename Body>
void for_chunks(std::size_t count, std::size_t faces, std::size_t grain, const Body& body) {
  if (faces < parallel_face_threshold) return body(std::size_t(0), count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, grain),
                    [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

template <typename Body>
void for_partition(const VertexPartition& partition, const Body& body) {
  if (partition.ranges == 1) {
    body(std::size_t(0), partition.first(0), partition.end(0));
    return;
  }
  tbb::parallel_for(
      std::size_t(0), partition.ranges, [&](std::size_t r) { body(r, partition.first(r), partition.end(r)); },
      tbb::simple_partitioner());
}

template <typename Body>
void for_vertex_ranges(std::size_t vertex_count, std::size_t face_count, const BlockBounds& bounds, const Body& body) {
  for_partition(vertex_partition(vertex_count, face_count, bounds),
                [&](std::size_t, std::uint32_t first, std::uint32_t end) { body(first, end); });
}

}  // namespace nk::detail

// Template part of mesh_scan.hpp.
#pragma once

#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace nk::detail {

template <typename Body>
void for_chunks(std::size_t count, std::size_t faces, std::size_t grain, const Body& body) {
  if (faces < parallel_face_threshold) return body(std::size_t(0), count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, grain),
                    [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

template <typename Body>
void for_vertex_ranges(std::size_t vertex_count, std::size_t face_count, const BlockBounds& bounds, const Body& body) {
  const std::size_t threads = std::size_t(std::max(1, tbb::this_task_arena::max_concurrency()));
  if (threads == 1 || face_count < parallel_face_threshold) {
    body(std::uint32_t(0), std::uint32_t(vertex_count));
    return;
  }
  const std::size_t ranges = vertex_range_count(vertex_count, bounds, threads);
  tbb::parallel_for(
      std::size_t(0), ranges,
      [&](std::size_t r) {
        const std::size_t first = vertex_count * r / ranges;
        const std::size_t end = vertex_count * (r + 1) / ranges;
        body(std::uint32_t(first), std::uint32_t(end));
      },
      tbb::simple_partitioner());
}

}  // namespace nk::detail

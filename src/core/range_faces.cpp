// See range_faces.hpp.
#include "range_faces.hpp"

#include <algorithm>
#include <atomic>

#include <tbb/parallel_for.h>

#include "touching_faces.hpp"

namespace nk::detail {

RangeFaces list_range_faces(const MeshView& mesh, const BlockBounds& bounds, const VertexPartition& partition,
                            std::size_t max_faces) {
  RangeFaces listed;
  if (partition.ranges <= 1) return listed;
  const std::size_t faces = mesh.face_count();
  const std::uint32_t* indices = mesh.indices.data();
  std::vector<std::vector<std::uint32_t>> per_range(partition.ranges);
  std::atomic<std::size_t> total{0};  // so far, over all ranges: the lists stop growing beyond max_faces
  tbb::parallel_for(std::size_t(0), partition.ranges, [&](std::size_t r) {
    const std::uint32_t first = partition.first(r), end = partition.end(r);
    std::vector<std::uint32_t>& list = per_range[r];
    for (std::size_t b = 0; b < bounds.block_count(); ++b) {
      if (!block_touches(bounds, b, first, end) || block_inside(bounds, b, first, end)) continue;
      const std::size_t before = list.size();
      const std::size_t face_end = std::min(faces, (b + 1) * faces_per_block);
      for_touching_faces(indices, b * faces_per_block, face_end, false, first, end,
                         [&](const std::uint32_t* v) { list.push_back(std::uint32_t((v - indices) / 3)); });
      if (total.fetch_add(list.size() - before) + list.size() - before > max_faces) return;
    }
  });
  if (total.load() > max_faces) return listed;
  listed.partition = partition;
  listed.offsets.assign(partition.ranges + 1, 0);
  for (std::size_t r = 0; r < partition.ranges; ++r)
    listed.offsets[r + 1] = listed.offsets[r] + std::uint32_t(per_range[r].size());
  listed.faces.resize(total);
  tbb::parallel_for(std::size_t(0), partition.ranges, [&](std::size_t r) {
    std::copy(per_range[r].begin(), per_range[r].end(), listed.faces.begin() + listed.offsets[r]);
  });
  return listed;
}

}  // namespace nk::detail

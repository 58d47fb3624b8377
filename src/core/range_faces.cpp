// See range_faces.hpp.
#include "range_faces.hpp"

#include <algorithm>
#include <atomic>

#include <tbb/parallel_for.h>

#include "touching_faces.hpp"

namespace nk::detail {

namespace {

// Appends the spans of faces [face_begin, face_end) with a corner in [first, end), 16 faces at a
// time through group_reach (a group of none is skipped, a group of all extends a whole span).
void list_block_spans(const std::uint32_t* indices, std::size_t face_begin, std::size_t face_end, std::uint32_t first,
                      std::uint32_t end, std::vector<FaceSpan>& spans) {
  constexpr std::size_t group = 16;
  bool open = false;  // whether spans.back() ends where the next face begins
  const auto add = [&](std::size_t f, std::size_t f_end, bool whole) {
    if (open && spans.back().whole == whole)
      spans.back().end = std::uint32_t(f_end);
    else
      spans.push_back({std::uint32_t(f), std::uint32_t(f_end), whole});
    open = true;
  };
  for (std::size_t g = face_begin; g < face_end; g += group) {
    const std::size_t g_end = std::min(face_end, g + group);
    const GroupReach reach = group_reach(indices, g, g_end, first, end);
    if (reach != GroupReach::some) {
      if (reach == GroupReach::all) add(g, g_end, true);
      open = reach == GroupReach::all;
      continue;
    }
    for (std::size_t f = g; f < g_end; ++f) {
      const GroupReach face = group_reach(indices, f, f + 1, first, end);
      if (face == GroupReach::none)
        open = false;
      else
        add(f, f + 1, face == GroupReach::all);
    }
  }
}

}  // namespace

RangeFaces list_range_faces(const MeshView& mesh, const BlockBounds& bounds, const VertexPartition& partition,
                            std::size_t max_spans) {
  RangeFaces listed;
  if (partition.ranges <= 1) return listed;
  const std::size_t faces = mesh.face_count();
  const std::uint32_t* indices = mesh.indices.data();
  std::vector<std::vector<FaceSpan>> per_range(partition.ranges);
  std::atomic<std::size_t> total{0};  // so far, over all ranges: the lists stop growing beyond max_spans
  tbb::parallel_for(std::size_t(0), partition.ranges, [&](std::size_t r) {
    const std::uint32_t first = partition.first(r), end = partition.end(r);
    std::vector<FaceSpan>& list = per_range[r];
    for (std::size_t b = 0; b < bounds.block_count(); ++b) {
      if (!block_touches(bounds, b, first, end) || block_inside(bounds, b, first, end)) continue;
      const std::size_t before = list.size();
      list_block_spans(indices, b * faces_per_block, std::min(faces, (b + 1) * faces_per_block), first, end, list);
      if (total.fetch_add(list.size() - before) + list.size() - before > max_spans) return;
    }
  });
  if (total.load() > max_spans) return listed;
  listed.partition = partition;
  listed.offsets.assign(partition.ranges + 1, 0);
  for (std::size_t r = 0; r < partition.ranges; ++r)
    listed.offsets[r + 1] = listed.offsets[r] + std::uint32_t(per_range[r].size());
  listed.spans.resize(total);
  tbb::parallel_for(std::size_t(0), partition.ranges, [&](std::size_t r) {
    std::copy(per_range[r].begin(), per_range[r].end(), listed.spans.begin() + listed.offsets[r]);
  });
  return listed;
}

}  // namespace nk::detail

// See vertex_order.hpp.
#include "vertex_order.hpp"

#include <algorithm>
#include <limits>
#include <vector>

#include "mesh_scan.hpp"
#include "normalkit/huge_pages.hpp"

namespace nk::detail {

bool visits_vertices_poorly(const MeshView& mesh) {
  constexpr std::size_t cached_vertices = std::size_t(1) << 16, run_shift = 4, samples = 16;
  const std::size_t vertices = mesh.vertex_count(), faces = mesh.face_count();
  if (vertices < cached_vertices || faces == 0) return false;
  const std::size_t blocks = (faces + faces_per_block - 1) / faces_per_block;
  const std::size_t step = std::max<std::size_t>(1, blocks / samples);
  std::vector<std::uint8_t> seen((vertices >> run_shift) + 1, 0);
  std::size_t runs = 0, sampled = 0;
  for (std::size_t b = 0; b < blocks; b += step, ++sampled) {
    const std::size_t begin = mesh.face_begin(b * faces_per_block);
    const auto corners =
        mesh.indices.subspan(begin, mesh.face_begin(std::min(faces, (b + 1) * faces_per_block)) - begin);
    for (const std::uint32_t v : corners) {
      runs += seen[v >> run_shift] == 0;
      seen[v >> run_shift] = 1;
    }
    for (const std::uint32_t v : corners) seen[v >> run_shift] = 0;  // cheaper than clearing all
  }
  return runs > sampled * (faces_per_block / 4);
}

void first_use_order(std::span<const std::uint32_t> indices, std::size_t vertex_count,
                     std::span<std::uint32_t> new_to_old, std::span<std::uint32_t> renumbered) {
  constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  // Huge pages and no zeroing pass: filled below.
  const LargeBuffer<std::uint32_t> old_to_new = make_large_buffer<std::uint32_t>(vertex_count);
  std::fill(old_to_new.get(), old_to_new.get() + vertex_count, none);
  std::uint32_t next = 0;
  const bool renumber = !renumbered.empty();
  // Branch-free: on a scattered mesh whether a corner's vertex is new is a coin toss, and the
  // mispredictions cost more than the stores (measured 2x on a shuffled 5.2M-triangle sphere).
  std::uint32_t discard = 0;
  for (std::size_t c = 0; c < indices.size(); ++c) {
    const std::uint32_t v = indices[c];
    const std::uint32_t seen = old_to_new[v];
    const bool fresh = seen == none;
    const std::uint32_t n = fresh ? next : seen;
    old_to_new[v] = n;
    *(fresh ? &new_to_old[n] : &discard) = v;
    next += fresh;
    if (renumber) renumbered[c] = n;
  }
  for (std::size_t v = 0; v < vertex_count; ++v)
    if (old_to_new[v] == none) new_to_old[next++] = std::uint32_t(v);
}

}  // namespace nk::detail

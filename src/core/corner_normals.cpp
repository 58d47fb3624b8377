// Corner normals: the normalised weighted sum over each smooth fan (smooth_fans.hpp).
//
// One pass over the vertices, each alone: gather its corners from the Topology CSR with their
// terms (direction, unit normal or 2A n as the weighting wants, times the corner's weight:
// corner_terms.hpp, evaluated chunk by chunk: fan_terms.hpp), split them into fans, sum each
// fan's terms in ascending corner order, normalise, and write the result to the fan's corners.
// Every corner belongs to one vertex, so tasks never write the same element and no order
// depends on the thread count: the result is bitwise the same for 1, 2 and N threads, and for
// a vertex that is one fan it is bitwise nk::vertex_normals (same terms, same order, same
// normalisation and fallbacks).
#include "normalkit/corners.hpp"

#include <string>

#include "closed_fans.hpp"
#include "fan_terms.hpp"
#include "normalkit/error.hpp"
#include "normalkit/topology.hpp"
#include "one_fan_vertices.hpp"
#include "smooth_fans.hpp"

namespace nk::detail {
namespace {

// The normal of the fan rooted at slot r from its sum and the sum of its terms' magnitudes.
// Mirrors finish_vertex_normals: isolated -> (0,0,0), cancelled -> the largest-magnitude term's
// face (first in corner order on ties), else sum / |sum|.
Vec3 finish_fan(const FanScratch& s, std::uint32_t r, Vec3 sum, float total, FanCounts& counts) {
  ++counts.fans;
  const SumDecision d = decide_sum(length(sum), total);
  if (d.isolated) {
    ++counts.isolated;
    return {};
  }
  if (d.cancelled) {
    ++counts.cancelled;
    float best = -1;
    Vec3 normal;
    for (std::size_t i = r; i < s.size(); ++i) {
      const FanSlot& slot = s.slots[i];
      if (s.root[i] != r || !slot.usable) continue;
      const float magnitude = slot.length * slot.weight;
      if (magnitude > best) best = magnitude, normal = slot.direction * (1.0f / slot.length);
    }
    return normal;
  }
  return sum * d.factor;
}

// The fan normals of one vertex, left at each fan's root slot in scratch.sums.
void fan_normals(FanScratch& s, FanCounts& counts) {
  const std::size_t n = s.size();
  bool one_fan = true;
  for (std::size_t i = 0; i < n; ++i) one_fan &= s.root[i] == 0;
  if (one_fan) {  // the common case: no sharp edge at this vertex
    Vec3 sum;
    float total = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const FanSlot& slot = s.slots[i];
      if (!slot.usable) continue;
      sum += slot.direction * slot.weight;
      total += slot.length * slot.weight;
    }
    s.sums[0] = finish_fan(s, 0, sum, total, counts);
    return;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (s.root[i] == i) s.sums[i] = Vec3{}, s.magnitudes[i] = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const FanSlot& slot = s.slots[i];
    if (!slot.usable) continue;
    const std::uint32_t r = s.root[i];
    s.sums[r] += slot.direction * slot.weight;
    s.magnitudes[r] += slot.length * slot.weight;
  }
  for (std::uint32_t r = 0; r < n; ++r)
    if (s.root[r] == r) s.sums[r] = finish_fan(s, r, s.sums[r], s.magnitudes[r], counts);
}

// Fans without normals: count them and those without a usable face.
void count_fans(const FanScratch& s, FanCounts& counts) {
  const std::size_t n = s.size();
  for (std::size_t r = 0; r < n; ++r) {
    if (s.root[r] != r) continue;
    ++counts.fans;
    bool any_usable = false;
    for (std::size_t i = r; i < n; ++i) any_usable |= s.root[i] == r && s.slots[i].usable;
    counts.isolated += !any_usable;
  }
}

}  // namespace

void group_and_write(std::uint32_t v, const SharpRules& rules, FanScratch& s, FanCounts& counts,
                     std::span<Vec3> normals) {
  group_fans(v, rules, s, counts);
  fan_normals(s, counts);
  for (std::size_t i = 0; i < s.size(); ++i) normals[s.slots[i].corner] = s.sums[s.root[i]];
}

FanCounts group_vertices(const Topology& topology, std::span<const Vec3> positions, Weighting weighting, float scale,
                         const SharpRules& rules, std::span<Vec3> normals, std::span<std::uint32_t> fan_of_corner,
                         bool all, std::span<const std::uint32_t> only) {
  auto per_vertex = [&](std::uint32_t v, FanScratch& s, FanCounts& c) {
    if (!normals.empty()) {
      group_and_write(v, rules, s, c, normals);
    } else {
      group_fans(v, rules, s, c);
      count_fans(s, c);
    }
    if (!fan_of_corner.empty())
      for (std::size_t i = 0; i < s.size(); ++i) fan_of_corner[s.slots[i].corner] = s.slots[s.root[i]].corner;
  };
  return with_evaluator(topology.view(positions), weighting, scale, [&](const auto& evaluate) {
    return for_vertices<FanScratch>(topology, evaluate, rules.crease, all, only, per_vertex);
  });
}

CornerDiagnostics corner_diagnostics(const FanCounts& counts, const SharpRules& rules, std::size_t welded_vertices,
                                     bool strict) {
  CornerDiagnostics diagnostics;
  report(counts, rules, diagnostics);
  diagnostics.welded_vertices = welded_vertices;
  if (strict && diagnostics.total() != 0)
    throw Error("strict: " + std::to_string(diagnostics.degenerate_faces) + " degenerate faces, " +
                std::to_string(diagnostics.isolated_fans) + " fans of zero-area faces only, " +
                std::to_string(diagnostics.cancelled_fans) + " fans whose normal sum cancels");
  return diagnostics;
}

// Both public functions: fans always, normals when `normals` is not empty, fan ids when
// `fan_of_corner` is not empty.
CornerDiagnostics corner_pass(const Topology& topology, std::span<const Vec3> positions, Weighting weighting,
                              const CornerOptions& options, std::span<Vec3> normals,
                              std::span<std::uint32_t> fan_of_corner, bool shortcut) {
  check_position_count(positions.size(), topology.vertex_count());
  const SharpRules rules = prepare_sharp_rules(options.sharp, topology);
  FanCounts counts;
  if (shortcut && one_fan_shortcut_applies(rules)) {
    // Most vertices are one fan: they get their vertex normal without grouping
    // (one_fan_vertices.hpp); the grouping decides the rest. The vertex normals check the
    // positions (per_frame_normals: under area weighting while they sum) and give their scale.
    float scale = 0;
    const OneFanResult done = one_fan_shortcut(topology, positions, scale, weighting, rules, normals, fan_of_corner);
    counts = group_vertices(topology, positions, weighting, scale, rules, normals, fan_of_corner, false, done.grouped);
    counts.fans += done.fans;
    counts.edges.boundary += done.boundary_edges;
  } else {
    const float scale = check_positions(positions);
    counts = group_vertices(topology, positions, weighting, scale, rules, normals, fan_of_corner, true, {});
  }
  return corner_diagnostics(counts, rules, topology.welded_vertices(), options.strict);
}
}  // namespace nk::detail

namespace nk {

CornerDiagnostics corner_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                                 const CornerOptions& options) {
  detail::check_output_size(out.size(), topology.corner_count(), "corners");
  return detail::corner_pass(topology, positions, options.weighting, options, out, {}, true);
}

CornerDiagnostics corner_normals(const MeshView& mesh, std::span<Vec3> out, const CornerOptions& options) {
  if (const auto done = detail::corner_normals_without_topology(mesh, out, options)) return *done;
  const Topology topology = Topology::build_borrowing(mesh, {.weld = options.weld});
  return corner_normals(topology, mesh.positions, out, options);
}

std::vector<Vec3> corner_normals(const MeshView& mesh, const CornerOptions& options) {
  std::vector<Vec3> out(mesh.indices.size());
  corner_normals(mesh, out, options);
  return out;
}

// Fans need no weights: the cheapest weighting gives the same unit normals and zero-area tests.
CornerDiagnostics corner_fans(const Topology& topology, std::span<const Vec3> positions,
                              std::span<std::uint32_t> fan_of_corner, const CornerOptions& options) {
  detail::check_output_size(fan_of_corner.size(), topology.corner_count(), "corners");
  return detail::corner_pass(topology, positions, Weighting::Uniform, options, {}, fan_of_corner, true);
}

CornerDiagnostics corner_fans(const MeshView& mesh, std::span<std::uint32_t> fan_of_corner,
                              const CornerOptions& options) {
  const Topology topology = Topology::build_borrowing(mesh, {.weld = options.weld});
  return corner_fans(topology, mesh.positions, fan_of_corner, options);
}

}  // namespace nk

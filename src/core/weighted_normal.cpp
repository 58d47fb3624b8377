// Weighted normals with the rule of Blender's Weighted Normal modifier.
//
// Source: the Blender manual (Modifiers > Normals > Weighted Normal) and the behaviour of
// MOD_weighted_normal.cc as published, re-derived here, not copied. Blender visits the corners
// of the whole mesh in descending order of their mode value m (face area, corner angle, or
// their product) and adds each to its vertex (or, with Keep Sharp, its smooth fan); a corner
// starts a new rank of that vertex when its value is more than the threshold below the value
// that started the current rank, and it adds m * k^-rank times its unit face normal. With Face
// Influence a stronger face resets the vertex, so only the strongest faces are left.
//
// Here each vertex (fan) sorts its own corners, which gives the same ranks, with ties broken
// by corner index instead of by an unstable qsort, so the result is deterministic. The sums
// run in double: k^-rank spans many orders of magnitude (k = 32767 at weight 100).
#include <cmath>
#include <string>

#include "fan_terms.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/topology.hpp"
#include "smooth_fans.hpp"

namespace nk {

double weighted_normal_base(int weight) {
  if (weight < 1 || weight > 100)
    throw Error("weighted normal weight must be in 1..100, but is " + std::to_string(weight));
  if (weight == 100) return 32767.0;
  if (weight == 1) return 1.0 / 32767.0;
  // Blender: k = weight / 50, replaced by (k - 1) * 25 when that exceeds 1, i.e. from 53 on.
  if (weight >= 53) return (weight - 50) / 2.0;
  return weight / 50.0;
}

}  // namespace nk

namespace nk::detail {
namespace {

struct RankedTerm {
  double value = 0;  // m of the corner
  std::uint32_t slot = 0;
  int rank = 0;
  double weight = 0;
};

struct WeightedScratch : FanScratch {
  std::vector<RankedTerm> terms;
};

// The slots carry AreaAngle terms: direction N = 2 A scale^2 n, length |N|, weight = the corner
// angle (reflex corners of polygons measured inside). Scale is a power of two, so the area in
// model units, |N| / (2 scale^2), is exact in double.
double mode_value(WeightedNormalMode mode, double to_area, const FanSlot& slot) {
  switch (mode) {
    case WeightedNormalMode::FaceArea: return double(slot.length) * to_area;
    case WeightedNormalMode::CornerAngle: return slot.weight;
    case WeightedNormalMode::FaceAreaAndAngle: return double(slot.length) * to_area * slot.weight;
  }
  return 0;
}

// The normal of the fan rooted at slot r, from Blender's rule (top of this file).
Vec3 weighted_fan_normal(const WeightedNormalOptions& options, double base, double to_area, WeightedScratch& s,
                         std::uint32_t r, FanCounts& counts) {
  const std::size_t n = s.size();
  // Face influence: only the strongest usable faces of the fan take part.
  int strongest = 0;
  if (!options.face_strength.empty())
    for (std::size_t i = r; i < n; ++i)
      if (s.root[i] == r && s.slots[i].usable)
        strongest = std::max(strongest, int(options.face_strength[s.slots[i].face]));
  s.terms.clear();
  for (std::uint32_t i = r; i < n; ++i) {
    const FanSlot& slot = s.slots[i];
    if (s.root[i] != r || !slot.usable) continue;
    if (!options.face_strength.empty() && options.face_strength[slot.face] != strongest) continue;
    s.terms.push_back({mode_value(options.mode, to_area, slot), i, 0, 0});
  }
  if (s.terms.empty()) {
    ++counts.isolated;
    return {};
  }
  std::sort(s.terms.begin(), s.terms.end(), [](const RankedTerm& a, const RankedTerm& b) {
    return a.value != b.value ? a.value > b.value : a.slot < b.slot;
  });
  // Ranks: a new one starts when the value falls more than the threshold below its leader.
  double leader = s.terms.front().value;
  int rank = 0;
  for (RankedTerm& term : s.terms) {
    if (leader - term.value > double(options.threshold)) ++rank, leader = term.value;
    term.rank = rank;
  }
  // m * k^-rank, scaled by k^max_rank when k < 1 so that no power overflows (the common factor
  // does not change the direction).
  const int shift = base < 1 ? rank : 0;
  double total = 0, x = 0, y = 0, z = 0;
  for (RankedTerm& term : s.terms) {
    term.weight = term.value * std::pow(base, double(shift - term.rank));
    const Vec3& normal = s.slots[term.slot].unit;
    x += term.weight * normal.x, y += term.weight * normal.y, z += term.weight * normal.z;
    total += term.weight;
  }
  const double sum_length = std::sqrt(x * x + y * y + z * z);
  if (!(total > 0)) {
    ++counts.isolated;
    return {};
  }
  if (!(sum_length > double(cancellation_threshold) * total)) {
    ++counts.cancelled;
    const RankedTerm* best = &s.terms.front();
    for (const RankedTerm& term : s.terms)
      if (term.weight > best->weight || (term.weight == best->weight && term.slot < best->slot)) best = &term;
    return s.slots[best->slot].unit;
  }
  return {float(x / sum_length), float(y / sum_length), float(z / sum_length)};
}

}  // namespace
}  // namespace nk::detail

namespace nk {

CornerDiagnostics weighted_normals(const Topology& topology, std::span<const Vec3> positions, std::span<Vec3> out,
                                   const WeightedNormalOptions& options) {
  detail::check_position_count(positions.size(), topology.vertex_count());
  detail::check_output_size(out.size(), topology.corner_count(), "corners");
  if (!options.face_strength.empty() && options.face_strength.size() != topology.face_count())
    throw Error("face_strength has " + std::to_string(options.face_strength.size()) + " entries, but the mesh has " +
                std::to_string(topology.face_count()) + " faces");
  if (!(options.threshold >= 0) || !std::isfinite(options.threshold))
    throw Error("weighted normal threshold must be finite and >= 0, but is " + std::to_string(options.threshold));
  const double base = weighted_normal_base(options.weight);
  const float scale = detail::check_positions(positions);
  const detail::SharpRules rules = detail::prepare_sharp_rules(options.sharp, topology);

  const double to_area = 0.5 / (double(scale) * double(scale));

  auto per_vertex = [&](std::uint32_t v, detail::WeightedScratch& s, detail::FanCounts& c) {
    if (options.keep_sharp) {
      detail::group_fans(v, rules, s, c);
    } else {
      std::fill(s.root.begin(), s.root.begin() + std::ptrdiff_t(s.size()), 0u);  // the whole vertex is one group
    }
    for (std::uint32_t r = 0; r < s.size(); ++r) {
      if (s.root[r] != r) continue;
      ++c.fans;
      s.sums[r] = detail::weighted_fan_normal(options, base, to_area, s, r, c);
    }
    for (std::size_t i = 0; i < s.size(); ++i) out[s.slots[i].corner] = s.sums[s.root[i]];
  };
  const detail::FanCounts counts =
      detail::with_evaluator(topology.view(positions), Weighting::AreaAngle, scale, [&](const auto& evaluate) {
        return detail::for_each_vertex<detail::WeightedScratch>(topology, evaluate, true, per_vertex);
      });
  CornerDiagnostics diagnostics;
  detail::report(counts, rules, diagnostics);
  if (!options.keep_sharp) diagnostics.edges.unmatched_listed = 0;
  diagnostics.welded_vertices = topology.welded_vertices();
  if (options.strict && diagnostics.total() != 0)
    throw Error("strict: " + std::to_string(diagnostics.degenerate_faces) + " degenerate faces, " +
                std::to_string(diagnostics.isolated_fans) + " vertices or fans without a usable face, " +
                std::to_string(diagnostics.cancelled_fans) + " whose normal sum cancels");
  return diagnostics;
}

CornerDiagnostics weighted_normals(const MeshView& mesh, std::span<Vec3> out, const WeightedNormalOptions& options) {
  const Topology topology = Topology::build_borrowing(mesh, {.weld = options.weld});
  return weighted_normals(topology, mesh.positions, out, options);
}

std::vector<Vec3> weighted_normals(const MeshView& mesh, const WeightedNormalOptions& options) {
  std::vector<Vec3> out(mesh.indices.size());
  weighted_normals(mesh, out, options);
  return out;
}

}  // namespace nk

// Corner normals from scratch without a Topology where every vertex is one closed fan
// (closed_fans.hpp: the method and its error bounds).
#include "closed_fans.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "corner_terms.hpp"
#include "mesh_scan.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/topology.hpp"
#include "one_fan_vertices.hpp"
#include "smooth_fans.hpp"
#include "vertex_order.hpp"
#include "vertex_sums.hpp"

namespace nk::detail {
namespace {

// Vertices with this many corners or more are grouped: the bound on the angle sum's error.
constexpr std::uint32_t max_corners = 4096;
constexpr std::uint32_t marked_bit = 0x80000000u;
// sqrt(x^2 + y^2) >= 1% of |e1| |e2|, on squares.
constexpr float min_projected_squared = 1e-4f;
constexpr float two_pi = 2 * std::numbers::pi_v<float>;
// At most 1/8 of the vertices grouped: they get corner lists of their own, not a Topology.
constexpr std::size_t few_grouped_divisor = 8;

// splitmix64's output function (Steele, Lea and Flood, "Fast splittable pseudorandom number
// generators", OOPSLA 2014): a bijection of 64-bit integers whose outputs look independent.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Per vertex: the sums of step 2 (closed_fans.hpp). 16 bytes, one cache line access a corner.
struct FanSums {
  std::uint64_t link;
  float angle;
  // The corner count, and marked_bit once a corner failed a test: one read-modify-write for
  // both. (A count reaching bit 31 would set it too, which only groups the vertex.)
  std::uint32_t state;
};

// What one vertex range found.
struct RangeResult {
  std::uint32_t first = 0;
  std::vector<std::uint32_t> grouped;
  std::size_t fans = 0;
};

// The per-corner tests, angles and link terms of up to 64 faces, as structure of arrays so
// that the branch-free arithmetic (fast_angle, the mixer) becomes one vectorised loop over the
// faces; one corner at a time it was latency-bound scalar code, 4x the time of the
// vertex-normal scatter.
struct alignas(64) CornerBatch {
  static constexpr std::size_t capacity = 64;
  // Positions and vertex normals of corners 0, 1, 2 of each face, and its indices.
  float x[3][capacity], y[3][capacity], z[3][capacity];
  float ux[3][capacity], uy[3][capacity], uz[3][capacity];
  std::uint32_t index[3][capacity];
  // Per corner: the tests passed (usable face inside the cone, long enough projection), the
  // projected angle and h(next) - h(previous).
  std::uint8_t ok[3][capacity];
  float angle[3][capacity];
  std::uint64_t link[3][capacity];

  // Also writes each corner's u to out[3 i + k] when out is not null.
  void load(const Vec3* positions, const Vec3* axis, const std::uint32_t* indices, std::size_t count, Vec3* out) {
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t v = indices[3 * i + k];
        const Vec3 p = positions[v], u = axis[v];
        if (out) out[3 * i + k] = u;
        x[k][i] = p.x, y[k][i] = p.y, z[k][i] = p.z;
        ux[k][i] = u.x, uy[k][i] = u.y, uz[k][i] = u.z;
        index[k][i] = v;
      }
  }

  void compute(std::size_t count, float scale, float cone_cos2) {
    for (std::size_t i = 0; i < count; ++i) {
      const Vec3 p0{x[0][i], y[0][i], z[0][i]}, p1{x[1][i], y[1][i], z[1][i]}, p2{x[2][i], y[2][i], z[2][i]};
      // The usable test of one_fan_vertices.cpp's face_direction, on the same expression.
      const Vec3 a = (p1 - p0) * scale, b = (p2 - p0) * scale, d = (p2 - p1) * scale;
      const Vec3 normal = cross(a, b);
      const float squared = dot(normal, normal);
      const std::uint64_t h0 = mix(index[0][i]), h1 = mix(index[1][i]), h2 = mix(index[2][i]);
      // Corner k's edges to its next and previous vertices; corner 2's are -b, -d, whose
      // products are those of b, d.
      corner(0, i, a, b, normal, squared, cone_cos2, h1 - h2);
      corner(1, i, d, a * -1.0f, normal, squared, cone_cos2, h2 - h0);
      corner(2, i, b, d, normal, squared, cone_cos2, h0 - h1);
    }
  }

  void corner(std::size_t k, std::size_t i, const Vec3& e1, const Vec3& e2, const Vec3& normal, float squared,
              float cone_cos2, std::uint64_t link_term) {
    const Vec3 u{ux[k][i], uy[k][i], uz[k][i]};
    const float along = dot(normal, u);
    const float across = dot(e1, e2) - dot(u, e1) * dot(u, e2);
    // & rather than &&: no branch, so that the loop vectorises. The cone test is
    // one_fan_vertices.cpp's within_cone on the same expressions.
    ok[k][i] = std::uint8_t((squared > 0) & (along > 0) & (along * along >= cone_cos2 * squared) &
                            (across * across + along * along >= min_projected_squared * dot(e1, e1) * dot(e2, e2)));
    angle[k][i] = fast_angle(std::max(along, 0.0f), across);
    link[k][i] = link_term;
  }
};

struct FacePass {
  const Vec3* positions;
  const std::uint32_t* indices;
  const Vec3* axis;
  Vec3* out;
  FanSums* sums;
  float scale, cone_cos2;

  // Faces [face_begin, face_end): every corner whose vertex is in [first, end_vertex), all of
  // them when `inside`.
  void run(std::size_t face_begin, std::size_t face_end, bool inside, std::uint32_t first, std::uint32_t end_vertex,
           CornerBatch& batch) const {
    const FacePass p = *this;  // on the stack: stores through out and sums cannot alias it
    for (std::size_t f0 = face_begin; f0 < face_end; f0 += CornerBatch::capacity) {
      const std::size_t count = std::min(CornerBatch::capacity, face_end - f0);
      // Inside a block owned whole, the corners get their normals as they are loaded.
      batch.load(p.positions, p.axis, p.indices + 3 * f0, count, inside ? p.out + 3 * f0 : nullptr);
      batch.compute(count, p.scale, p.cone_cos2);
      for (std::size_t i = 0; i < count; ++i)
        for (std::size_t k = 0; k < 3; ++k) {
          const std::uint32_t v = batch.index[k][i];
          if (!inside && !(v >= first && v < end_vertex)) continue;
          if (!inside) p.out[3 * (f0 + i) + k] = p.axis[v];
          FanSums& s = p.sums[v];
          s.state = (s.state + 1) | (marked_bit * std::uint32_t(batch.ok[k][i] ^ 1));
          s.angle += batch.angle[k][i];
          s.link += batch.link[k][i];
        }
    }
  }
};

// Step 2 and 3 over the vertex range [first, end).
// grouped[v] is set to whether v is left to the grouping.
RangeResult scan_range(const FacePass& pass, const MeshView& mesh, const BlockBounds& bounds, std::uint32_t first,
                       std::uint32_t end, std::uint8_t* grouped) {
  std::fill(pass.sums + first, pass.sums + end, FanSums{});  // first touch on the thread that uses it
  const std::size_t faces = mesh.face_count();
  const bool owns_all = first == 0 && end == mesh.vertex_count();
  CornerBatch batch;
  for (std::size_t b = 0; b < bounds.block_count(); ++b) {
    if (!block_touches(bounds, b, first, end)) continue;
    const std::size_t face_begin = b * faces_per_block, face_end = std::min(faces, face_begin + faces_per_block);
    const bool inside = owns_all || (bounds.min_vertex[b] >= first && bounds.max_vertex[b] < end);
    pass.run(face_begin, face_end, inside, first, end, batch);
  }
  RangeResult result;
  result.first = first;
  for (std::uint32_t v = first; v < end; ++v) {
    const FanSums& s = pass.sums[v];
    grouped[v] = 0;
    if (s.state == 0) continue;  // no corners
    // state < max_corners: not marked, and few enough corners.
    const bool one_fan = s.state < max_corners && s.link == 0 &&
                         std::fabs(s.angle - two_pi) < std::numbers::pi_v<float>;
    if (one_fan)
      ++result.fans;
    else
      result.grouped.push_back(v), grouped[v] = 1;
  }
  return result;
}

// Step 1: the vertex normals, as vertex_normals has them at every vertex whose sum neither
// cancels nor is empty: the same sums, normalised by the same expression
// (finish_vertex_normals). Those fallbacks need the sum of the terms' lengths, a fourth
// read-modify-write per corner, and are not needed here: a vertex whose sum is zero gets u = 0,
// which no face is inside the cone of, and a vertex whose faces are all inside the cone of
// u = sum / |sum| has sum . u >= cos(80 deg) times the sum of the terms' lengths, far above the
// cancellation threshold, so a cancelling vertex always fails the cone test and is grouped.
void normalise_sums(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                    std::span<Vec3> axis) {
  accumulate_vertex_sums(mesh, bounds, weighting, scale, axis, {});
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, axis.size(), 1 << 14), [&](const auto& range) {
    float* __restrict sum = &axis[0].x;
    for (std::size_t v = range.begin(); v < range.end(); ++v) {
      const float x = sum[3 * v], y = sum[3 * v + 1], z = sum[3 * v + 2];
      const float sum_length = std::sqrt(x * x + y * y + z * z);
      const float factor = sum_length > 0 ? 1.0f / sum_length : 0.0f;
      sum[3 * v] = x * factor, sum[3 * v + 1] = y * factor, sum[3 * v + 2] = z * factor;
    }
  });
}

// The vertices' rules allow the method: crease only (and the non-manifold switch, which a
// closed fan has no edge for).
bool applies(const MeshView& mesh, const CornerOptions& options) {
  const SharpFeatures& sharp = options.sharp;
  return !options.weld && mesh.triangles_only() && sharp.smoothing_groups.empty() && sharp.flat_faces.empty() &&
         sharp.sharp_edges.empty();
}

}  // namespace

std::optional<CornerDiagnostics> corner_normals_without_topology(const MeshView& mesh, std::span<Vec3> out,
                                                                 const CornerOptions& options,
                                                                 ClosedFanReport* report) {
  if (!applies(mesh, options)) return std::nullopt;
  // The checks of Topology::build and corner_normals(topology, ...), in their order.
  const float scale = check_positions(mesh.positions);
  check_faces(mesh);
  const BlockBounds bounds = check_indices(mesh);
  check_corner_count(mesh);
  check_output_size(out.size(), mesh.indices.size(), "corners");
  const std::size_t vertices = mesh.vertex_count(), faces = mesh.face_count();
  const SharpRules rules = prepare_sharp_rules(options.sharp, faces, vertices, {});
  if (!one_fan_shortcut_applies(rules) || visits_vertices_poorly(mesh)) return std::nullopt;

  // Step 1: the vertex normals, the axis of each vertex's cone and what its corners get.
  const LargeBuffer<Vec3> axis = make_large_buffer<Vec3>(vertices);
  normalise_sums(mesh, bounds, options.weighting, scale, {axis.get(), vertices});

  // Steps 2 and 3.
  const LargeBuffer<FanSums> sums = make_large_buffer<FanSums>(vertices);
  const float cone = one_fan_cone_cos(rules);
  const FacePass pass{mesh.positions.data(), mesh.indices.data(), axis.get(), out.data(), sums.get(), scale,
                      cone * cone};
  const LargeBuffer<std::uint8_t> grouped_flags = make_large_buffer<std::uint8_t>(vertices);
  std::vector<RangeResult> ranges;
  std::mutex mutex;
  for_vertex_ranges(vertices, faces, bounds, [&](std::uint32_t first, std::uint32_t end) {
    RangeResult r = scan_range(pass, mesh, bounds, first, end, grouped_flags.get());
    std::lock_guard lock(mutex);
    ranges.push_back(std::move(r));
  });
  std::sort(ranges.begin(), ranges.end(), [](const RangeResult& a, const RangeResult& b) { return a.first < b.first; });
  std::vector<std::uint32_t> grouped;
  std::size_t fans = 0;
  for (const RangeResult& r : ranges) grouped.insert(grouped.end(), r.grouped.begin(), r.grouped.end()), fans += r.fans;

  // Step 4: the rest, grouped as corner_normals(topology, ...) groups them, over the corner
  // lists of only those vertices while they are few (on the 5.7 M subdivided elephant, 541
  // vertices: lists in ~10 ms instead of a 35 ms Topology::build), else over a full Topology.
  FanCounts counts;
  if (!grouped.empty()) {
    const Topology topology =
        grouped.size() <= vertices / few_grouped_divisor
            ? listed_vertex_topology(mesh, {grouped_flags.get(), vertices})
            : Topology::build_borrowing(mesh, {});
    counts = group_vertices(topology, mesh.positions, options.weighting, scale, rules, out, {}, false, grouped);
  }
  counts.fans += fans;
  if (report) *report = {.applied = true, .grouped = grouped.size()};
  return corner_diagnostics(counts, rules, 0, options.strict);
}

}  // namespace nk::detail

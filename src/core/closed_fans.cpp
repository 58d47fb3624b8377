// Corner normals from scratch without a Topology where every vertex is one closed fan
// (closed_fans.hpp: the method and why its count is exact).
#include "closed_fans.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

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

// The bits of a vertex's FanState word: the link sum modulo 2^62 below, one crossing seen,
// and failed (a corner failed a test, or a second crossing came).
constexpr std::uint64_t link_mask = (std::uint64_t(1) << 62) - 1;
constexpr std::uint64_t crossed_bit = std::uint64_t(1) << 62;
constexpr std::uint64_t failed_bit = std::uint64_t(1) << 63;
// A corner fails unless u . N >= this times the largest squared edge length of its face:
// the margin that makes the crossing count exact (closed_fans.hpp, Exactness).
constexpr float min_turn = 1e-4f;
// The pass's threads, each with a word per vertex (fan_pass).
constexpr int max_word_arrays = 8;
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

// Per vertex, the sums of step 2 (closed_fans.hpp) in one 64-bit word, so that a corner
// costs one read-modify-write: the link sum mod 2^62 and the two flag bits above. A vertex is
// one closed fan exactly when its word ends as crossed_bit alone.
using FanState = std::uint64_t;

// The word of two sets of corners from the words of each: link sums added, flags joined, and
// failed when both crossed. A single corner's word is its link term (mod 2^62) with
// crossed_bit when it crosses and failed_bit when it failed a test.
inline FanState combine(FanState a, FanState b) {
  const std::uint64_t second_crossing = (a & b & crossed_bit) << 1;
  return ((a + b) & link_mask) | (a & ~link_mask) | (b & ~link_mask) | second_crossing;
}

// The per-corner tests, crossings and link terms of up to 64 faces, as structure of arrays so
// that the branch-free arithmetic (the tests, the mixer) becomes one vectorised loop over the
// faces; one corner at a time it was latency-bound scalar code, 4x the time of the
// vertex-normal scatter.
struct alignas(64) CornerBatch {
  static constexpr std::size_t capacity = 64;
  // Positions and vertex normals of corners 0, 1, 2 of each face, and its indices.
  float x[3][capacity], y[3][capacity], z[3][capacity];
  float ux[3][capacity], uy[3][capacity], uz[3][capacity];
  std::uint32_t index[3][capacity];
  // Per corner: its word for combine: h(next) - h(previous) mod 2^62, crossed_bit when its
  // wedge crosses the vertex's reference ray, failed_bit unless it passed the tests (usable
  // face inside the cone, turning by a clear margin).
  std::uint64_t term[3][capacity];

  // Also writes each corner's u to out[3 i + k]. (Split into loops of one kind each, which the
  // compiler turns into vector gathers, this took 10% longer.)
  void load(const Vec3* positions, const Vec3* axis, const std::uint32_t* indices, std::size_t count, Vec3* out) {
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t v = indices[3 * i + k];
        const Vec3 p = positions[v], u = axis[v];
        out[3 * i + k] = u;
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
      const float margin = min_turn * std::max(std::max(dot(a, a), dot(b, b)), dot(d, d));
      const std::uint64_t h0 = mix(index[0][i]), h1 = mix(index[1][i]), h2 = mix(index[2][i]);
      // Corner k's edges to its next and previous vertices: each edge vector is the rounded
      // difference of its two positions, and its negation is the one seen from the other end,
      // bit for bit, so every neighbour gets the same side value at every corner of v.
      const Vec3 minus_a = a * -1.0f, minus_b = b * -1.0f, minus_d = d * -1.0f;
      corner(0, i, a, b, normal, squared, margin, cone_cos2, h1 - h2);
      corner(1, i, d, minus_a, normal, squared, margin, cone_cos2, h2 - h0);
      corner(2, i, minus_b, minus_d, normal, squared, margin, cone_cos2, h0 - h1);
    }
  }

  void corner(std::size_t k, std::size_t i, const Vec3& next, const Vec3& previous, const Vec3& normal, float squared,
              float margin, float cone_cos2, std::uint64_t link_term) {
    const Vec3 u{ux[k][i], uy[k][i], uz[k][i]};
    const float along = dot(normal, u);
    // & rather than &&: no branch, so that the loop vectorises. The cone test is
    // one_fan_vertices.cpp's within_cone on the same expressions.
    const bool ok = (squared > 0) & (along > 0) & (along * along >= cone_cos2 * squared) & (along >= margin);
    // The side values (closed_fans.hpp): r = (-u.y, u.x, 0) or, near the z axis, (0, -u.z, u.y);
    // both are exactly orthogonal to u and at least 1/2 long. The same expression for both
    // edges, so that a neighbour's value is the same whichever corner computes it; written out
    // twice because as a shared helper (a lambda or a function) GCC 12 no longer vectorises
    // compute(), which made the call 20% slower.
    const bool xy = u.x * u.x + u.y * u.y >= 0.25f;
    const float side_next = xy ? next.y * u.x - next.x * u.y : next.z * u.y - next.y * u.z;
    const float side_previous = xy ? previous.y * u.x - previous.x * u.y : previous.z * u.y - previous.y * u.z;
    const bool crosses = (side_next < 0) & (side_previous >= 0);
    term[k][i] = (link_term & link_mask) | (crossed_bit * std::uint64_t(crosses)) | (failed_bit * std::uint64_t(!ok));
  }
};

struct FacePass {
  const Vec3* positions;
  const std::uint32_t* indices;
  const Vec3* axis;
  Vec3* out;
  float scale, cone_cos2;

  // Faces [face_begin, face_end): their corners get their vertices' u, and their terms are
  // added into `states`.
  void run(std::size_t face_begin, std::size_t face_end, FanState* states, CornerBatch& batch) const {
    const FacePass p = *this;  // on the stack: stores through out and states cannot alias it
    for (std::size_t f0 = face_begin; f0 < face_end; f0 += CornerBatch::capacity) {
      const std::size_t count = std::min(CornerBatch::capacity, face_end - f0);
      batch.load(p.positions, p.axis, p.indices + 3 * f0, count, p.out + 3 * f0);
      batch.compute(count, p.scale, p.cone_cos2);
      for (std::size_t i = 0; i < count; ++i)
        for (std::size_t k = 0; k < 3; ++k) {
          const std::uint32_t v = batch.index[k][i];
          states[v] = combine(states[v], batch.term[k][i]);
        }
    }
  }
};

// Steps 2 and 3: the pass over all faces, then each vertex's verdict; grouped[v] is set to
// whether v is left to the grouping, and the fans are counted. combine is commutative and
// associative, so the faces need no partition by vertex: each thread adds its share of faces
// into a word array of its own (made on the thread's first share, so a single thread has just
// one), and the arrays are combined by the same operation. Partitioned by vertex ranges like
// the sums, every range rescanned the blocks of faces that reach into it -- on the 5.2 M sphere,
// 2234 block visits for 1280 blocks with 8 ranges -- and two threads took 80-95 ms against 70
// for one.
std::size_t fan_pass(const FacePass& pass, std::size_t faces, std::size_t vertices, std::uint8_t* grouped) {
  using States = LargeBuffer<FanState>;
  tbb::enumerable_thread_specific<States> per_thread([vertices] {
    States states = make_large_buffer<FanState>(vertices);
    std::fill(states.get(), states.get() + vertices, FanState{0});
    return states;
  });
  const auto run = [&] {
    constexpr std::size_t grain = 256 * CornerBatch::capacity;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, faces, grain), [&](const auto& range) {
      CornerBatch batch;
      pass.run(range.begin(), range.end(), per_thread.local().get(), batch);
    });
  };
  // At most max_word_arrays threads, so at most that many arrays of 8 bytes per vertex.
  if (tbb::this_task_arena::max_concurrency() <= max_word_arrays)
    run();
  else
    tbb::task_arena(max_word_arrays).execute(run);
  std::vector<const FanState*> arrays;
  for (const States& states : per_thread) arrays.push_back(states.get());
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, vertices, 1 << 14), std::size_t(0),
      [&](const auto& range, std::size_t fans) {
        for (std::size_t v = range.begin(); v < range.end(); ++v) {
          FanState s = arrays.empty() ? 0 : arrays[0][v];
          for (std::size_t t = 1; t < arrays.size(); ++t) s = combine(s, arrays[t][v]);
          // 0: no corners (closed_fans.hpp, step 3).
          grouped[v] = std::uint8_t(s != 0 && s != crossed_bit);
          fans += std::size_t(s == crossed_bit);
        }
        return fans;
      },
      std::plus<>());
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
  const float cone = one_fan_cone_cos(rules);
  const FacePass pass{mesh.positions.data(), mesh.indices.data(), axis.get(), out.data(), scale, cone * cone};
  const LargeBuffer<std::uint8_t> grouped_flags = make_large_buffer<std::uint8_t>(vertices);
  const std::size_t fans = fan_pass(pass, faces, vertices, grouped_flags.get());
  std::vector<std::uint32_t> grouped;
  for (std::uint32_t v = 0; v < vertices; ++v)
    if (grouped_flags[v]) grouped.push_back(v);

  // Step 4: the rest, grouped as corner_normals(topology, ...) groups them, over the corner
  // lists of only those vertices while they are few (on the 5.7 M subdivided elephant, 541
  // vertices: lists in ~10 ms instead of a 35 ms Topology::build), else over a full Topology.
  FanCounts counts;
  if (!grouped.empty()) {
    const Topology topology = grouped.size() <= vertices / few_grouped_divisor
                                  ? listed_vertex_topology(mesh, {grouped_flags.get(), vertices})
                                  : Topology::build_borrowing(mesh, {});
    counts = group_vertices(topology, mesh.positions, options.weighting, scale, rules, out, {}, false, grouped);
  }
  counts.fans += fans;
  if (report) *report = {.applied = true, .grouped = grouped.size()};
  return corner_diagnostics(counts, rules, 0, options.strict);
}

}  // namespace nk::detail

// Corner normals from scratch without a Topology where every vertex is one closed fan
// (closed_fans.hpp: the method and why its count is exact).
#include "closed_fans.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <numeric>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include "corner_terms.hpp"
#include "fan_terms.hpp"
#include "lanes.hpp"
#include "mesh_scan.hpp"
#include "normalkit/huge_pages.hpp"
#include "normalkit/threads.hpp"
#include "normalkit/topology.hpp"
#include "one_fan_vertices.hpp"
#include "record_sums.hpp"
#include "smooth_fans.hpp"
#include "vertex_order.hpp"
#include "vertex_sums.hpp"

namespace nk::detail {
namespace {

// A vertex's FanState word (step 2 of closed_fans.hpp) is a sum modulo 2^64 of its corners'
// terms: link term + crossing (1 when the wedge crosses) + failure (2^32 when the corner failed
// a test). The crossings and failures, each fewer than 2^32, never reach into each other, so a
// vertex whose link closes (link sum 0) ends with exactly crossings + failures * 2^32.
constexpr std::uint64_t one_crossing = 1;
constexpr std::uint64_t one_failure = std::uint64_t(1) << 32;
// A corner fails unless u . N >= this times the largest squared edge length of its face:
// the margin that makes the crossing count exact (closed_fans.hpp, Exactness).
constexpr float min_turn = 1e-4f;
// The pass's threads, each with a word per vertex (fan_pass).
constexpr int max_word_arrays = 8;
// At most 1/8 of the vertices grouped: they get corner lists of their own, not a Topology.
constexpr std::size_t few_grouped_divisor = 8;

// Vertices per chunk of the verdict and of the list of grouped vertices (fixed: the list comes
// out the same, ascending, on any number of threads).
constexpr std::size_t vertex_chunk = std::size_t(1) << 14;

// splitmix64's output function (Steele, Lea and Flood, "Fast splittable pseudorandom number
// generators", OOPSLA 2014): a bijection of 64-bit integers whose outputs look independent.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Per vertex, the sums of step 2 (closed_fans.hpp) in one 64-bit word, so that a corner costs
// one add, and the words of any split of the corners add up to the same word. A vertex is one
// closed fan exactly when its word ends as one_crossing (closed_fans.hpp, Exactness). Kept as
// two flag bits beside a 62-bit link sum, the update took ten instructions per corner, 40% of
// the face pass.
using FanState = std::uint64_t;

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
  // Per corner: its term of the word: h(next) - h(previous) mod 2^64, plus one_crossing when its
  // wedge crosses the vertex's reference ray, plus one_failure unless it passed the tests (usable
  // face inside the cone, turning by a clear margin).
  std::uint64_t term[3][capacity];

  // Also writes each corner's u to out[3 i + k]. (Split into loops of one kind each, which the
  // compiler turns into vector gathers, this took 10% longer.)
  void load_from(const Vec3* positions, const Vec3* axis, const std::uint32_t* indices, std::size_t begin,
                 std::size_t count, Vec3* out) {
    for (std::size_t i = begin; i < count; ++i)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t v = indices[3 * i + k];
        const Vec3 p = positions[v], u = axis[v];
        out[3 * i + k] = u;
        x[k][i] = p.x, y[k][i] = p.y, z[k][i] = p.z;
        ux[k][i] = u.x, uy[k][i] = u.y, uz[k][i] = u.z;
        index[k][i] = v;
      }
  }

  // load for the four faces [i, i + 4): each position and u read by one 16-byte load (x, y, z
  // and the next vertex's x: the caller guarantees that no index is the last position, and
  // axis has a padding entry), transposed into the arrays corner by corner, and the twelve
  // corners' u written to out as nine 16-byte stores: 39 stores for the four faces instead of
  // 120 scalar ones, which made the pass store-bound.
  void load_four(const Vec3* positions, const Vec3* axis, const std::uint32_t* indices, std::size_t i, Vec3* out) {
    Lanes p[3][4], u[3][4];
    for (std::size_t j = 0; j < 4; ++j)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t v = indices[3 * (i + j) + k];
        index[k][i + j] = v;
        p[k][j] = load_lanes(positions, v);
        u[k][j] = load_lanes(axis, v);
      }
    for (std::size_t k = 0; k < 3; ++k) {
      store_transposed(p[k], &x[k][i], &y[k][i], &z[k][i]);
      store_transposed(u[k], &ux[k][i], &uy[k][i], &uz[k][i]);
    }
    // The corners in out's order, 3 j + k.
    Lanes corners[12];
    for (std::size_t c = 0; c < 12; ++c) corners[c] = u[c % 3][c / 3];
    store_packed_twelve(corners, &out[3 * i].x);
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
    term[k][i] = link_term + one_crossing * std::uint64_t(crosses) + one_failure * std::uint64_t(!ok);
  }
};

struct FacePass {
  const Vec3* positions;
  const std::uint32_t* indices;
  const Vec3* axis;
  Vec3* out;
  float scale, cone_cos2;
  std::uint32_t last;  // the last vertex, whose position cannot be read with 16 bytes

  // Faces [face_begin, face_end): their corners get their vertices' u, and their terms are
  // added into `states`.
  void run(std::size_t face_begin, std::size_t face_end, FanState* states, CornerBatch& batch) const {
    const FacePass p = *this;  // on the stack: stores through out and states cannot alias it
    for (std::size_t f0 = face_begin; f0 < face_end; f0 += CornerBatch::capacity) {
      const std::size_t count = std::min(CornerBatch::capacity, face_end - f0);
      const std::uint32_t* face_indices = p.indices + 3 * f0;
      std::uint32_t uses_last = 0;
      for (std::size_t c = 0; c < 3 * count; ++c) uses_last |= std::uint32_t(face_indices[c] == p.last);
      std::size_t wide = 0;
      if (!uses_last)
        for (; wide + 4 <= count; wide += 4) batch.load_four(p.positions, p.axis, face_indices, wide, p.out + 3 * f0);
      batch.load_from(p.positions, p.axis, face_indices, wide, count, p.out + 3 * f0);
      batch.compute(count, p.scale, p.cone_cos2);
      for (std::size_t i = 0; i < count; ++i)
        for (std::size_t k = 0; k < 3; ++k) {
          const std::uint32_t v = batch.index[k][i];
          states[v] += batch.term[k][i];
        }
    }
  }
};

// Steps 2 and 3: the pass over all faces, then each vertex's verdict; grouped[v] is set to
// whether v is left to the grouping, and the fans are counted. The words are sums modulo 2^64,
// so the faces need no partition by vertex: each thread adds its share of faces into a word
// array of its own (made on the thread's first share, so a single thread has just one), and the
// arrays are added up. Partitioned by vertex ranges like the sums, every range rescanned the
// blocks of faces that reach into it -- on the 5.2 M sphere, 2234 block visits for 1280 blocks
// with 8 ranges -- and two threads took 80-95 ms against 70 for one.
std::size_t fan_pass(const FacePass& pass, std::size_t faces, std::size_t vertices, std::uint8_t* grouped,
                     std::vector<std::size_t>& chunk_starts) {
  using States = LargeBuffer<FanState>;
  // Zeroed scratch that the verdict below leaves zero again, so a pooled array is not cleared
  // on the next call (normalkit/huge_pages.hpp, make_zeroed_buffer).
  tbb::enumerable_thread_specific<States> per_thread([vertices] { return make_zeroed_buffer<FanState>(vertices); });
  const auto run = [&] {
    constexpr std::size_t grain = 256 * CornerBatch::capacity;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, faces, grain), [&](const auto& range) {
      CornerBatch batch;
      pass.run(range.begin(), range.end(), per_thread.local().get(), batch);
    });
  };
  // At most max_word_arrays threads, so at most that many arrays of 8 bytes per vertex.
  if (thread_count() <= max_word_arrays)
    run();
  else
    tbb::task_arena(max_word_arrays).execute(run);
  std::vector<FanState*> arrays;
  for (States& states : per_thread) arrays.push_back(states.get());
  // Per chunk of vertex_chunk vertices, counted at k + 1 and summed: where the chunk's grouped
  // vertices start in list_grouped's list.
  const std::size_t chunks = (vertices + vertex_chunk - 1) / vertex_chunk;
  chunk_starts.assign(chunks + 1, 0);
  if (arrays.empty()) {  // no faces: no vertex has corners
    std::fill(grouped, grouped + vertices, std::uint8_t(0));
    return 0;
  }
  // The other threads' words are added into the first array, and each vertex judged, in
  // plain loops over local pointers (through the vector, every byte stored to `grouped` could
  // alias it, and the verdict took 6.5 ms on the ridged grid).
  const std::size_t fans = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, chunks, 1), std::size_t(0),
      [&](const auto& range, std::size_t found) {
        FanState* const __restrict words = arrays[0];
        std::uint8_t* const __restrict flags = grouped;
        for (std::size_t k = range.begin(); k < range.end(); ++k) {
          const std::size_t begin = k * vertex_chunk, end = std::min(vertices, begin + vertex_chunk);
          for (std::size_t t = 1; t < arrays.size(); ++t) {
            FanState* const __restrict other = arrays[t];
            for (std::size_t v = begin; v < end; ++v) words[v] += other[v], other[v] = 0;
          }
          std::size_t left = 0, one_fan = 0;
          for (std::size_t v = begin; v < end; ++v) {
            const FanState s = words[v];
            words[v] = 0;
            // 0: no corners (closed_fans.hpp, step 3).
            const bool group = (s != 0) & (s != one_crossing);
            flags[v] = std::uint8_t(group);
            left += std::size_t(group);
            one_fan += std::size_t(s == one_crossing);
          }
          chunk_starts[k + 1] = left;
          found += one_fan;
        }
        return found;
      },
      std::plus<>());
  for (States& states : per_thread) restored_zero(states);  // every word was read and zeroed
  std::partial_sum(chunk_starts.begin(), chunk_starts.end(), chunk_starts.begin());
  return fans;
}

// Runs body(i) for i in [0, count), in parallel when the mesh is large enough (mesh_scan.hpp's
// for_chunks, one index per chunk at least).
template <typename Body>
void for_each_index(std::size_t count, std::size_t faces, const Body& body) {
  for_chunks(count, faces, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) body(i);
  });
}

// The vertices with grouped[v] set, ascending, counted and listed chunk by chunk in parallel;
// with `rank` not null, rank[v] = v's place in the list for each of them (the rest untouched).
std::vector<std::uint32_t> list_grouped(const std::uint8_t* grouped, std::size_t vertices, std::size_t faces,
                                        std::uint32_t* rank, std::vector<std::size_t>& chunk_starts) {
  const std::size_t chunks = (vertices + vertex_chunk - 1) / vertex_chunk;
  std::vector<std::uint32_t> list(chunk_starts.back());
  for_each_index(chunks, faces, [&](std::size_t k) {
    std::size_t at = chunk_starts[k];
    const std::size_t end = std::min(vertices, (k + 1) * vertex_chunk);
    for (std::size_t v = k * vertex_chunk; v < end; ++v) {
      if (!grouped[v]) continue;
      if (rank) rank[v] = std::uint32_t(at);
      list[at++] = std::uint32_t(v);
    }
  });
  return list;
}

// How many faces ahead group_listed asks for the positions (and output) of the faces it visits.
constexpr std::size_t prefetch_faces = 8;

// A face with a corner at a grouped vertex, evaluated once: the terms fan_terms.hpp's
// evaluators give it (the same function, so the same bits as corner_normals(topology, ...)).
struct GroupedFace {
  std::uint32_t face;
  std::uint32_t vertex[3];
  Vec3 direction, unit;
  float length;  // 0: zero area (then direction, unit and weights are 0)
  float weight[3];
};

// Step 4 for at most 1/8 of the vertices, without a Topology (closed_fans.hpp). Through a
// Topology's corner lists each corner of a grouped vertex costs a chain of dependent reads (its
// list, its face's indices, the positions when the face is not in the small face cache), and
// each fan normal a store to a random place of the 12-bytes-per-corner output, which stalls the
// next vertex's loads behind it; on the ridged grid of bench/normals_bench.cpp (56,000 grouped
// vertices, 2% of all) that visit and the lists took 58 ms of a 215 ms call. Instead, in face
// order, with no atomic operation and no per-vertex allocation:
//   1. count: each face with a corner at a grouped vertex gets a bit (one per face); each
//      block of faces counts such faces and their corners at grouped vertices (blocks whose
//      vertex bounds hold no grouped vertex are skipped without reading them);
//   2. fill: each marked face is evaluated once into a table in face order (its positions
//      asked for a few faces ahead), and each of its corners at a grouped vertex becomes a
//      record (the vertex's rank, k, table entry) at its block's place, so that the records
//      are in corner order; its other corners get their vertex normal beside the table;
//   3. sort: the records, counting-sorted by rank (stable: each vertex's corners stay
//      ascending, the order the sums need);
//   4. group: per vertex, its slots are filled from the table and grouped exactly as
//      corner_normals(topology, ...) does it (group_and_write), each fan normal written beside
//      the table (3 per entry);
//   5. write: the table in face order, the three normals of each face into the output (36
//      contiguous bytes, no branch; the ungrouped corners get again what the pass gave them).
// Every vertex's result depends only on its own corners, so 1, 2 and N threads give the same
// bits; the counts are integer sums.
template <typename Evaluator>
FanCounts group_listed(const MeshView& mesh, const BlockBounds& bounds, const Evaluator& evaluate,
                       const SharpRules& rules, std::span<const std::uint32_t> grouped, const std::uint8_t* flags,
                       const std::uint32_t* rank, const Vec3* axis, std::span<Vec3> out) {
  const std::size_t faces = mesh.face_count(), blocks = bounds.block_count();
  const std::uint32_t* const indices = mesh.indices.data();
  const LargeBuffer<std::uint64_t> marked = make_large_buffer<std::uint64_t>((faces + 63) / 64);
  // Per block, counted at b + 1 and then summed: where its table entries and records start.
  std::vector<std::size_t> entry_start(blocks + 1, 0), record_start(blocks + 1, 0);
  static_assert(faces_per_block % 64 == 0, "a word of marks never spans two blocks");

  // 1.
  for_each_index(blocks, faces, [&](std::size_t b) {
    const auto first = std::lower_bound(grouped.begin(), grouped.end(), bounds.min_vertex[b]);
    if (first == grouped.end() || *first > bounds.max_vertex[b]) return;
    const std::size_t begin = b * faces_per_block, end = std::min(faces, begin + faces_per_block);
    std::size_t marked_faces = 0, corners = 0;
    for (std::size_t w = begin / 64; w * 64 < end; ++w) {
      std::uint64_t bits = 0;
      unsigned here_total = 0;
      const std::uint32_t* c = indices + 3 * (w * 64);
      const std::size_t n = std::min<std::size_t>(64, end - 64 * w);
      for (std::size_t i = 0; i < n; ++i) {
        const unsigned here = unsigned(flags[c[3 * i]]) + unsigned(flags[c[3 * i + 1]]) + unsigned(flags[c[3 * i + 2]]);
        here_total += here;
        bits |= std::uint64_t(here != 0) << i;
      }
      corners += here_total;
      marked[w] = bits;
      marked_faces += std::size_t(std::popcount(bits));
    }
    entry_start[b + 1] = marked_faces, record_start[b + 1] = corners;
  });
  std::partial_sum(entry_start.begin(), entry_start.end(), entry_start.begin());
  std::partial_sum(record_start.begin(), record_start.end(), record_start.begin());
  const std::size_t entries = entry_start.back(), records = record_start.back();

  // 2.
  struct Record {
    std::uint32_t rank;
    std::uint32_t k;
    std::size_t entry;
  };
  const LargeBuffer<GroupedFace> table = make_large_buffer<GroupedFace>(std::max<std::size_t>(entries, 1));
  const LargeBuffer<Record> unsorted = make_large_buffer<Record>(std::max<std::size_t>(records, 1));
  // Per table entry, the normals of its three corners (step 4 writes the grouped ones).
  const LargeBuffer<Vec3> normals = make_large_buffer<Vec3>(std::max<std::size_t>(3 * entries, 1));
  const Vec3* const positions = mesh.positions.data();
  for_each_index(blocks, faces, [&](std::size_t b) {
    std::size_t e = entry_start[b], r = record_start[b];
    const std::size_t count = entry_start[b + 1] - e;
    if (count == 0) return;
    // The block's marked faces, so that each face's positions can be asked for a few faces
    // ahead: they are where the time goes (a grouped vertex's neighbours are seldom in cache).
    std::uint32_t marked_faces[faces_per_block];
    std::size_t m = 0;
    const std::size_t begin = b * faces_per_block, end = std::min(faces, begin + faces_per_block);
    for (std::size_t w = begin / 64; w * 64 < end; ++w)
      for (std::uint64_t bits = marked[w]; bits != 0; bits &= bits - 1)
        marked_faces[m++] = std::uint32_t(w * 64 + std::size_t(std::countr_zero(bits)));
    for (std::size_t i = 0; i < count; ++i, ++e) {
      if (i + prefetch_faces < count) {
        const std::uint32_t* ahead = indices + 3 * std::size_t(marked_faces[i + prefetch_faces]);
        __builtin_prefetch(positions + ahead[0]), __builtin_prefetch(positions + ahead[1]);
        __builtin_prefetch(positions + ahead[2]);
        __builtin_prefetch(axis + ahead[0]), __builtin_prefetch(axis + ahead[1]), __builtin_prefetch(axis + ahead[2]);
      }
      const std::size_t f = marked_faces[i];
      GroupedFace& g = table[e];
      g.face = std::uint32_t(f);
      g.vertex[0] = indices[3 * f], g.vertex[1] = indices[3 * f + 1], g.vertex[2] = indices[3 * f + 2];
      if (evaluate(f, g.direction, g.length, g.weight)) {
        g.unit = unit_direction(g.direction, g.length);
      } else {
        g.direction = g.unit = Vec3{}, g.length = 0;
        g.weight[0] = g.weight[1] = g.weight[2] = 0;
      }
      for (std::uint32_t k = 0; k < 3; ++k) {
        if (flags[g.vertex[k]])
          unsorted[r++] = {rank[g.vertex[k]], k, e};
        else
          normals[3 * e + k] = axis[g.vertex[k]];  // what the pass gave it: step 5 writes it again
      }
    }
  });

  // 3. Each vertex's list starts at list_start[rank].
  std::vector<std::uint32_t> list_start(grouped.size() + 1, 0);
  for (std::size_t r = 0; r < records; ++r) ++list_start[unsorted[r].rank + 1];
  std::partial_sum(list_start.begin(), list_start.end(), list_start.begin());
  const LargeBuffer<std::uint64_t> lists = make_large_buffer<std::uint64_t>(std::max<std::size_t>(records, 1));
  {
    std::vector<std::uint32_t> cursor(list_start.begin(), list_start.end() - 1);
    for (std::size_t r = 0; r < records; ++r) {
      const Record& record = unsorted[r];
      lists[cursor[record.rank]++] = (std::uint64_t(record.entry) << 2) | record.k;
    }
  }

  // 4.
  auto run = [&](std::size_t first, std::size_t end, FanScratch& s, FanCounts counts) {
    for (std::size_t v = first; v < end; ++v) {
      if (v + 2 < end)  // the table entries two vertices ahead
        for (std::size_t i = list_start[v + 2]; i < list_start[v + 3]; ++i) __builtin_prefetch(&table[lists[i] >> 2]);
      const std::uint64_t* const list = lists.get() + list_start[v];
      const std::size_t n = list_start[v + 1] - list_start[v];
      s.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        const GroupedFace& g = table[list[i] >> 2];
        const std::uint32_t k = std::uint32_t(list[i] & 3);
        FanSlot& slot = s.slots[i];
        // The slot's corner is where its normal goes: 3 per table entry.
        slot.corner = std::uint32_t(3 * (list[i] >> 2) + k);
        slot.face = g.face;
        s.next[i] = g.vertex[k == 2 ? 0 : k + 1], s.previous[i] = g.vertex[k == 0 ? 2 : k - 1];
        slot.direction = g.direction, slot.unit = g.unit, slot.length = g.length, slot.weight = g.weight[k];
        slot.usable = g.length > 0;
        counts.degenerate_faces += std::size_t(!slot.usable && k == 0);
      }
      group_and_write(grouped[v], rules, s, counts, {normals.get(), 3 * entries});
    }
    return counts;
  };
  FanCounts counts;
  if (faces < parallel_face_threshold) {
    FanScratch s;
    counts = run(0, grouped.size(), s, FanCounts{});
  } else {
    tbb::enumerable_thread_specific<FanScratch> scratch;
    counts = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, grouped.size(), 1024), FanCounts{},
        [&](const auto& range, FanCounts c) { return run(range.begin(), range.end(), scratch.local(), c); },
        [](FanCounts a, const FanCounts& b) { return a += b; });
  }

  // 5.
  for_each_index(blocks, faces, [&](std::size_t b) {
    for (std::size_t e = entry_start[b]; e < entry_start[b + 1]; ++e) {
      if (e + prefetch_faces < entry_start[b + 1]) {
        Vec3* ahead = out.data() + 3 * std::size_t(table[e + prefetch_faces].face);
        __builtin_prefetch(ahead, 1), __builtin_prefetch(ahead + 2, 1);
      }
      Vec3* const corner = out.data() + 3 * std::size_t(table[e].face);
      corner[0] = normals[3 * e], corner[1] = normals[3 * e + 1], corner[2] = normals[3 * e + 2];
    }
  });
  return counts;
}

// Step 1: the vertex normals, as vertex_normals has them at every vertex whose sum neither
// cancels nor is empty: the same sums, normalised by the same expression
// (finish_vertex_normals). Those fallbacks need the sum of the terms' lengths, a fourth
// read-modify-write per corner, and are not needed here: a vertex whose sum is zero gets u = 0,
// which no face is inside the cone of, and a vertex whose faces are all inside the cone of
// u = sum / |sum| has sum . u >= cos(80 deg) times the sum of the terms' lengths, far above the
// cancellation threshold, so a cancelling vertex always fails the cone test and is grouped.
// The sums come from record_sums_by_bound, which normalises every vertex the bound decides by
// that expression already; the few it leaves undecided are normalised here.
void normalise_sums(const MeshView& mesh, const BlockBounds& bounds, Weighting weighting, float scale,
                    std::span<Vec3> axis) {
  const LargeBuffer<std::uint8_t> undecided = make_large_buffer<std::uint8_t>(axis.size());
  if (record_sums_by_bound(mesh, bounds, weighting, scale, axis, undecided.get()).bound.undecided == 0) return;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, axis.size(), 1 << 14), [&](const auto& range) {
    for (std::size_t v = range.begin(); v < range.end(); ++v) {
      if (!undecided[v]) continue;
      const Vec3 sum = axis[v];
      const float sum_length = std::sqrt(sum.x * sum.x + sum.y * sum.y + sum.z * sum.z);
      axis[v] = sum * (sum_length > 0 ? 1.0f / sum_length : 0.0f);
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
  // One padding entry, for CornerBatch::load_four's 16-byte loads.
  const LargeBuffer<Vec3> axis = make_large_buffer<Vec3>(vertices + 1);
  axis[vertices] = Vec3{};
  normalise_sums(mesh, bounds, options.weighting, scale, {axis.get(), vertices});

  // Steps 2 and 3.
  const float cone = one_fan_cone_cos(rules);
  const FacePass pass{mesh.positions.data(), mesh.indices.data(),        axis.get(), out.data(), scale,
                      cone * cone,           std::uint32_t(vertices - 1)};
  const LargeBuffer<std::uint8_t> grouped_flags = make_large_buffer<std::uint8_t>(vertices);
  std::vector<std::size_t> chunk_starts;
  const std::size_t fans = fan_pass(pass, faces, vertices, grouped_flags.get(), chunk_starts);
  const std::size_t left = chunk_starts.back();

  // Step 4: the rest, grouped as corner_normals(topology, ...) groups them: in face order
  // (group_listed) while they are few, else over a full Topology.
  FanCounts counts;
  const bool few = left <= vertices / few_grouped_divisor;
  if (left != 0 && few) {
    const LargeBuffer<std::uint32_t> rank = make_large_buffer<std::uint32_t>(vertices);
    const std::vector<std::uint32_t> grouped =
        list_grouped(grouped_flags.get(), vertices, faces, rank.get(), chunk_starts);
    counts = with_evaluator(mesh, options.weighting, scale, [&](const auto& evaluate) {
      return group_listed(mesh, bounds, evaluate, rules, grouped, grouped_flags.get(), rank.get(), axis.get(), out);
    });
  } else if (left != 0) {
    const std::vector<std::uint32_t> grouped =
        list_grouped(grouped_flags.get(), vertices, faces, nullptr, chunk_starts);
    const Topology topology = Topology::build_borrowing(mesh, {});
    counts = group_vertices(topology, mesh.positions, options.weighting, scale, rules, out, {}, false, grouped);
  }
  counts.fans += fans;
  if (report) *report = {.applied = true, .grouped = left, .in_face_order = left != 0 && few};
  return corner_diagnostics(counts, rules, 0, options.strict);
}

}  // namespace nk::detail

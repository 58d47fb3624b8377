// Internal to src/core: splitting the corners of one vertex into smooth fans.
//
// Two corners of vertex v are adjacent when their faces share an edge (v, w) that is not sharp;
// a fan is a connected component of that relation (union-find over the vertex's corners), so
// smoothing is transitive around the vertex. Everything is local to the vertex: its corners come
// from the Topology CSR with their terms (fan_terms.hpp), the edges (v, w) from each corner's
// two neighbours in its face. No per-vertex allocation: the buffers live in a FanScratch reused
// by one task for all its vertices.
//
// The crease test. For unit normals a, b with angle t = atan2(|a x b|, a . b) in [0, pi] and a
// threshold T in [0, pi], sin(t - T) = |a x b| cos T - (a . b) sin T, and t - T lies in
// (-pi, pi), so t > T exactly when that expression is positive: one cross and one dot product,
// accurate for small and for right angles alike (no acos), no trigonometry and (compared on
// squares, crease_is_sharp) no square root per edge. T is
// the user's threshold plus crease_tolerance_degrees, so an edge whose angle equals the
// threshold up to float rounding of the normals (a cube at 90) is smooth on every machine.
//
// Zero-area faces have no normal. They never decide a crease and never join two fans: each of
// their corners is attached to the fan of a usable neighbour across an edge that no other rule
// makes sharp (first found, in edge order), else grouped with its zero-area neighbours only.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <span>
#include <vector>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "corner_terms.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/topology.hpp"

namespace nk::detail {

// Margin above the crease threshold, in degrees: about 20 times the angle error of float unit
// normals (1e-7 rad), small against any threshold a user types (89.999 vs 90 still differ).
inline constexpr double crease_tolerance_degrees = 1e-4;

// SharpFeatures checked and prepared for one call.
struct SharpRules {
  bool crease = false;
  float crease_cos = 0, crease_sin = 0;  // of the threshold plus the tolerance
  float crease_cos2 = 0;                 // crease_cos squared
  std::span<const std::uint32_t> smoothing_groups;
  std::span<const std::uint8_t> flat_faces;
  std::vector<std::uint64_t> listed;  // sorted distinct edge keys over canonical vertices
  bool sharp_non_manifold = true;
};

// nk::Error for spans of the wrong size, a crease angle that is negative or not finite, or a
// listed edge with an index out of range. Listed vertices are mapped to canonical ones.
SharpRules prepare_sharp_rules(const SharpFeatures& sharp, const Topology& topology);
// The same for a mesh of `faces` faces and `vertices` vertices without a Topology; `canonical`
// maps vertices to canonical ones (empty: not welded).
SharpRules prepare_sharp_rules(const SharpFeatures& sharp, std::size_t faces, std::size_t vertices,
                               std::span<const std::uint32_t> canonical);

inline std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(a) << 32) | b;
}

// The reasons an edge is sharp, as bits.
inline constexpr unsigned CreaseSource = 1, GroupSource = 2, ListSource = 4, FlatSource = 8;

// One corner of the vertex at hand, with the term its face gives it (corner_terms.hpp).
struct FanSlot {
  std::uint32_t corner = 0, face = 0;
  Vec3 direction;    // the term is direction * weight
  float length = 0;  // |direction|
  float weight = 0;
  Vec3 unit;            // unit face normal (filled when asked for)
  bool usable = false;  // the face has nonzero area
};

struct EdgeEnd {
  std::uint32_t other;  // w of the edge (v, w)
  std::uint32_t slot;
  friend bool operator<(const EdgeEnd& a, const EdgeEnd& b) {
    return a.other != b.other ? a.other < b.other : a.slot < b.slot;
  }
};

// The corners of one vertex and the work arrays of its grouping, reused from vertex to vertex
// (arrays grow to the largest vertex seen and never shrink; `count` slots are in use).
struct FanScratch {
  static constexpr std::uint32_t no_vertex = 0xffffffffu;  // pads next/previous: matches nothing

  std::size_t count = 0;
  std::vector<FanSlot> slots;
  // The other ends of each corner's two edges, apart from the slots so that the search for
  // the corner across an edge compares whole vectors at a time.
  std::vector<std::uint32_t> next, previous;
  std::vector<std::uint32_t> root;     // per slot: smallest slot of its fan, after group_fans
  std::vector<std::uint8_t> anchored;  // per slot: usable, or attached to a usable fan
  std::vector<EdgeEnd> ends;
  std::vector<std::array<std::uint32_t, 2>> deferred;  // smooth pairs involving a zero-area face
  // Per-slot accumulators for the callers' sums (one per fan, at the fan's root slot).
  std::vector<Vec3> sums;
  std::vector<float> magnitudes;

  std::size_t size() const { return count; }
  // Makes room for n slots; next and previous get a multiple of 8, padded with no_vertex.
  void resize(std::size_t n) {
    count = n;
    const std::size_t padded = (n + 7) / 8 * 8;
    if (slots.size() < n) slots.resize(n), root.resize(n), anchored.resize(n), sums.resize(n), magnitudes.resize(n);
    if (next.size() < padded) next.resize(padded), previous.resize(padded);
    std::fill(next.begin() + std::ptrdiff_t(n), next.begin() + std::ptrdiff_t(padded), no_vertex);
    std::fill(previous.begin() + std::ptrdiff_t(n), previous.begin() + std::ptrdiff_t(padded), no_vertex);
  }
};

// What the fan pass counts, summed over vertices (integers: the same for any thread count).
struct FanCounts {
  std::size_t fans = 0, isolated = 0, cancelled = 0, degenerate_faces = 0;
  std::size_t listed_found = 0;  // distinct listed edges that exist in the mesh
  SharpEdgeCounts edges;

  FanCounts& operator+=(const FanCounts& o) {
    fans += o.fans, isolated += o.isolated, cancelled += o.cancelled, degenerate_faces += o.degenerate_faces;
    listed_found += o.listed_found;
    edges.sharp += o.edges.sharp, edges.by_crease_angle += o.edges.by_crease_angle;
    edges.by_smoothing_group += o.edges.by_smoothing_group, edges.by_list += o.edges.by_list;
    edges.by_flat_face += o.edges.by_flat_face, edges.non_manifold += o.edges.non_manifold;
    edges.boundary += o.edges.boundary;
    return *this;
  }
};

// sin(t - T) = |a x b| cos T - (a . b) sin T > 0 (top of this file), decided on squares so that
// no square root is needed: with P = |a x b| cos T and Q = (a . b) sin T, P > Q holds when
// cos T >= 0 for Q < 0 or P^2 > Q^2, and when cos T < 0 for Q < 0 and P^2 < Q^2.
inline bool crease_is_sharp(const SharpRules& rules, const Vec3& a, const Vec3& b) {
  const Vec3 c = cross(a, b);
  const float p2 = dot(c, c) * rules.crease_cos2;
  const float q = dot(a, b) * rules.crease_sin;
  if (rules.crease_cos >= 0) return q < 0 || p2 > q * q;
  return q < 0 && p2 < q * q;
}

// The sources that make the edge between slots i and j sharp. With `all` false it stops at the
// first one found (only whether the edge is sharp matters then).
inline unsigned pair_sources(const SharpRules& rules, const FanSlot& i, const FanSlot& j, bool listed, bool all) {
  unsigned sources = listed ? ListSource : 0;
  if (!rules.flat_faces.empty() && (rules.flat_faces[i.face] != 0 || rules.flat_faces[j.face] != 0))
    sources |= FlatSource;
  if (!rules.smoothing_groups.empty()) {
    const std::uint32_t gi = rules.smoothing_groups[i.face], gj = rules.smoothing_groups[j.face];
    if (gi == 0 || gj == 0 || gi != gj) sources |= GroupSource;
  }
  if (rules.crease && (all || sources == 0) && i.usable && j.usable && crease_is_sharp(rules, i.unit, j.unit))
    sources |= CreaseSource;
  return sources;
}

inline std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

// The smaller slot becomes the root, so a fan's root is its first corner.
inline void unite(std::vector<std::uint32_t>& parent, std::uint32_t i, std::uint32_t j) {
  i = find_root(parent, i), j = find_root(parent, j);
  if (i < j)
    parent[j] = i;
  else if (j < i)
    parent[i] = j;
}

inline void join_slots(FanScratch& s, std::uint32_t i, std::uint32_t j) {
  if (s.slots[i].usable && s.slots[j].usable)
    unite(s.root, i, j);
  else
    s.deferred.push_back({i, j});
}

// Zero-area corners: attach each to a usable fan (repeating, so chains of them reach one),
// then group the rest among themselves.
inline void attach_zero_area_corners(FanScratch& s) {
  if (s.deferred.empty()) return;
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [i, j] : s.deferred) {
      if (s.anchored[i] == s.anchored[j]) continue;
      const std::uint32_t loose = s.anchored[i] ? j : i;
      unite(s.root, i, j);
      s.anchored[loose] = 1;
      changed = true;
    }
  }
  for (const auto& [i, j] : s.deferred)
    if (!s.anchored[i] && !s.anchored[j]) unite(s.root, i, j);
}

// Counts one edge's reasons into `counts` when `counting` (branch-free: whether v < w is a
// coin toss the branch predictor cannot learn).
inline void tally_edge(FanCounts& counts, unsigned sources, bool separated, bool counting = true) {
  const unsigned c = counting;
  counts.edges.sharp += c & unsigned(separated);
  counts.edges.by_crease_angle += c & unsigned((sources & CreaseSource) != 0);
  counts.edges.by_smoothing_group += c & unsigned((sources & GroupSource) != 0);
  counts.edges.by_list += c & unsigned((sources & ListSource) != 0);
  counts.edges.by_flat_face += c & unsigned((sources & FlatSource) != 0);
}

// The edge (v, w) seen from v: whether it is listed, and its share of the counts when v < w
// (each undirected edge is counted by its smaller vertex).
inline bool edge_is_listed(const SharpRules& rules, std::uint32_t v, std::uint32_t w) {
  return !rules.listed.empty() && std::binary_search(rules.listed.begin(), rules.listed.end(), edge_key(v, w));
}

inline void count_boundary_edge(const SharpRules& rules, std::uint32_t v, std::uint32_t w, FanCounts& counts) {
  if (v >= w) return;
  ++counts.edges.boundary;
  counts.listed_found += edge_is_listed(rules, v, w);
}

// The general grouping: the ends of all edges at v sorted by w, each run of equal w one edge
// with its faces side by side. Handles boundary, non-manifold and inconsistently wound edges,
// faces that visit v twice, and zero-area faces.
inline void group_fans_general(std::uint32_t v, const SharpRules& rules, FanScratch& s, FanCounts& counts) {
  const std::size_t n = s.size();
  s.ends.clear();
  for (std::uint32_t i = 0; i < n; ++i) {
    if (s.next[i] != v) s.ends.push_back({s.next[i], i});
    if (s.previous[i] != v && s.previous[i] != s.next[i]) s.ends.push_back({s.previous[i], i});
  }
  std::sort(s.ends.begin(), s.ends.end());
  for (std::size_t first = 0; first < s.ends.size();) {
    const std::uint32_t w = s.ends[first].other;
    std::size_t end = first + 1;
    while (end < s.ends.size() && s.ends[end].other == w) ++end;
    const std::size_t faces = end - first;
    if (faces == 1) {
      count_boundary_edge(rules, v, w, counts);
      first = end;
      continue;
    }
    const bool counting = v < w;
    const bool listed = edge_is_listed(rules, v, w);
    const bool non_manifold = faces > 2;
    const bool all_sharp = non_manifold && rules.sharp_non_manifold;
    unsigned edge_sources = 0;
    bool separated = all_sharp;
    if (!all_sharp || counting) {
      for (std::size_t p = first; p < end; ++p) {
        for (std::size_t q = p + 1; q < end; ++q) {
          const std::uint32_t i = s.ends[p].slot, j = s.ends[q].slot;
          const unsigned sources = pair_sources(rules, s.slots[i], s.slots[j], listed, counting);
          edge_sources |= sources;
          if (all_sharp) continue;
          if (sources == 0)
            join_slots(s, i, j);
          else
            separated = true;
        }
      }
    }
    if (counting) {
      counts.listed_found += listed;
      counts.edges.non_manifold += non_manifold;
      tally_edge(counts, edge_sources, separated);
    }
    first = end;
  }
  attach_zero_area_corners(s);
}

// Bit j set when values[j] == x, for j < padded (a multiple of 8; entries past the slots hold
// FanScratch::no_vertex, which matches no vertex). One vector compare per 8 entries where the
// build targets AVX2 (AVX-512: per 16), a plain loop elsewhere: the fast path below asks it four
// questions per corner, and as scalar code those compares were a quarter of corner_normals.
inline std::uint32_t match_mask(const std::uint32_t* values, std::size_t padded, std::uint32_t x) {
  std::uint32_t mask = 0;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  const __m512i wanted16 = _mm512_set1_epi32(int(x));
  std::size_t j = 0;
  for (; j + 16 <= padded; j += 16)
    mask |= std::uint32_t(_mm512_cmpeq_epi32_mask(_mm512_loadu_si512(values + j), wanted16)) << j;
  if (j < padded)
    mask |= std::uint32_t(_mm256_cmpeq_epi32_mask(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(values + j)),
                                                  _mm256_set1_epi32(int(x))))
            << j;
#elif defined(__AVX2__)
  const __m256i wanted = _mm256_set1_epi32(int(x));
  for (std::size_t j = 0; j < padded; j += 8) {
    const __m256i equal = _mm256_cmpeq_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(values + j)), wanted);
    mask |= std::uint32_t(_mm256_movemask_ps(_mm256_castsi256_ps(equal))) << j;
  }
#else
  for (std::size_t j = 0; j < padded; ++j) mask |= std::uint32_t(values[j] == x) << j;
#endif
  return mask;
}

// Vertices up to this many corners try the fast path.
inline constexpr std::size_t fast_path_corners = 16;

// The common case without sorting: every edge at v has one or two faces, two faces traverse
// it in opposite directions (consistent winding), no face visits v twice, no face has zero
// area. Then slot i's edge (v, next) is shared only with the slot whose previous is that same
// vertex. Returns false, having changed nothing, when the vertex is not of that kind; the
// decisions and counts are then those of group_fans_general, only found faster.
inline bool group_fans_manifold(std::uint32_t v, const SharpRules& rules, FanScratch& s, FanCounts& counts) {
  const std::size_t n = s.size();
  if (n > fast_path_corners) return false;
  constexpr std::uint32_t none = 0xffffffffu;
  std::uint32_t partner[fast_path_corners];  // across slot i's next edge
  bool open_behind[fast_path_corners];       // slot i's previous edge is a boundary
  const std::uint32_t* next = s.next.data();
  const std::uint32_t* previous = s.previous.data();
  // The vertex qualifies when no two slots share a next vertex and none share a previous one:
  // then each edge (v, w) has at most one face on each side. Across slot i's next edge is the
  // slot whose previous is that vertex, if any; its previous edge is open when no slot's next
  // is its previous.
  const std::size_t padded = (n + 7) / 8 * 8;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t w = next[i], u = previous[i];
    if (!s.slots[i].usable || w == v || u == v || w == u) return false;
    const std::uint32_t self = std::uint32_t(1) << i;
    if (match_mask(next, padded, w) != self || match_mask(previous, padded, u) != self) return false;
    const std::uint32_t arriving = match_mask(previous, padded, w);
    partner[i] = arriving != 0 ? std::uint32_t(std::countr_zero(arriving)) : none;
    open_behind[i] = match_mask(next, padded, u) == 0;
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    if (open_behind[i]) count_boundary_edge(rules, v, previous[i], counts);
    if (partner[i] == none) {
      count_boundary_edge(rules, v, next[i], counts);
      continue;
    }
    // Every source is evaluated, counted or not: the extra crease tests (on edges another rule
    // already made sharp) cost less than a branch on v < w.
    const bool counting = v < next[i];
    const bool listed = edge_is_listed(rules, v, next[i]);
    const unsigned sources = pair_sources(rules, s.slots[i], s.slots[partner[i]], listed, true);
    if (sources == 0) unite(s.root, i, partner[i]);
    counts.listed_found += unsigned(counting) & unsigned(listed);
    tally_edge(counts, sources, sources != 0, counting);
  }
  return true;
}

// Groups the slots (from gather_slots) into fans: afterwards scratch.root[i] is the smallest
// slot of slot i's fan.
inline void group_fans(std::uint32_t v, const SharpRules& rules, FanScratch& s, FanCounts& counts) {
  const std::size_t n = s.size();
  for (std::uint32_t i = 0; i < n; ++i) s.root[i] = i, s.anchored[i] = s.slots[i].usable;
  s.deferred.clear();
  if (!group_fans_manifold(v, rules, s, counts)) group_fans_general(v, rules, s, counts);
  for (std::uint32_t i = 0; i < n; ++i) s.root[i] = find_root(s.root, i);
}

// Copies what every fan pass reports into the public diagnostics.
inline void report(const FanCounts& counts, const SharpRules& rules, CornerDiagnostics& diagnostics) {
  diagnostics.fans = counts.fans;
  diagnostics.degenerate_faces = counts.degenerate_faces;
  diagnostics.isolated_fans = counts.isolated;
  diagnostics.cancelled_fans = counts.cancelled;
  diagnostics.edges = counts.edges;
  diagnostics.edges.unmatched_listed = rules.listed.size() - counts.listed_found;
}

}  // namespace nk::detail

// The validation pass: every index and position checked once, in every build.
#include "mesh_scan.hpp"

#include <cmath>
#include <limits>
#include <string>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "normalkit/error.hpp"
#include "normalkit/threads.hpp"
#include "normalkit/topology.hpp"

namespace nk::detail {
namespace {

std::string format_vec(const Vec3& p) {
  auto number = [](float v) { return std::to_string(v); };
  return "(" + number(p.x) + ", " + number(p.y) + ", " + number(p.z) + ")";
}

// Bounds of positions[begin, end), and whether any coordinate there is non-finite. Written for
// the vectoriser: the coordinates are one flat float array read 48 at a time (16 vertices), each
// of the 48 lanes keeping its own minimum and maximum (lane j sees coordinate j % 3) and its own
// "poison" sum of x * 0, which is 0 for finite x and NaN once any x is Inf or NaN. Several times
// faster than a per-vertex test with a branch (measured: 1.4 ms against 8.6 ms for 2.6 M vertices).
PositionBox scan_range(std::span<const Vec3> positions, std::size_t begin, std::size_t end) {
  constexpr std::size_t lanes = 48;
  const float* x = &positions[begin].x;
  const std::size_t n = 3 * (end - begin);
  float lo[lanes], hi[lanes], poison[lanes];
  for (std::size_t j = 0; j < lanes; ++j) {
    lo[j] = std::numeric_limits<float>::infinity(), hi[j] = -lo[j], poison[j] = 0;
  }
  std::size_t i = 0;
  for (; i + lanes <= n; i += lanes) {
    for (std::size_t j = 0; j < lanes; ++j) {
      const float value = x[i + j];
      poison[j] += value * 0.0f;
      lo[j] = std::min(lo[j], value);
      hi[j] = std::max(hi[j], value);
    }
  }
  for (; i < n; ++i) {
    const std::size_t j = i % 3;
    poison[j] += x[i] * 0.0f;
    lo[j] = std::min(lo[j], x[i]);
    hi[j] = std::max(hi[j], x[i]);
  }
  PositionBox box;
  float poisoned = 0;
  for (std::size_t j = 0; j < lanes; ++j) {
    poisoned += poison[j];
    box.lo[j % 3] = std::min(box.lo[j % 3], lo[j]);
    box.hi[j % 3] = std::max(box.hi[j % 3], hi[j]);
  }
  if (!(poisoned == 0.0f)) {
    // Rare path: the first vertex with a non-finite coordinate (x - x is NaN exactly then).
    for (std::size_t v = begin; v < end; ++v) {
      const Vec3& p = positions[v];
      if (!((p.x - p.x) + (p.y - p.y) + (p.z - p.z) == 0.0f)) {
        box.first_bad = v;
        break;
      }
    }
  }
  return box;
}

PositionBox scan(std::span<const Vec3> positions) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, positions.size(), 1 << 16), PositionBox{},
      [&](const tbb::blocked_range<std::size_t>& range, PositionBox box) {
        box.join(scan_range(positions, range.begin(), range.end()));
        return box;
      },
      [](PositionBox a, const PositionBox& b) {
        a.join(b);
        return a;
      });
}

float scale_for(const PositionBox& box) {
  float extent = 0;
  for (int i = 0; i < 3; ++i) extent = std::max(extent, box.hi[i] - box.lo[i]);
  // hi - lo can overflow to Inf for coordinates near float max; halve first in that case.
  if (!std::isfinite(extent)) {
    for (int i = 0; i < 3; ++i) extent = std::max(extent, box.hi[i] * 0.5f - box.lo[i] * 0.5f);
    extent *= 2;
  }
  if (!(extent > 0) || !std::isfinite(extent)) return extent > 0 ? 0x1p-128f : 1.0f;
  int exponent = 0;
  std::frexp(extent, &exponent);  // extent = m * 2^exponent, m in [0.5, 1)
  // Edges are at most sqrt(3) * extent < 2^(exponent + 1).
  return std::ldexp(1.0f, -(exponent + 1));
}

// The smallest and largest of n indices, and the buckets (BlockBounds::buckets) they fall in.
struct IndexSummary {
  std::uint32_t lo = std::numeric_limits<std::uint32_t>::max(), hi = 0;
  std::uint64_t buckets = 0;
  void add(std::uint32_t v, unsigned shift) {
    lo = std::min(lo, v), hi = std::max(hi, v);
    buckets |= std::uint64_t(1) << ((v >> shift) & 63);  // & 63: an index this large is caught by hi
  }
};

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define NK_SUMMARISE_AVX2 1
// The first n - n % 8 indices, eight lanes at a time, into summary; returns how many it took.
// The bucket bits go into two 32-bit masks per lane, buckets 0-31 and 32-63: vpsllvd gives 0 for
// a count of 32 or more, so 1 << k lands in the first mask exactly when k < 32 and 1 << (k - 32)
// (as unsigned: huge when k < 32) in the second exactly when k >= 32. GCC's own vectorisation of
// the scalar loop (64-bit shifts) made the pass 3.3x slower; this one is faster than the 512-bit
// loop GCC had made of the bounds alone (CMakeLists.txt). Compiled for AVX2 whatever the build's
// target and chosen at run time (summarise), so that a portable build (NK_NATIVE=OFF) has it
// too: there the scalar loop made the check 4.5 -> 6.5 ms on two threads.
__attribute__((target("avx2"))) std::size_t summarise_eights(const std::uint32_t* v, std::size_t n, unsigned shift,
                                                             IndexSummary& summary) {
  const __m256i ones = _mm256_set1_epi32(1), thirty_two = _mm256_set1_epi32(32);
  const __m128i count = _mm_cvtsi32_si128(int(shift));
  __m256i lo = _mm256_set1_epi32(-1), hi = _mm256_setzero_si256(), low_buckets = hi, high_buckets = hi;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + i));
    lo = _mm256_min_epu32(lo, x), hi = _mm256_max_epu32(hi, x);
    const __m256i k = _mm256_srl_epi32(x, count);
    low_buckets = _mm256_or_si256(low_buckets, _mm256_sllv_epi32(ones, k));
    high_buckets = _mm256_or_si256(high_buckets, _mm256_sllv_epi32(ones, _mm256_sub_epi32(k, thirty_two)));
  }
  alignas(32) std::uint32_t l[8], h[8], lb[8], hb[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(l), lo);
  _mm256_store_si256(reinterpret_cast<__m256i*>(h), hi);
  _mm256_store_si256(reinterpret_cast<__m256i*>(lb), low_buckets);
  _mm256_store_si256(reinterpret_cast<__m256i*>(hb), high_buckets);
  for (int j = 0; j < 8; ++j) {
    summary.lo = std::min(summary.lo, l[j]), summary.hi = std::max(summary.hi, h[j]);
    summary.buckets |= lb[j] | (std::uint64_t(hb[j]) << 32);
  }
  return i;
}

bool have_avx2() {
#if defined(__AVX2__)
  return true;
#else
  static const bool have = __builtin_cpu_supports("avx2");
  return have;
#endif
}
#endif

IndexSummary summarise(const std::uint32_t* v, std::size_t n, unsigned shift) {
  IndexSummary summary;
  std::size_t i = 0;
#if defined(NK_SUMMARISE_AVX2)
  if (have_avx2()) i = summarise_eights(v, n, shift, summary);
#endif
  for (; i < n; ++i) summary.add(v[i], shift);
  return summary;
}

}  // namespace

void PositionBox::join(const PositionBox& other) {
  for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], other.lo[i]), hi[i] = std::max(hi[i], other.hi[i]);
  first_bad = std::min(first_bad, other.first_bad);
}

void PositionBox::add(std::size_t vertex, const Vec3& p) {
  const float c[3] = {p.x, p.y, p.z};
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::min(lo[i], c[i]), hi[i] = std::max(hi[i], c[i]);
    if (!std::isfinite(c[i])) first_bad = std::min(first_bad, vertex);  // min and max pass NaN by
  }
}

float box_scale(const PositionBox& box) { return scale_for(box); }

float position_scale(std::span<const Vec3> positions) { return scale_for(scan(positions)); }

void check_output_size(std::size_t got, std::size_t want, const char* what) {
  if (got != want)
    throw Error("output span has " + std::to_string(got) + " entries, but the mesh has " + std::to_string(want) + " " +
                what);
}

void check_position_count(std::size_t positions, std::size_t vertices) {
  if (positions != vertices)
    throw Error("positions have " + std::to_string(positions) + " entries, but the topology has " +
                std::to_string(vertices) + " vertices");
}

void check_corner_count(const MeshView& mesh) {
  if (mesh.indices.size() >= std::numeric_limits<std::uint32_t>::max())
    throw Error("mesh has " + std::to_string(mesh.indices.size()) + " corners; at most 4294967294 are supported");
}

float check_positions(std::span<const Vec3> positions) {
  if (positions.size() >= std::numeric_limits<std::uint32_t>::max())
    throw Error("mesh has " + std::to_string(positions.size()) + " vertices; at most 4294967294 are supported");
  const PositionBox box = scan(positions);
  if (box.first_bad != PositionBox::none)
    throw Error("vertex " + std::to_string(box.first_bad) + " has a non-finite coordinate " +
                format_vec(positions[box.first_bad]));
  return scale_for(box);
}

void check_faces(const MeshView& mesh) {
  if (mesh.face_offsets.empty()) {
    if (mesh.indices.size() % 3 != 0)
      throw Error("index count " + std::to_string(mesh.indices.size()) +
                  " is not a multiple of 3 (a mesh without face offsets is a list of triangles)");
    return;
  }
  const auto offsets = mesh.face_offsets;
  if (offsets.front() != 0)
    throw Error("face offsets must start at 0, but the first is " + std::to_string(offsets.front()));
  for (std::size_t f = 0; f + 1 < offsets.size(); ++f) {
    if (offsets[f + 1] < offsets[f] || offsets[f + 1] - offsets[f] < 3)
      throw Error("face " + std::to_string(f) + " has " +
                  (offsets[f + 1] < offsets[f] ? std::string("a negative number of")
                                               : std::to_string(offsets[f + 1] - offsets[f])) +
                  " corners; a face needs at least 3");
  }
  if (offsets.back() != mesh.indices.size())
    throw Error("the last face offset is " + std::to_string(offsets.back()) + ", but there are " +
                std::to_string(mesh.indices.size()) + " indices");
}

BlockBounds check_indices(const MeshView& mesh) {
  const std::size_t faces = mesh.face_count();
  const std::size_t blocks = (faces + faces_per_block - 1) / faces_per_block;
  BlockBounds bounds;
  bounds.min_vertex.resize(blocks);
  bounds.max_vertex.resize(blocks);
  bounds.buckets.resize(blocks);
  bounds.bucket_shift = bucket_shift_for(mesh.vertex_count());
  const unsigned shift = bounds.bucket_shift;
  const auto vertex_count = std::uint32_t(mesh.vertex_count());
  const std::uint32_t* indices = mesh.indices.data();
  auto scan_blocks = [&](std::size_t first_block, std::size_t end_block) {
    bool bad = false;
    for (std::size_t b = first_block; b < end_block; ++b) {
      const std::size_t begin = mesh.face_begin(b * faces_per_block);
      const std::size_t end = mesh.face_begin(std::min(faces, (b + 1) * faces_per_block));
      const IndexSummary summary = summarise(indices + begin, end - begin, shift);
      bounds.min_vertex[b] = summary.lo;
      bounds.max_vertex[b] = summary.hi;
      bounds.buckets[b] = summary.buckets;
      bad |= summary.hi >= vertex_count;
    }
    return bad;
  };
  const bool bad = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, blocks, 4), false,
      [&](const tbb::blocked_range<std::size_t>& range, bool so_far) {
        return scan_blocks(range.begin(), range.end()) || so_far;
      },
      [](bool a, bool b) { return a || b; });
  if (bad) {
    // Rare path: find the first bad corner in order, so the message is the same on every run.
    for (std::size_t c = 0; c < mesh.indices.size(); ++c) {
      if (indices[c] < vertex_count) continue;
      std::size_t face = c / 3;
      if (!mesh.face_offsets.empty())
        face = std::size_t(std::upper_bound(mesh.face_offsets.begin(), mesh.face_offsets.end(), c) -
                           mesh.face_offsets.begin()) -
               1;
      throw Error("index " + std::to_string(c) + " of face " + std::to_string(face) + " is " +
                  std::to_string(indices[c]) + ", but there are " + std::to_string(vertex_count) + " vertices");
    }
  }
  return bounds;
}

namespace {
BlockBounds copy_bounds(std::span<const std::uint32_t> min, std::span<const std::uint32_t> max,
                        std::span<const std::uint64_t> buckets, std::size_t vertex_count) {
  return {{min.begin(), min.end()},
          {max.begin(), max.end()},
          {buckets.begin(), buckets.end()},
          bucket_shift_for(vertex_count)};
}
}  // namespace

BlockBounds block_bounds(const Topology& topology) {
  return copy_bounds(topology.block_min_vertex(), topology.block_max_vertex(), topology.block_vertex_buckets(),
                     topology.vertex_count());
}

BlockBounds first_use_block_bounds(const Topology& topology) {
  return copy_bounds(topology.first_use_block_min_vertex(), topology.first_use_block_max_vertex(),
                     topology.first_use_block_vertex_buckets(), topology.vertex_count());
}

VertexPartition vertex_partition(std::size_t vertex_count, std::size_t face_count, const BlockBounds& bounds) {
  const std::size_t threads = thread_count();
  if (threads == 1 || face_count < parallel_face_threshold) return {vertex_count, 1};
  return {vertex_count, vertex_range_count(vertex_count, bounds, threads)};
}

std::size_t vertex_range_count(std::size_t vertex_count, const BlockBounds& bounds, std::size_t threads) {
  const std::size_t many = 4 * threads;
  std::size_t scanned = 0;
  for (std::size_t r = 0; r < many; ++r) {
    const auto first = std::uint32_t(vertex_count * r / many), end = std::uint32_t(vertex_count * (r + 1) / many);
    for (std::size_t b = 0; b < bounds.block_count(); ++b) scanned += block_touches(bounds, b, first, end);
  }
  return scanned <= 2 * bounds.block_count() ? many : threads;
}

}  // namespace nk::detail

namespace nk {

void validate(const MeshView& mesh) {
  detail::check_positions(mesh.positions);
  detail::check_faces(mesh);
  detail::check_indices(mesh);
}

}  // namespace nk

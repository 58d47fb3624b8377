// scatter_bound_bench: how fast can a vertex-normal scatter be at all? Plain single-threaded
// loops over the 5.2 M-triangle icosphere (nk::icosphere 9), each one step closer to what
// nk::vertex_normals does, beside nk::vertex_normals itself (Google Benchmark).
//
//   build-bench/nk_scatter_bound_bench [--benchmark_repetitions=N]
//
//   scatter/constant        every corner adds a constant into its vertex: indices read, sums
//                           read-modified-written, no positions, no arithmetic
//   scatter/cross           the area-weighted sum: cross product of two edges per face
//   scatter/cross+length    plus the sum of the terms' lengths (one sqrt per face), which the
//                           cancellation test of docs/normals.md needs
//   streaming/copy          the bytes the computation must move, streamed (the floor)
//   normalkit/area          nk::vertex_normals, area weighting, validation and all, 1 thread
//
// and what the scatter is bound by (each of these rules one explanation out or in):
//
//   scatter/cross/streams:N the faces cut into N parts, interleaved in one loop, each part into
//                           sums of its own: if chains of load-add-stores on the vertices that
//                           consecutive faces share held the loop up, this would be faster
//   scatter/cross/small     the area-weighted sum on the 20,480-triangle sphere, whose data stay
//                           in L1 and L2: per face against scatter/cross, the part memory plays
//   scatter/cross/masked16  one 16-byte masked load and store per vertex instead of three scalar
//                           ones (AVX-512F and VL builds only)
//   scatter/cross/float4    each vertex's sum a 16-byte aligned record (x, y, z, term count),
//                           one aligned load, add and store per corner (AVX-512F and VL builds
//                           only, like masked16): what src/core/record_sums.cpp does
//   scatter/cross/float4/streams:N  the same with the faces cut into N interleaved parts, each
//                           into records of its own, as scatter/cross/streams:N: whether the
//                           records' load-add-store chains on shared vertices hold the loop up
//   scatter/cross/strips    the faces as triangle strips (meshopt_stripify on the given face
//                           order), each vertex's terms from consecutive triangles of a strip
//                           added up in registers and stored once: fewer loads and stores per
//                           face, but each vertex sums its faces in strip order, not face order
//   scatter/cross/strips-optimised  the same after meshopt_optimizeVertexCacheStrip and a
//                           first-use renumbering of the vertices (about one index per triangle)
//   gather/face-vectors     no scatter: the area terms written once per face, then each vertex
//                           sums its faces' terms over a Topology's vertex -> corner lists (face
//                           order, so the same bits); the time excludes Topology::build
//   scatter/cross/twice     two threads at once, each the whole scatter/cross into sums of its
//                           own, reading the same faces at the same time (offset:0) or the
//                           second starting half a mesh later (offset:1): how much running both
//                           vCPUs slows each (the time is per thread)
//
// docs/benchmarks.md uses these to say what bounds the area-weighted target of the performance
// issue: with 12-byte sums even the first line was slower than the target; the 16-byte records
// of scatter/cross/float4, which the library now uses, are faster than that line.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/parallel_invoke.h>

#include <cmath>
#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#endif
#include <cstring>
#include <vector>

#include <meshoptimizer.h>

#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"

namespace {

const nk::Mesh& sphere() {
  static const nk::Mesh mesh = nk::icosphere(9);
  return mesh;
}

const nk::Mesh& small_sphere() {
  static const nk::Mesh mesh = nk::icosphere(5);
  return mesh;
}

void set_rate(benchmark::State& state, const nk::Mesh& mesh = sphere()) {
  state.counters["triangles/s"] =
      benchmark::Counter(double(mesh.face_count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["time/face"] = benchmark::Counter(
      double(mesh.face_count()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void scatter_constant(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  std::vector<nk::Vec3> sums(mesh.vertex_count());
  const std::uint32_t* indices = mesh.indices.data();
  for (auto _ : state) {
    std::fill(sums.begin(), sums.end(), nk::Vec3{});
    for (std::size_t c = 0; c < mesh.indices.size(); ++c) {
      nk::Vec3& s = sums[indices[c]];
      s.x += 1.0f, s.y += 2.0f, s.z += 3.0f;
    }
    benchmark::DoNotOptimize(sums.data());
    benchmark::ClobberMemory();
  }
  set_rate(state);
}

// The area term of face v (the cross product of two of its edges), added into its vertices'
// sums; with WithLength also its length into their length sums.
template <bool WithLength>
inline void add_cross(const nk::Vec3* p, const std::uint32_t* v, nk::Vec3* sums, float* lengths) {
  const nk::Vec3 a = p[v[0]], b = p[v[1]], c = p[v[2]];
  const float e1x = b.x - a.x, e1y = b.y - a.y, e1z = b.z - a.z;
  const float e2x = c.x - a.x, e2y = c.y - a.y, e2z = c.z - a.z;
  const float nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
  float length = 0;
  if constexpr (WithLength) length = std::sqrt(nx * nx + ny * ny + nz * nz);
  for (int k = 0; k < 3; ++k) {
    nk::Vec3& s = sums[v[k]];
    s.x += nx, s.y += ny, s.z += nz;
    if constexpr (WithLength) lengths[v[k]] += length;
  }
}

template <bool WithLength>
void scatter_cross(benchmark::State& state, const nk::Mesh& mesh) {
  std::vector<nk::Vec3> sums(mesh.vertex_count());
  std::vector<float> lengths(WithLength ? mesh.vertex_count() : 0);
  for (auto _ : state) {
    std::fill(sums.begin(), sums.end(), nk::Vec3{});
    std::fill(lengths.begin(), lengths.end(), 0.0f);
    for (std::size_t f = 0; f < mesh.face_count(); ++f)
      add_cross<WithLength>(mesh.positions.data(), mesh.indices.data() + 3 * f, sums.data(), lengths.data());
    benchmark::DoNotOptimize(sums.data());
    benchmark::DoNotOptimize(lengths.data());
    benchmark::ClobberMemory();
  }
  set_rate(state, mesh);
}

template <bool WithLength>
void scatter_cross_sphere(benchmark::State& state) {
  scatter_cross<WithLength>(state, sphere());
}

void scatter_cross_small(benchmark::State& state) { scatter_cross<false>(state, small_sphere()); }

// The faces in N equal parts, face i of every part in one iteration, each part into its own
// sums (so each vertex still sums its faces in order, and the parts' chains are independent).
template <int N>
void scatter_cross_streams(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  std::vector<std::vector<nk::Vec3>> sums(N, std::vector<nk::Vec3>(mesh.vertex_count()));
  const std::size_t part = mesh.face_count() / N;
  for (auto _ : state) {
    for (auto& s : sums) std::fill(s.begin(), s.end(), nk::Vec3{});
    for (std::size_t f = 0; f < part; ++f)
      for (int k = 0; k < N; ++k)
        add_cross<false>(mesh.positions.data(), mesh.indices.data() + 3 * (f + k * part), sums[k].data(), nullptr);
    for (auto& s : sums) benchmark::DoNotOptimize(s.data());
    benchmark::ClobberMemory();
  }
  set_rate(state);
}

// A strip-ordered copy of a triangle mesh: strip indices with ~0u between strips, and the
// positions they index.
struct Strips {
  std::vector<std::uint32_t> indices;
  std::vector<nk::Vec3> positions;
};

Strips make_strips(const nk::Mesh& mesh, bool optimised) {
  std::vector<std::uint32_t> faces = mesh.indices;
  Strips strips{{}, mesh.positions};
  if (optimised) {
    meshopt_optimizeVertexCacheStrip(faces.data(), mesh.indices.data(), faces.size(), mesh.vertex_count());
    std::vector<std::uint32_t> remap(mesh.vertex_count());
    meshopt_optimizeVertexFetchRemap(remap.data(), faces.data(), faces.size(), mesh.vertex_count());
    for (std::uint32_t& v : faces) v = remap[v];
    for (std::size_t v = 0; v < remap.size(); ++v) strips.positions[remap[v]] = mesh.positions[v];
  }
  strips.indices.resize(meshopt_stripifyBound(faces.size()));
  strips.indices.resize(meshopt_stripify(strips.indices.data(), faces.data(), faces.size(), mesh.vertex_count(), ~0u));
  return strips;
}

// Each strip [begin, end) of triangles (s[k-2], s[k-1], s[k]), every second one wound the
// other way: the two vertices still in the window keep their partial sums in registers, and
// the one leaving it adds its sum into memory, one read-modify-write per triangle instead of
// three.
void scatter_strips(const Strips& strips, nk::Vec3* sums) {
  const std::uint32_t* s = strips.indices.data();
  const nk::Vec3* p = strips.positions.data();
  const std::size_t n = strips.indices.size();
  auto add = [](nk::Vec3& into, const nk::Vec3& v) { into.x += v.x, into.y += v.y, into.z += v.z; };
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin;
    while (end < n && s[end] != ~0u) ++end;
    if (end - begin >= 3) {
      std::uint32_t va = s[begin], vb = s[begin + 1];
      nk::Vec3 pa = p[va], pb = p[vb], sa{}, sb{};
      for (std::size_t k = begin + 2; k < end; ++k) {
        const std::uint32_t vc = s[k];
        const nk::Vec3 pc = p[vc];
        const float e1x = pb.x - pa.x, e1y = pb.y - pa.y, e1z = pb.z - pa.z;
        const float e2x = pc.x - pa.x, e2y = pc.y - pa.y, e2z = pc.z - pa.z;
        const float sign = (k - begin) % 2 == 1 ? -1.0f : 1.0f;
        const nk::Vec3 t{sign * (e1y * e2z - e1z * e2y), sign * (e1z * e2x - e1x * e2z),
                         sign * (e1x * e2y - e1y * e2x)};
        add(sa, t);
        add(sb, t);
        add(sums[va], sa);
        va = vb, pa = pb, sa = sb;
        vb = vc, pb = pc, sb = t;
      }
      add(sums[va], sa);
      add(sums[vb], sb);
    }
    begin = end + 1;
  }
}

template <bool Optimised>
void scatter_cross_strips(benchmark::State& state) {
  static const Strips strips = make_strips(sphere(), Optimised);
  std::vector<nk::Vec3> sums(sphere().vertex_count());
  for (auto _ : state) {
    std::fill(sums.begin(), sums.end(), nk::Vec3{});
    scatter_strips(strips, sums.data());
    benchmark::DoNotOptimize(sums.data());
    benchmark::ClobberMemory();
  }
  state.counters["indices/face"] = double(strips.indices.size()) / double(sphere().face_count());
  set_rate(state);
}

#if defined(__AVX512F__) && defined(__AVX512VL__)
// scatter/cross with each 12-byte position and sum moved by one masked 16-byte access.
void scatter_cross_masked16(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  std::vector<float> sums(3 * mesh.vertex_count());
  const float* p = &mesh.positions[0].x;
  const std::uint32_t* indices = mesh.indices.data();
  const __mmask8 xyz = 0b111;
  for (auto _ : state) {
    std::fill(sums.begin(), sums.end(), 0.0f);
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
      const std::uint32_t* v = indices + 3 * f;
      const __m128 a = _mm_maskz_loadu_ps(xyz, p + 3 * v[0]);
      const __m128 e1 = _mm_sub_ps(_mm_maskz_loadu_ps(xyz, p + 3 * v[1]), a);
      const __m128 e2 = _mm_sub_ps(_mm_maskz_loadu_ps(xyz, p + 3 * v[2]), a);
      // e1 x e2 = (e1 * e2.yzx - e1.yzx * e2).yzx
      const __m128 e1_yzx = _mm_shuffle_ps(e1, e1, _MM_SHUFFLE(3, 0, 2, 1));
      const __m128 e2_yzx = _mm_shuffle_ps(e2, e2, _MM_SHUFFLE(3, 0, 2, 1));
      const __m128 t = _mm_sub_ps(_mm_mul_ps(e1, e2_yzx), _mm_mul_ps(e1_yzx, e2));
      const __m128 n = _mm_shuffle_ps(t, t, _MM_SHUFFLE(3, 0, 2, 1));
      for (int k = 0; k < 3; ++k) {
        float* s = sums.data() + 3 * v[k];
        _mm_mask_storeu_ps(s, xyz, _mm_add_ps(_mm_maskz_loadu_ps(xyz, s), n));
      }
    }
    benchmark::DoNotOptimize(sums.data());
    benchmark::ClobberMemory();
  }
  set_rate(state);
}
#endif

#if defined(__AVX512F__) && defined(__AVX512VL__)
// scatter/cross with each vertex's sum a 16-byte aligned record (x, y, z, term count): one
// aligned load, add and store per corner, no overlapping records; positions read by plain
// 16-byte loads (x, y, z and the next vertex's x, from a copy with one padding entry), what
// src/core/record_sums.cpp does.
template <int N>
void scatter_cross_float4(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  struct alignas(16) Record {
    float lanes[4];
  };
  std::vector<std::vector<Record>> records(N, std::vector<Record>(mesh.vertex_count()));
  std::vector<nk::Vec3> padded = mesh.positions;
  padded.push_back({});
  const float* p = &padded[0].x;
  const std::uint32_t* indices = mesh.indices.data();
  const __m128 one = _mm_setr_ps(0, 0, 0, 1);
  const __m128 keep = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0));
  auto add_face = [&](std::size_t f, __m128* s) {
    const std::uint32_t* v = indices + 3 * f;
    const __m128 a = _mm_loadu_ps(p + 3 * v[0]);
    const __m128 e1 = _mm_sub_ps(_mm_loadu_ps(p + 3 * v[1]), a);
    const __m128 e2 = _mm_sub_ps(_mm_loadu_ps(p + 3 * v[2]), a);
    const __m128 e1_yzx = _mm_shuffle_ps(e1, e1, _MM_SHUFFLE(3, 0, 2, 1));
    const __m128 e2_yzx = _mm_shuffle_ps(e2, e2, _MM_SHUFFLE(3, 0, 2, 1));
    const __m128 t = _mm_sub_ps(_mm_mul_ps(e1, e2_yzx), _mm_mul_ps(e1_yzx, e2));
    const __m128 n = _mm_add_ps(_mm_and_ps(keep, _mm_shuffle_ps(t, t, _MM_SHUFFLE(3, 0, 2, 1))), one);
    for (int k = 0; k < 3; ++k) s[v[k]] = _mm_add_ps(s[v[k]], n);
  };
  const std::size_t part = mesh.face_count() / N;
  for (auto _ : state) {
    __m128* sums[N];
    for (int k = 0; k < N; ++k) {
      std::fill(records[k].begin(), records[k].end(), Record{});
      sums[k] = reinterpret_cast<__m128*>(records[k].data());
    }
    for (std::size_t f = 0; f < part; ++f)
      for (int k = 0; k < N; ++k) add_face(f + k * part, sums[k]);
    for (std::size_t f = N * part; f < mesh.face_count(); ++f) add_face(f, sums[0]);
    for (auto& r : records) benchmark::DoNotOptimize(r.data());
    benchmark::ClobberMemory();
  }
  set_rate(state);
}
#endif

// scatter/cross run by two threads at once, each over the whole mesh into its own sums; the
// time is per thread (each thread's own loop), to set against scatter/cross on one.
void scatter_cross_twice(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  std::vector<nk::Vec3> sums[2] = {std::vector<nk::Vec3>(mesh.vertex_count()),
                                   std::vector<nk::Vec3>(mesh.vertex_count())};
  for (auto _ : state) {
    tbb::parallel_invoke(
        [&] {
          std::fill(sums[0].begin(), sums[0].end(), nk::Vec3{});
          for (std::size_t f = 0; f < mesh.face_count(); ++f)
            add_cross<false>(mesh.positions.data(), mesh.indices.data() + 3 * f, sums[0].data(), nullptr);
        },
        [&] {
          // offset:1 -- from the middle of the mesh on, so that the two threads do not read the
          // same data at the same time.
          std::fill(sums[1].begin(), sums[1].end(), nk::Vec3{});
          const std::size_t faces = mesh.face_count(), start = state.range(0) ? faces / 2 : 0;
          for (std::size_t f = start; f < faces; ++f)
            add_cross<false>(mesh.positions.data(), mesh.indices.data() + 3 * f, sums[1].data(), nullptr);
          for (std::size_t f = 0; f < start; ++f)
            add_cross<false>(mesh.positions.data(), mesh.indices.data() + 3 * f, sums[1].data(), nullptr);
        });
    benchmark::DoNotOptimize(sums[0].data());
    benchmark::DoNotOptimize(sums[1].data());
    benchmark::ClobberMemory();
  }
  set_rate(state);
}

// The area terms computed once per face into a buffer, then gathered per vertex over a
// Topology's vertex -> corner lists (ascending, i.e. face order): no read-modify-write at all.
void gather_face_vectors(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  static const nk::Topology topology = nk::Topology::build(mesh.view());
  std::vector<nk::Vec3> terms(mesh.face_count() + 1);
  std::vector<nk::Vec3> sums(mesh.vertex_count());
  const std::uint32_t* offsets = topology.corner_offsets().data();
  const std::uint32_t* corners = topology.vertex_corners().data();
  for (auto _ : state) {
    const nk::Vec3* p = mesh.positions.data();
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
      const std::uint32_t* v = mesh.indices.data() + 3 * f;
      const nk::Vec3 a = p[v[0]], b = p[v[1]], c = p[v[2]];
      const float e1x = b.x - a.x, e1y = b.y - a.y, e1z = b.z - a.z;
      const float e2x = c.x - a.x, e2y = c.y - a.y, e2z = c.z - a.z;
      terms[f].x = e1y * e2z - e1z * e2y, terms[f].y = e1z * e2x - e1x * e2z, terms[f].z = e1x * e2y - e1y * e2x;
    }
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
      float x = 0, y = 0, z = 0;
      for (std::uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) {
        const nk::Vec3& t = terms[corners[k] / 3];
        x += t.x, y += t.y, z += t.z;
      }
      sums[v] = {x, y, z};
    }
    benchmark::DoNotOptimize(sums.data());
    benchmark::ClobberMemory();
  }
  set_rate(state);
}

void streaming_copy(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  // Indices and positions read once, normals written once.
  const std::size_t in_bytes = mesh.indices.size() * 4 + mesh.positions.size() * 12;
  std::vector<char> source(in_bytes, 1), target(mesh.positions.size() * 12);
  for (auto _ : state) {
    // Read everything (sum of words), write the output-sized part.
    std::uint64_t sum = 0;
    const auto* words = reinterpret_cast<const std::uint64_t*>(source.data());
    for (std::size_t i = 0; i < in_bytes / 8; ++i) sum += words[i];
    std::memset(target.data(), int(sum & 0x7f), target.size());
    benchmark::DoNotOptimize(sum);
    benchmark::ClobberMemory();
  }
  set_rate(state);
}

void normalkit_area(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  std::vector<nk::Vec3> out(mesh.vertex_count());
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  for (auto _ : state) {
    nk::vertex_normals(mesh.view(), out, {.weighting = nk::Weighting::Area});
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  set_rate(state);
}

}  // namespace

BENCHMARK(scatter_constant)->Name("scatter/constant")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_sphere<false>)->Name("scatter/cross")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_sphere<true>)->Name("scatter/cross+length")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_streams<2>)->Name("scatter/cross/streams:2")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_streams<4>)->Name("scatter/cross/streams:4")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_small)->Name("scatter/cross/small")->Unit(benchmark::kMicrosecond);
BENCHMARK(scatter_cross_strips<false>)->Name("scatter/cross/strips")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_strips<true>)->Name("scatter/cross/strips-optimised")->Unit(benchmark::kMillisecond);
#if defined(__AVX512F__) && defined(__AVX512VL__)
BENCHMARK(scatter_cross_masked16)->Name("scatter/cross/masked16")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_float4<1>)->Name("scatter/cross/float4")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_float4<2>)->Name("scatter/cross/float4/streams:2")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross_float4<4>)->Name("scatter/cross/float4/streams:4")->Unit(benchmark::kMillisecond);
#endif
BENCHMARK(scatter_cross_twice)
    ->Name("scatter/cross/twice")
    ->ArgName("offset")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(gather_face_vectors)->Name("gather/face-vectors")->Unit(benchmark::kMillisecond);
BENCHMARK(streaming_copy)->Name("streaming/copy")->Unit(benchmark::kMillisecond);
BENCHMARK(normalkit_area)->Name("normalkit/area")->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();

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
// docs/benchmarks.md uses these to say why the area-weighted target of the performance issue is
// out of reach for a scatter: the first line alone is slower than the target.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"

namespace {

const nk::Mesh& sphere() {
  static const nk::Mesh mesh = nk::icosphere(9);
  return mesh;
}

void set_rate(benchmark::State& state) {
  state.counters["triangles/s"] =
      benchmark::Counter(double(sphere().face_count()), benchmark::Counter::kIsIterationInvariantRate);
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

template <bool WithLength>
void scatter_cross(benchmark::State& state) {
  const nk::Mesh& mesh = sphere();
  std::vector<nk::Vec3> sums(mesh.vertex_count());
  std::vector<float> lengths(WithLength ? mesh.vertex_count() : 0);
  const nk::Vec3* p = mesh.positions.data();
  const std::uint32_t* indices = mesh.indices.data();
  for (auto _ : state) {
    std::fill(sums.begin(), sums.end(), nk::Vec3{});
    std::fill(lengths.begin(), lengths.end(), 0.0f);
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
      const std::uint32_t* v = indices + 3 * f;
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
    benchmark::DoNotOptimize(sums.data());
    benchmark::DoNotOptimize(lengths.data());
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
BENCHMARK(scatter_cross<false>)->Name("scatter/cross")->Unit(benchmark::kMillisecond);
BENCHMARK(scatter_cross<true>)->Name("scatter/cross+length")->Unit(benchmark::kMillisecond);
BENCHMARK(streaming_copy)->Name("streaming/copy")->Unit(benchmark::kMillisecond);
BENCHMARK(normalkit_area)->Name("normalkit/area")->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();

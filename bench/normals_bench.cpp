// normals_bench: normalkit's face normals, vertex normals, corner normals (crease 30) and
// Topology build on large generated meshes, on 1 and 2 threads (Google Benchmark).
//
//   build-bench/nk_normals_bench [--benchmark_filter=REGEX] [--benchmark_repetitions=N]
//
// Meshes: icospheres of 1.3 M and 5.2 M triangles (nk::icosphere 8 and 9), vertices in order of
// first use, and the 5.2 M one with its vertices randomly renumbered (nk::shuffle_vertices), the
// cache-hostile layout a badly ordered asset has. Each mesh is made once, on first use, and
// kept: making the 5.2 M sphere costs more than many iterations of what is measured.
//
// Names read benchmark/mesh/weighting/threads:N. Counters:
//   triangles/s  faces processed per second;
//   bytes_per_second  the least traffic any implementation needs (indices and positions read
//                once, one output vector written per output element), per second of wall time —
//                compare it with the machine's streaming bandwidth (bench/peers floor) to see
//                how far from the memory the code is.
// Threads are limited with tbb::global_control for the duration of the benchmark; wall time is
// reported (UseRealTime), since CPU time of the calling thread says nothing about a parallel
// loop. Side-by-side numbers with other libraries: scripts/bench-peers.sh.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <map>
#include <memory>
#include <string>

#include "normalkit/corners.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"

namespace {

struct MeshCase {
  std::string name;
  int level;
  bool shuffled;
};

const MeshCase mesh_cases[] = {
    {"sphere-1.3M", 8, false},
    {"sphere-5.2M", 9, false},
    {"sphere-5.2M-shuffled", 9, true},
};

// Built on first use and kept for the whole run; the topology likewise, for the reuse path.
struct Prepared {
  nk::Mesh mesh;
  std::unique_ptr<nk::Topology> topology;
};

Prepared& prepared(const MeshCase& c) {
  static std::map<std::string, Prepared> cache;
  auto it = cache.find(c.name);
  if (it == cache.end()) {
    Prepared p;
    p.mesh = c.shuffled ? nk::shuffle_vertices(nk::icosphere(c.level), 20240601) : nk::icosphere(c.level);
    it = cache.emplace(c.name, std::move(p)).first;
  }
  return it->second;
}

const nk::Topology& topology_of(const MeshCase& c) {
  Prepared& p = prepared(c);
  if (!p.topology) p.topology = std::make_unique<nk::Topology>(nk::Topology::build(p.mesh.view()));
  return *p.topology;
}

// Least traffic: 12 bytes of indices per triangle and 12 of positions per vertex read, plus
// 12 bytes written per output vector.
void set_counters(benchmark::State& state, const nk::Mesh& mesh, std::size_t outputs) {
  const double faces = double(mesh.face_count());
  state.counters["triangles/s"] = benchmark::Counter(faces, benchmark::Counter::kIsIterationInvariantRate);
  const double bytes = 12.0 * faces + 12.0 * double(mesh.vertex_count()) + 12.0 * double(outputs);
  state.SetBytesProcessed(std::int64_t(bytes * double(state.iterations())));
}

void face_normals(benchmark::State& state, const MeshCase& c, int threads) {
  const nk::Mesh& mesh = prepared(c).mesh;
  std::vector<nk::Vec3> out(mesh.face_count());
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  for (auto _ : state) {
    nk::face_normals(mesh.view(), out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, mesh, out.size());
}

void vertex_normals(benchmark::State& state, const MeshCase& c, nk::Weighting weighting, int threads) {
  const nk::Mesh& mesh = prepared(c).mesh;
  std::vector<nk::Vec3> out(mesh.vertex_count());
  const nk::NormalOptions options{.weighting = weighting};
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  for (auto _ : state) {
    nk::vertex_normals(mesh.view(), out, options);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, mesh, out.size());
}

void vertex_normals_reused_topology(benchmark::State& state, const MeshCase& c, nk::Weighting weighting, int threads) {
  const nk::Mesh& mesh = prepared(c).mesh;
  const nk::Topology& topology = topology_of(c);
  std::vector<nk::Vec3> out(mesh.vertex_count());
  const nk::NormalOptions options{.weighting = weighting};
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  for (auto _ : state) {
    nk::vertex_normals(topology, mesh.positions, out, options);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, mesh, out.size());
}

// Corner normals at a 30-degree crease (area weighting), from scratch or over the reused
// Topology: one output vector per corner.
void corner_normals(benchmark::State& state, const MeshCase& c, bool reuse, int threads) {
  const nk::Mesh& mesh = prepared(c).mesh;
  std::vector<nk::Vec3> out(mesh.indices.size());
  nk::CornerOptions options;
  options.weighting = nk::Weighting::Area;
  options.sharp.crease_angle_degrees = 30.0f;
  const nk::Topology* topology = reuse ? &topology_of(c) : nullptr;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  for (auto _ : state) {
    if (topology)
      nk::corner_normals(*topology, mesh.positions, out, options);
    else
      nk::corner_normals(mesh.view(), out, options);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  set_counters(state, mesh, out.size());
}

void topology_build(benchmark::State& state, const MeshCase& c, int threads) {
  const nk::Mesh& mesh = prepared(c).mesh;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  for (auto _ : state) {
    nk::Topology topology = nk::Topology::build(mesh.view());
    benchmark::DoNotOptimize(topology.vertex_corners().data());
  }
  // The build reads the indices and writes the corner lists (4 bytes per corner) and offsets.
  const double faces = double(mesh.face_count());
  state.counters["triangles/s"] = benchmark::Counter(faces, benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(
      std::int64_t((12.0 * faces + 12.0 * faces + 4.0 * double(mesh.vertex_count())) * double(state.iterations())));
}

constexpr nk::Weighting all_weightings[] = {
    nk::Weighting::Area,
    nk::Weighting::Angle,
    nk::Weighting::Uniform,
    nk::Weighting::Max,
    nk::Weighting::InverseEdgeLength,
    nk::Weighting::InverseSqrtEdgeLength,
    nk::Weighting::AreaAngle,
};

template <class F>
void add(const std::string& name, F&& body) {
  benchmark::RegisterBenchmark(name.c_str(), std::forward<F>(body))->UseRealTime()->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
  for (const MeshCase& c : mesh_cases) {
    for (int threads : {1, 2}) {
      const std::string suffix = "/threads:" + std::to_string(threads);
      add("face_normals/" + c.name + suffix, [&c, threads](benchmark::State& s) { face_normals(s, c, threads); });
      for (nk::Weighting w : all_weightings) {
        const std::string tail = "/" + c.name + "/" + nk::to_string(w) + suffix;
        add("vertex_normals" + tail, [&c, w, threads](benchmark::State& s) { vertex_normals(s, c, w, threads); });
        add("vertex_normals_reused_topology" + tail,
            [&c, w, threads](benchmark::State& s) { vertex_normals_reused_topology(s, c, w, threads); });
      }
      add("corner_normals/" + c.name + "/crease30" + suffix,
          [&c, threads](benchmark::State& s) { corner_normals(s, c, false, threads); });
      add("corner_normals_reused_topology/" + c.name + "/crease30" + suffix,
          [&c, threads](benchmark::State& s) { corner_normals(s, c, true, threads); });
      add("topology_build/" + c.name + suffix, [&c, threads](benchmark::State& s) { topology_build(s, c, threads); });
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// normals_bench: normalkit's face normals, vertex normals, corner normals (crease 30) and
// Topology build on large generated meshes, on 1 and 2 threads (Google Benchmark).
//
//   build-bench/nk_normals_bench [--benchmark_filter=REGEX] [--benchmark_repetitions=N]
//
// Meshes: icospheres of 1.3 M and 5.2 M triangles (nk::icosphere 8 and 9), vertices in order of
// first use, and the 5.2 M one with its vertices randomly renumbered (nk::shuffle_vertices), the
// cache-hostile layout a badly ordered asset has. The spheres have no sharp edge at 30 degrees,
// so two meshes with real creases measure corner normals where vertices must be grouped:
//   ridged-grid-5.1M  a 1600 x 1600 grid of quads (two triangles each) whose height is a
//                     triangle wave across x, slopes of +-45 degrees: 31 ridge and valley lines
//                     of 1600 edges each at 90 degrees, 49,600 sharp edges, 2% of the vertices
//                     on a crease (plus the boundary, whose open fans are grouped too);
//   fandisk-13M       ../shared/data/meshes/fandisk.off (a CAD part, 12,946 triangles), 1-to-4
//                     midpoint subdivided five times (4^4 gives only 3.3 M); midpoint
//                     subdivision keeps flat facets flat, so its creases stay sharp; vertices
//                     then renumbered in order of first use, like the spheres'. Skipped,
//                     with a message, when the file is absent (NK_SHARED_DATA=DIR overrides
//                     where shared/data is looked for).
//   elephant-5.7M     ../shared/data/meshes/refined_elephant.off (a scan, 88,928 triangles in an
//                     order unrelated to where they lie), subdivided three times, in first-use
//                     vertex order, as the peer benchmark makes its real-scan mesh;
//   elephant-5.7M-face-order  the same after `normalkit normals --reorder-faces`'s reordering
//                     (vertex-cache face order, vertices in first use), whose cost is
//                     vertex_cache_face_order/elephant-5.7M (/gpu: the order for a GPU,
//                     nk::FaceOrderFor::Gpu, which `--reorder-faces=gpu` computes).
// Each mesh is made once, on first use, and kept: making the 5.2 M sphere costs more than many
// iterations of what is measured.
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

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>

#include "normalkit/corners.hpp"
#include "normalkit/face_order.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/split.hpp"
#include "normalkit/topology.hpp"

namespace {

enum class Source { Sphere, ShuffledSphere, RidgedGrid, Fandisk, Elephant, ElephantFaceOrder };

struct MeshCase {
  std::string name;
  int level;  // icosphere subdivisions, grid cells per side, or subdivisions of the file
  Source source;
};

const MeshCase mesh_cases[] = {
    {"sphere-1.3M", 8, Source::Sphere},
    {"sphere-5.2M", 9, Source::Sphere},
    {"sphere-5.2M-shuffled", 9, Source::ShuffledSphere},
    {"ridged-grid-5.1M", 1600, Source::RidgedGrid},
    {"fandisk-13M", 5, Source::Fandisk},
    {"elephant-5.7M", 3, Source::Elephant},
    {"elephant-5.7M-face-order", 3, Source::ElephantFaceOrder},
};

// The grid of the header: (n + 1)^2 vertices row by row, z a triangle wave of x with period
// 2 * 51 cells and slope 1 (so every quad is planar and its two triangles coplanar), two
// triangles per quad, faces row by row (the order a mesher or a height-field export leaves).
nk::Mesh ridged_grid(int n) {
  constexpr int half_period = 51;
  nk::Mesh mesh;
  const float cell = 1.0f / float(n);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const int phase = i % (2 * half_period);
      const int height = phase <= half_period ? phase : 2 * half_period - phase;
      mesh.positions.push_back({float(i) * cell, float(j) * cell, float(height) * cell});
    }
  const auto at = [n](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      mesh.indices.insert(mesh.indices.end(),
                          {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)});
  return mesh;
}

std::filesystem::path shared_data() {
  if (const char* dir = std::getenv("NK_SHARED_DATA")) return dir;
  // bench/normals_bench.cpp -> ../shared/data beside the project.
  return std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "shared" / "data";
}

// OFF as the shared data has it: "OFF", counts, "x y z" lines, "n i0 i1 ..." faces (polygons
// split into fans), '#' comments. Empty mesh when the file is absent or not such a file.
nk::Mesh read_off(const std::filesystem::path& path) {
  std::ifstream in(path);
  nk::Mesh mesh;
  std::string word;
  if (!(in >> word) || word != "OFF") return mesh;
  const auto skip_comments = [&in] {
    while (in >> std::ws && in.peek() == '#') in.ignore(1 << 20, '\n');
  };
  std::size_t vertices = 0, faces = 0, edges = 0;
  skip_comments();
  in >> vertices >> faces >> edges;
  for (std::size_t v = 0; v < vertices && in; ++v) {
    skip_comments();
    nk::Vec3 p;
    in >> p.x >> p.y >> p.z;
    mesh.positions.push_back(p);
  }
  for (std::size_t f = 0; f < faces && in; ++f) {
    skip_comments();
    std::size_t n = 0;
    in >> n;
    std::vector<std::uint32_t> corners(n);
    for (std::uint32_t& c : corners) in >> c;
    for (std::size_t k = 1; k + 1 < n; ++k)
      mesh.indices.insert(mesh.indices.end(), {corners[0], corners[k], corners[k + 1]});
  }
  if (!in) return {};
  return mesh;
}

// 1-to-4 midpoint subdivision: (a b c) becomes (a ab ca) (b bc ab) (c ca bc) (ab bc ca), one new
// vertex per edge at the midpoint (not smoothed: flat facets stay flat, creases stay sharp),
// numbered in the order the faces first reach it, the four children of a face consecutive.
nk::Mesh subdivide(const nk::Mesh& mesh) {
  nk::Mesh out;
  out.positions = mesh.positions;
  out.indices.reserve(4 * mesh.indices.size());
  std::unordered_map<std::uint64_t, std::uint32_t> midpoints(mesh.indices.size());
  const auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    const auto [it, added] = midpoints.try_emplace(key, std::uint32_t(out.positions.size()));
    if (added) {
      const nk::Vec3 p = mesh.positions[a], q = mesh.positions[b];
      out.positions.push_back({(p.x + q.x) * 0.5f, (p.y + q.y) * 0.5f, (p.z + q.z) * 0.5f});
    }
    return it->second;
  };
  for (std::size_t f = 0; f < mesh.indices.size() / 3; ++f) {
    const std::uint32_t a = mesh.indices[3 * f], b = mesh.indices[3 * f + 1], c = mesh.indices[3 * f + 2];
    const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.indices.insert(out.indices.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
  }
  return out;
}

// The vertices renumbered in the order the faces first use them, as mesh optimisers leave
// them (unused vertices dropped). Subdivision alone would keep the coarse vertices first and
// each level's midpoints after them, so that every face spans the whole index range.
nk::Mesh in_first_use_order(nk::Mesh mesh) {
  constexpr std::uint32_t unset = 0xffffffffu;
  std::vector<std::uint32_t> new_index(mesh.positions.size(), unset);
  std::vector<nk::Vec3> positions;
  positions.reserve(mesh.positions.size());
  for (std::uint32_t& v : mesh.indices) {
    if (new_index[v] == unset) new_index[v] = std::uint32_t(positions.size()), positions.push_back(mesh.positions[v]);
    v = new_index[v];
  }
  mesh.positions = std::move(positions);
  return mesh;
}

// The faces in vertex-cache order and the vertices in first use by them: what
// `normalkit normals --reorder-faces` computes on (normalkit/face_order.hpp).
nk::Mesh in_face_order(nk::Mesh mesh) {
  const std::vector<std::uint32_t> face_order = nk::vertex_cache_face_order(mesh.view());
  mesh = nk::renumber_faces(std::move(mesh), face_order);
  const std::vector<std::uint32_t> vertex_order = nk::first_use_order(mesh.view());
  return nk::renumber_vertices(std::move(mesh), vertex_order);
}

// The shared-data file a mesh is made from (empty for the generated ones).
std::filesystem::path source_file(const MeshCase& c) {
  if (c.source == Source::Fandisk) return shared_data() / "meshes" / "fandisk.off";
  if (c.source == Source::Elephant || c.source == Source::ElephantFaceOrder)
    return shared_data() / "meshes" / "refined_elephant.off";
  return {};
}

nk::Mesh make_mesh(const MeshCase& c) {
  switch (c.source) {
    case Source::Sphere: return nk::icosphere(c.level);
    case Source::ShuffledSphere: return nk::shuffle_vertices(nk::icosphere(c.level), 20240601);
    case Source::RidgedGrid: return ridged_grid(c.level);
    case Source::Fandisk:
    case Source::Elephant: {
      nk::Mesh mesh = read_off(source_file(c));
      for (int i = 0; i < c.level && !mesh.indices.empty(); ++i) mesh = subdivide(mesh);
      return in_first_use_order(std::move(mesh));
    }
    case Source::ElephantFaceOrder: return in_face_order(make_mesh({c.name, c.level, Source::Elephant}));
  }
  return {};
}

// The file-based meshes exist only beside the shared data.
bool available(const MeshCase& c) { return source_file(c).empty() || std::filesystem::exists(source_file(c)); }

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
    p.mesh = make_mesh(c);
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

// The face reordering of --reorder-faces itself (one thread: meshoptimizer's is sequential).
void face_order(benchmark::State& state, const MeshCase& c, nk::FaceOrderFor target) {
  const nk::Mesh& mesh = prepared(c).mesh;
  for (auto _ : state) {
    const std::vector<std::uint32_t> order = nk::vertex_cache_face_order(mesh.view(), target);
    benchmark::DoNotOptimize(order.data());
  }
  state.counters["triangles/s"] =
      benchmark::Counter(double(mesh.face_count()), benchmark::Counter::kIsIterationInvariantRate);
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
    if (!available(c)) {
      std::fprintf(stderr, "nk_normals_bench: skipping %s: %s not found (set NK_SHARED_DATA to shared/data)\n",
                   c.name.c_str(), source_file(c).string().c_str());
      continue;
    }
    if (c.source == Source::Elephant) {
      add("vertex_cache_face_order/" + c.name,
          [&c](benchmark::State& s) { face_order(s, c, nk::FaceOrderFor::CpuPasses); });
      add("vertex_cache_face_order/" + c.name + "/gpu",
          [&c](benchmark::State& s) { face_order(s, c, nk::FaceOrderFor::Gpu); });
    }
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

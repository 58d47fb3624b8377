// The GPU-output path: nk::split_vertices against meshoptimizer's
// meshopt_generateVertexRemapMulti, the tool a GPU pipeline would otherwise use, on the same
// input in the same run; and nk::orient_faces beside nk::vertex_normals on the same mesh, for
// scale (the price of --orient relative to the normals themselves).
//
// Input: nk::icosphere(9) (2.6 M vertices, 5.2 M triangles, 15.7 M corners) with one normal per
// corner, either smooth (every corner of a vertex has the vertex normal: no split) or flat (the
// face normal: every corner its own vertex). meshoptimizer sees the unindexed corner streams
// (the old vertex number and the normal of each corner), which is the same equivalence as ours;
// preparing those streams is not timed. Before timing, the program checks that both give the
// same partition of the corners (the oracle), and exits 1 if not.
//
//   nk_gpu_output_bench [--subdivisions N] [benchmark flags]      (N = 9 by default)
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <meshoptimizer.h>
#include <tbb/global_control.h>

#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/orient.hpp"
#include "normalkit/split.hpp"

namespace {

struct Case {
  nk::Mesh mesh;
  std::vector<nk::Vec3> corner_normals;
  std::vector<std::uint32_t> corner_vertex;  // the soup stream for meshoptimizer: old vertex per corner
};

int subdivisions = 9;

Case make_case(bool flat, bool shuffled) {
  Case c;
  c.mesh = nk::icosphere(subdivisions);
  if (shuffled) c.mesh = nk::shuffle_vertices(c.mesh, 1);
  const nk::MeshView view = c.mesh.view();
  if (flat) {
    const std::vector<nk::Vec3> faces = nk::face_normals(view);
    for (std::size_t k = 0; k < c.mesh.indices.size(); ++k) c.corner_normals.push_back(faces[k / 3]);
  } else {
    const std::vector<nk::Vec3> vertices = nk::vertex_normals(view);
    for (const std::uint32_t v : c.mesh.indices) c.corner_normals.push_back(vertices[v]);
  }
  c.corner_vertex = c.mesh.indices;
  return c;
}

const Case& the_case(int which) {
  static Case cases[3] = {make_case(false, false), make_case(true, false), make_case(false, true)};
  return cases[which];
}
const char* case_name(int which) { return which == 0 ? "smooth" : which == 1 ? "flat" : "smooth-shuffled"; }

std::size_t meshopt_remap(const Case& c, std::vector<unsigned int>& remap) {
  const meshopt_Stream streams[] = {{c.corner_vertex.data(), sizeof(std::uint32_t), sizeof(std::uint32_t)},
                                    {c.corner_normals.data(), sizeof(nk::Vec3), sizeof(nk::Vec3)}};
  remap.resize(c.corner_vertex.size());
  return meshopt_generateVertexRemapMulti(remap.data(), nullptr, c.corner_vertex.size(), c.corner_vertex.size(),
                                          streams, 2);
}

// Same partition: corners share a normalkit vertex exactly when they share a meshoptimizer one.
bool same_partition(const std::vector<std::uint32_t>& a, const std::vector<unsigned int>& b, std::size_t a_count,
                    std::size_t b_count) {
  if (a_count != b_count) return false;
  std::vector<std::uint32_t> a_to_b(a_count, ~0u);
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a_to_b[a[k]] == ~0u) a_to_b[a[k]] = b[k];
    if (a_to_b[a[k]] != b[k]) return false;
  }
  return true;
}

void BM_normalkit(benchmark::State& state) {
  const Case& c = the_case(int(state.range(0)));
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(1)));
  std::size_t vertices = 0;
  for (auto _ : state) {
    const nk::VertexSplit split = nk::split_vertices(c.mesh.view(), c.corner_normals);
    vertices = split.new_to_old.size();
    benchmark::DoNotOptimize(split.indices.data());
  }
  state.SetLabel(std::string(case_name(int(state.range(0)))) + ", " + std::to_string(vertices) + " vertices out");
  state.counters["corners/s"] =
      benchmark::Counter(double(c.mesh.indices.size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_meshopt(benchmark::State& state) {
  const Case& c = the_case(int(state.range(0)));
  std::vector<unsigned int> remap;
  std::size_t vertices = 0;
  for (auto _ : state) {
    vertices = meshopt_remap(c, remap);
    benchmark::DoNotOptimize(remap.data());
  }
  state.SetLabel(std::string(case_name(int(state.range(0)))) + ", " + std::to_string(vertices) + " vertices out");
  state.counters["corners/s"] =
      benchmark::Counter(double(c.mesh.indices.size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_orient_faces(benchmark::State& state) {
  const Case& c = the_case(0);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(nk::orient_faces(c.mesh.view()).flip.data());
  state.counters["faces/s"] =
      benchmark::Counter(double(c.mesh.face_count()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_vertex_normals(benchmark::State& state) {
  const Case& c = the_case(0);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  std::vector<nk::Vec3> normals(c.mesh.vertex_count());
  for (auto _ : state) benchmark::DoNotOptimize(nk::vertex_normals(c.mesh.view(), normals).total());
  state.counters["faces/s"] =
      benchmark::Counter(double(c.mesh.face_count()), benchmark::Counter::kIsIterationInvariantRate);
}

// Case x threads for normalkit (meshoptimizer is single-threaded).
BENCHMARK(BM_normalkit)->ArgsProduct({{0, 1, 2}, {1, 2}})->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_meshopt)->ArgsProduct({{0, 1, 2}})->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_orient_faces)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_vertex_normals)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--subdivisions") == 0) {
      subdivisions = std::stoi(argv[i + 1]);
      for (int j = i; j + 2 < argc; ++j) argv[j] = argv[j + 2];
      argc -= 2;
      break;
    }
  for (int which = 0; which < 3; ++which) {  // the oracle
    const Case& c = the_case(which);
    const nk::VertexSplit split = nk::split_vertices(c.mesh.view(), c.corner_normals);
    std::vector<unsigned int> remap;
    const std::size_t meshopt_vertices = meshopt_remap(c, remap);
    const bool same = same_partition(split.indices, remap, split.new_to_old.size(), meshopt_vertices);
    std::printf("oracle %-16s corners %zu  normalkit %zu vertices  meshoptimizer %zu vertices  %s\n", case_name(which),
                c.mesh.indices.size(), split.new_to_old.size(), meshopt_vertices,
                same ? "same partition" : "DIFFERENT");
    if (!same) return 1;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// floor: how fast this machine moves the bytes a vertex-normal computation cannot avoid.
//
//   nk_peer_floor [--runs N] mesh.raw...
//
// Any vertex-normal code must read every index and every position at least once and write
// every normal once: 12 bytes per triangle + 24 bytes per vertex. Here those bytes are moved
// by the simplest streaming loops there are (a sum over the indices, then a triad
// normal = position * s over the vertices, s taken from the sum so that neither loop can be
// dropped), on 1 and 2 threads. No real computation can beat it; the ratio "time / floor" says
// how far from the memory a method is. The output is written into a buffer allocated once, as
// normalkit's callers do, so page faults are not in the floor. Compiled for 256-bit vectors
// (bench/peers/CMakeLists.txt): here those loops stream faster than 512-bit or 128-bit ones.
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <cstdio>

#include "harness.hpp"

namespace {

void stream(const bench::RawMesh& mesh, std::vector<float>& normals) {
  // Static partitioning in big chunks: the work per element is the same everywhere, and each
  // thread then streams one contiguous range, as a hardware prefetcher likes.
  const std::uint32_t* indices = mesh.indices.data();
  const std::size_t n_indices = mesh.indices.size();
  const std::uint64_t index_sum = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n_indices, 1 << 16), std::uint64_t(0),
      [&](const tbb::blocked_range<std::size_t>& r, std::uint64_t sum) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) sum += indices[i];
        return sum;
      },
      [](std::uint64_t a, std::uint64_t b) { return a + b; }, tbb::static_partitioner());
  const float s = 1.0f + float(index_sum & 1);  // 1 or 2: data-dependent, so the sum is needed
  const float* positions = mesh.positions.data();
  float* out = normals.data();
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, mesh.positions.size(), 1 << 16),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) out[i] = positions[i] * s;
      },
      tbb::static_partitioner());
}

}  // namespace

int main(int argc, char** argv) try {
  const bench::Arguments arguments = bench::parse_arguments(argc, argv);
  for (const std::string& path : arguments.meshes) {
    const bench::RawMesh mesh = bench::read_raw(path);
    std::vector<float> normals(mesh.positions.size(), 0.0f);
    const double bytes = 12.0 * double(mesh.triangle_count()) + 24.0 * double(mesh.vertex_count());
    for (int threads : {1, 2}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
      const bench::Timing timing = bench::measure(arguments.runs, [&] { stream(mesh, normals); });
      char note[64];
      std::snprintf(note, sizeof note, "%.0f MB moved, %.1f GB/s", bytes / 1e6, bytes / (timing.median_ms * 1e6));
      bench::print_result(mesh, "floor", "streaming read + write", "-", threads, NAN, timing, note);
    }
    std::fprintf(stderr, "floor: %s checksum %.6g\n", mesh.name.c_str(),
                 bench::checksum(normals.data(), normals.size()));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "floor: %s\n", e.what());
  return 2;
}

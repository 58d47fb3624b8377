// normalkit's own numbers, measured the same way as the peers: same mesh files, same clock,
// same median of runs.
//
//   nk_peer_normalkit [--runs N] [--full-max-triangles N] mesh.raw...
//
// For each mesh, on 1 and 2 threads (tbb::global_control): face normals; vertex normals under
// every Weighting, both from the mesh alone (vertex_normals(view, ...), which validates the
// indices and builds what it needs on each call) and over a Topology built once (the
// per-frame path: vertex_normals(topology, positions, ...)); the Topology build itself; and
// corner normals at a 30° crease (area weighting) when the core has them. The area weighting at 1 thread is the
// reference all other rows are compared with: it is what most peers compute. Meshes larger
// than --full-max-triangles (default 6 M) get area, angle and uniform only and no corner normals,
// to keep the run short.
//
// Outputs are allocated once, before timing: normalkit writes into caller-provided spans, and
// that is how a caller who cares about speed uses it.
#include <tbb/global_control.h>

#include <cstdio>

#include "harness.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"

#if defined(NK_BENCH_HAVE_CORNERS) && __has_include("normalkit/corners.hpp")
#include "normalkit/corners.hpp"
#define NK_BENCH_CORNERS 1
#endif

namespace {

constexpr nk::Weighting all_weightings[] = {
    nk::Weighting::Area,
    nk::Weighting::Angle,
    nk::Weighting::Uniform,
    nk::Weighting::Max,
    nk::Weighting::InverseEdgeLength,
    nk::Weighting::InverseSqrtEdgeLength,
    nk::Weighting::AreaAngle,
};

double checksum(const std::vector<nk::Vec3>& normals) { return bench::checksum(&normals[0].x, 3 * normals.size()); }

}  // namespace

int main(int argc, char** argv) try {
  const bench::Arguments arguments = bench::parse_arguments(argc, argv);
  std::size_t full_max_triangles = 6'000'000;
  for (std::size_t i = 0; i + 1 < arguments.rest.size(); ++i) {
    if (arguments.rest[i] == "--full-max-triangles") full_max_triangles = std::stoull(arguments.rest[i + 1]);
  }
  for (const std::string& path : arguments.meshes) {
    const bench::RawMesh raw = bench::read_raw(path);
    std::vector<nk::Vec3> positions(raw.vertex_count());
    for (std::size_t v = 0; v < positions.size(); ++v) {
      positions[v] = {raw.positions[3 * v], raw.positions[3 * v + 1], raw.positions[3 * v + 2]};
    }
    const nk::MeshView mesh{positions, raw.indices, {}};
    std::vector<nk::Vec3> face_out(mesh.face_count()), vertex_out(mesh.vertex_count());
    const bool full = raw.triangle_count() <= full_max_triangles;

    for (int threads : {1, 2}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
      const std::string library = "normalkit";

      bench::print_result(raw, library, "face_normals", "-", threads, NAN,
                          bench::measure(arguments.runs, [&] { nk::face_normals(mesh, face_out); }));

      for (nk::Weighting weighting : all_weightings) {
        if (!full && weighting != nk::Weighting::Area && weighting != nk::Weighting::Angle &&
            weighting != nk::Weighting::Uniform) {
          continue;
        }
        const nk::NormalOptions options{.weighting = weighting};
        const bench::Timing timing =
            bench::measure(arguments.runs, [&] { nk::vertex_normals(mesh, vertex_out, options); });
        bench::print_result(raw, library, "vertex_normals", nk::to_string(weighting), threads, NAN, timing);
        std::fprintf(stderr, "normalkit: %s %s checksum %.6g\n", raw.name.c_str(), nk::to_string(weighting),
                     checksum(vertex_out));
      }

      double build_ms = NAN;
      const bench::Timing build = bench::measure(arguments.runs, [&] { (void)nk::Topology::build(mesh); });
      bench::print_result(raw, library, "Topology::build", "-", threads, NAN, build);
      build_ms = build.median_ms;
      const nk::Topology topology = nk::Topology::build(mesh);
      for (nk::Weighting weighting : all_weightings) {
        if (!full && weighting != nk::Weighting::Area && weighting != nk::Weighting::Angle) continue;
        const nk::NormalOptions options{.weighting = weighting};
        const bench::Timing timing =
            bench::measure(arguments.runs, [&] { nk::vertex_normals(topology, positions, vertex_out, options); });
        bench::print_result(raw, library, "vertex_normals, reused Topology", nk::to_string(weighting), threads,
                            build_ms, timing);
      }

#ifdef NK_BENCH_CORNERS
      // Corner normals at a 30° crease, the common "auto smooth" setting. On a smooth sphere no
      // edge is sharp, so this measures the test that finds the vertices which are one fan
      // (src/core/one_fan_vertices.hpp) and the per-corner output (three normals per triangle
      // instead of one per vertex: 6x the bytes written). The reused Topology keeps what that test
      // learns from the indices, so only its first call pays for it. Area weighting only, and
      // only on the meshes that get the full sweep: the weighting's cost is in the rows above,
      // and each call here costs several vertex-normal calls.
      if (full) {
        std::vector<nk::Vec3> corner_out(mesh.indices.size());
        nk::CornerOptions options;
        options.weighting = nk::Weighting::Area;
        options.sharp.crease_angle_degrees = 30.0f;
        bench::print_result(raw, library, "corner_normals, crease 30°", "area", threads, NAN,
                            bench::measure(arguments.runs, [&] { nk::corner_normals(mesh, corner_out, options); }));
        bench::print_result(
            raw, library, "corner_normals, crease 30°, reused Topology", "area", threads, build_ms,
            bench::measure(arguments.runs, [&] { nk::corner_normals(topology, positions, corner_out, options); }));
      }
#endif
    }
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "normalkit: %s\n", e.what());
  return 2;
}

// File to file with Open3D: read a mesh, compute vertex normals, write a mesh.
//
//   nk_peer_open3d_file IN OUT        (IN and OUT: .ply, .obj, .glb, .gltf, ... by extension)
//
// The counterpart of `normalkit normals IN -o OUT`, written as an Open3D user would
// (io::ReadTriangleMesh, ComputeVertexNormals, io::WriteTriangleMesh, binary output where the
// format has a choice). Open3D picks reader and writer by extension; which ones 0.16 uses is
// written down in bench/peers/benchmarks-intro.md.
// bench-peers.sh times the whole process with /usr/bin/time -v for wall time and peak memory;
// the phases are printed here as a "phase" line so the table can say where the time goes:
//   phase  Open3D 0.16  read_ms  normals_ms  write_ms  vertices  triangles
// The counts are those Open3D read, so the report can show when a reader renumbered or
// duplicated vertices (then it computed the normals of a different mesh).
//
// Open3D's readers and writers report most failures as a warning and `false`, some only as a
// warning (an empty mesh, a file not written), so the result is checked here and any failure
// ends the process with status 2 and one line on stderr: bench-peers.sh turns it into a
// "Not run" entry with that line as the reason.
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/TriangleMeshIO.h>

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "harness.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s IN OUT\n", argv[0]);
    return 1;
  }
  const std::filesystem::path output = argv[2];
  std::error_code ignored;
  std::filesystem::remove(output, ignored);  // so that a writer that silently does nothing is noticed

  open3d::geometry::TriangleMesh mesh;
  auto start = bench::Clock::now();
  const bool read = open3d::io::ReadTriangleMesh(argv[1], mesh);
  if (!read || mesh.triangles_.empty()) {
    std::fprintf(stderr, "Open3D 0.16 io::ReadTriangleMesh cannot read %s (%s)\n", argv[1],
                 read ? "it returned true, but with no triangles" : "it returned false");
    return 2;
  }
  const double read_ms = bench::elapsed_ms(start);
  // The inputs have no normals; if a reader invented some, ComputeVertexNormals would still
  // overwrite them (normalized=true recomputes triangle normals first), so nothing is reused.
  start = bench::Clock::now();
  mesh.ComputeVertexNormals(/*normalized=*/true);
  const double normals_ms = bench::elapsed_ms(start);
  start = bench::Clock::now();
  if (!open3d::io::WriteTriangleMesh(argv[2], mesh, /*write_ascii=*/false, /*compressed=*/false)) {
    std::fprintf(stderr, "Open3D 0.16 io::WriteTriangleMesh cannot write %s (returned false)\n", argv[2]);
    return 2;
  }
  const double write_ms = bench::elapsed_ms(start);
  std::error_code missing;
  const auto written = std::filesystem::file_size(output, missing);
  if (missing || written == 0) {
    std::fprintf(stderr, "Open3D 0.16 io::WriteTriangleMesh reported success but wrote nothing to %s\n", argv[2]);
    return 2;
  }
  std::printf("phase\tOpen3D 0.16\t%.1f\t%.1f\t%.1f\t%zu\t%zu\n", read_ms, normals_ms, write_ms, mesh.vertices_.size(),
              mesh.triangles_.size());
  return 0;
}

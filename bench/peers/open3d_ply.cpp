// File to file with Open3D: read a PLY, compute vertex normals, write a PLY.
//
//   nk_peer_open3d_ply IN.ply OUT.ply
//
// The counterpart of `normalkit normals IN.ply -o OUT.ply`, written as an Open3D user would
// (io::ReadTriangleMesh, ComputeVertexNormals, io::WriteTriangleMesh, binary output).
// bench-peers.sh times the whole process with /usr/bin/time -v for wall time and peak memory;
// the phases are printed here as "phase" lines so the table can say where the time goes.
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/TriangleMeshIO.h>

#include <cstdio>

#include "harness.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s IN.ply OUT.ply\n", argv[0]);
    return 1;
  }
  open3d::geometry::TriangleMesh mesh;
  auto start = bench::Clock::now();
  if (!open3d::io::ReadTriangleMesh(argv[1], mesh)) {
    std::fprintf(stderr, "open3d: cannot read %s\n", argv[1]);
    return 2;
  }
  const double read_ms = bench::elapsed_ms(start);
  start = bench::Clock::now();
  mesh.ComputeVertexNormals(true);
  const double normals_ms = bench::elapsed_ms(start);
  start = bench::Clock::now();
  if (!open3d::io::WriteTriangleMesh(argv[2], mesh, /*write_ascii=*/false, /*compressed=*/false)) {
    std::fprintf(stderr, "open3d: cannot write %s\n", argv[2]);
    return 2;
  }
  const double write_ms = bench::elapsed_ms(start);
  std::printf("phase\tOpen3D 0.16\t%.1f\t%.1f\t%.1f\n", read_ms, normals_ms, write_ms);
  return 0;
}

// Open3D 0.16: vertex normals with the legacy and with the tensor TriangleMesh.
//
//   nk_peer_open3d [--runs N] mesh.raw...
//
// What they compute (PEERS.md, and Open3D's TriangleMesh.cpp): both sum unnormalised
// triangle cross products, i.e. area weighting.
// - legacy geometry::TriangleMesh::ComputeVertexNormals: double precision, one thread; it also
//   stores unit triangle normals. It adds into the vertex normals already present, so a second
//   call on a mesh that has normals returns wrong ones: the untimed preparation of each run
//   clears them (vector::clear keeps the capacity, so no page faults are timed either).
// - t::geometry::TriangleMesh::ComputeVertexNormals: float tensors, Int64 triangle indices
//   (what Open3D's tensor API wants); triangle normals in parallel, vertex accumulation on one
//   thread. If triangle normals are already present it reuses them — unit ones after a first
//   normalised call, which would silently turn the weighting uniform — so each run starts
//   without them.
// Converting our arrays into each structure (float -> double for legacy, uint32 -> int64 for
// tensor) is reported as build time.
#include <open3d/core/Tensor.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/t/geometry/TriangleMesh.h>
#include <open3d/utility/Parallel.h>

#include <cstdio>

#include "harness.hpp"

int main(int argc, char** argv) try {
  namespace o3d = open3d;
  const bench::Arguments arguments = bench::parse_arguments(argc, argv);
  const int threads = o3d::utility::EstimateMaxThreads();
  for (const std::string& path : arguments.meshes) {
    const bench::RawMesh raw = bench::read_raw(path);
    const std::size_t nv = raw.vertex_count(), nt = raw.triangle_count();

    {
      o3d::geometry::TriangleMesh mesh;
      const auto build_start = bench::Clock::now();
      mesh.vertices_.resize(nv);
      for (std::size_t v = 0; v < nv; ++v) {
        mesh.vertices_[v] = Eigen::Vector3d(raw.positions[3 * v], raw.positions[3 * v + 1], raw.positions[3 * v + 2]);
      }
      mesh.triangles_.resize(nt);
      for (std::size_t f = 0; f < nt; ++f) {
        mesh.triangles_[f] =
            Eigen::Vector3i(int(raw.indices[3 * f]), int(raw.indices[3 * f + 1]), int(raw.indices[3 * f + 2]));
      }
      const double build_ms = bench::elapsed_ms(build_start);
      const bench::Timing timing = bench::measure(
          arguments.runs,
          [&] {
            mesh.vertex_normals_.clear();
            mesh.triangle_normals_.clear();
          },
          [&] { mesh.ComputeVertexNormals(true); });
      bench::print_result(raw, "Open3D 0.16", "legacy ComputeVertexNormals", "area", 1, build_ms, timing,
                          "double precision; normals reset before each run");
      double sum = 0;
      for (const Eigen::Vector3d& n : mesh.vertex_normals_) sum += n.cwiseAbs().sum();
      std::fprintf(stderr, "open3d legacy: %s checksum %.6g\n", raw.name.c_str(), sum);
    }

    {
      const auto build_start = bench::Clock::now();
      o3d::core::Tensor positions({std::int64_t(nv), 3}, o3d::core::Float32);
      std::memcpy(positions.GetDataPtr(), raw.positions.data(), 4 * raw.positions.size());
      o3d::core::Tensor triangles({std::int64_t(nt), 3}, o3d::core::Int64);
      std::int64_t* t = triangles.GetDataPtr<std::int64_t>();
      for (std::size_t i = 0; i < raw.indices.size(); ++i) t[i] = raw.indices[i];
      o3d::t::geometry::TriangleMesh mesh(positions, triangles);
      const double build_ms = bench::elapsed_ms(build_start);
      const bench::Timing timing = bench::measure(
          arguments.runs,
          [&] {
            if (mesh.HasVertexNormals()) mesh.RemoveVertexAttr("normals");
            if (mesh.HasTriangleNormals()) mesh.RemoveTriangleAttr("normals");
          },
          [&] { mesh.ComputeVertexNormals(true); });
      bench::print_result(raw, "Open3D 0.16", "tensor ComputeVertexNormals", "area", threads, build_ms, timing,
                          "int64 triangles; triangle normals in parallel");
      const o3d::core::Tensor normals = mesh.GetVertexNormals().Contiguous();
      std::fprintf(stderr, "open3d tensor: %s checksum %.6g\n", raw.name.c_str(),
                   bench::checksum(normals.GetDataPtr<float>(), 3 * nv));
    }
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "open3d: %s\n", e.what());
  return 2;
}

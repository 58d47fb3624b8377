// OpenMesh 9: update_face_normals() + update_vertex_normals() on a TriMesh.
//
//   nk_peer_openmesh [--runs N] mesh.raw...
//
// What it computes (PEERS.md, and OpenMesh's PolyMeshT::calc_vertex_normal_fast): the plain
// average of the unit normals of the faces around each vertex, i.e. uniform weighting, single
// threaded, through the halfedge structure. Building that structure (add_vertex, add_face) is
// reported apart, as build time; it is what an OpenMesh user pays once per mesh.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <cstdio>

#include "harness.hpp"

namespace {

using TriMesh = OpenMesh::TriMesh_ArrayKernelT<>;  // float points and normals, as the default traits

}  // namespace

int main(int argc, char** argv) try {
  const bench::Arguments arguments = bench::parse_arguments(argc, argv);
  for (const std::string& path : arguments.meshes) {
    const bench::RawMesh raw = bench::read_raw(path);

    TriMesh mesh;
    const auto build_start = bench::Clock::now();
    mesh.reserve(raw.vertex_count(), 3 * raw.triangle_count() / 2, raw.triangle_count());
    std::vector<TriMesh::VertexHandle> vertices;
    vertices.reserve(raw.vertex_count());
    for (std::size_t v = 0; v < raw.vertex_count(); ++v) {
      const float* p = &raw.positions[3 * v];
      vertices.push_back(mesh.add_vertex(TriMesh::Point(p[0], p[1], p[2])));
    }
    for (std::size_t f = 0; f < raw.triangle_count(); ++f) {
      const std::uint32_t* c = &raw.indices[3 * f];
      mesh.add_face(vertices[c[0]], vertices[c[1]], vertices[c[2]]);
    }
    mesh.request_face_normals();
    mesh.request_vertex_normals();
    const double build_ms = bench::elapsed_ms(build_start);
    if (mesh.n_faces() != raw.triangle_count()) {
      std::fprintf(stderr, "openmesh: %s: %zu of %zu faces rejected as non-manifold\n", raw.name.c_str(),
                   raw.triangle_count() - mesh.n_faces(), raw.triangle_count());
    }

    const bench::Timing timing = bench::measure(arguments.runs, [&] {
      mesh.update_face_normals();
      mesh.update_vertex_normals();
    });
    bench::print_result(raw, "OpenMesh 9", "update_face_normals + update_vertex_normals", "uniform", 1, build_ms,
                        timing);
    std::fprintf(stderr, "openmesh: %s checksum %.6g\n", raw.name.c_str(),
                 bench::checksum(mesh.vertex_normals()->data(), 3 * mesh.n_vertices()));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "openmesh: %s\n", e.what());
  return 2;
}

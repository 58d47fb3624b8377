// CGAL 5.5: Polygon_mesh_processing::compute_vertex_normals on a Surface_mesh.
//
//   nk_peer_cgal [--runs N] mesh.raw...
//
// What it computes (PEERS.md, and CGAL's compute_normal.h): per vertex, the "most visible"
// normal of Aubry et al. — the direction maximising the smallest angle to the incident face
// normals — found by an iterative search over the faces, falling back to sine-weighted
// averaging when the search fails; serial. The kernel is the one CGAL's own examples use,
// Exact_predicates_inexact_constructions_kernel (double coordinates). Building the
// Surface_mesh (add_vertex, add_face with its manifold checks) is reported as build time.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Surface_mesh.h>

#include <cstdio>

#include "harness.hpp"

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using Vertex = SurfaceMesh::Vertex_index;

}  // namespace

int main(int argc, char** argv) try {
  const bench::Arguments arguments = bench::parse_arguments(argc, argv);
  for (const std::string& path : arguments.meshes) {
    const bench::RawMesh raw = bench::read_raw(path);

    SurfaceMesh mesh;
    const auto build_start = bench::Clock::now();
    mesh.reserve(SurfaceMesh::size_type(raw.vertex_count()), SurfaceMesh::size_type(3 * raw.triangle_count() / 2),
                 SurfaceMesh::size_type(raw.triangle_count()));
    std::vector<Vertex> vertices;
    vertices.reserve(raw.vertex_count());
    for (std::size_t v = 0; v < raw.vertex_count(); ++v) {
      const float* p = &raw.positions[3 * v];
      vertices.push_back(mesh.add_vertex(Kernel::Point_3(p[0], p[1], p[2])));
    }
    std::size_t rejected = 0;
    for (std::size_t f = 0; f < raw.triangle_count(); ++f) {
      const std::uint32_t* c = &raw.indices[3 * f];
      if (mesh.add_face(vertices[c[0]], vertices[c[1]], vertices[c[2]]) == SurfaceMesh::null_face()) ++rejected;
    }
    auto normals = mesh.add_property_map<Vertex, Kernel::Vector_3>("v:normal", CGAL::NULL_VECTOR).first;
    const double build_ms = bench::elapsed_ms(build_start);
    if (rejected) std::fprintf(stderr, "cgal: %s: %zu faces rejected as non-manifold\n", raw.name.c_str(), rejected);

    const bench::Timing timing =
        bench::measure(arguments.runs, [&] { CGAL::Polygon_mesh_processing::compute_vertex_normals(mesh, normals); });
    bench::print_result(raw, "CGAL 5.5", "PMP::compute_vertex_normals", "most visible (Aubry)", 1, build_ms, timing);
    double sum = 0;
    for (Vertex v : mesh.vertices())
      sum += std::fabs(normals[v].x()) + std::fabs(normals[v].y()) + std::fabs(normals[v].z());
    std::fprintf(stderr, "cgal: %s checksum %.6g\n", raw.name.c_str(), sum);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "cgal: %s\n", e.what());
  return 2;
}

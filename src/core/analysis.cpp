// analyze(): counts of edges by how many faces use them, components, degenerate faces.
//
// Directed half-edges a->b are packed as (a << 32 | b) and sorted; an undirected edge {a, b}
// is then the run of a->b plus the run of b->a, found by binary search. One face pair per
// edge, traversed in opposite directions, is the consistent manifold case.
#include "normalkit/analysis.hpp"

#include <algorithm>
#include <numeric>

#include <tbb/parallel_sort.h>

#include "mesh_scan.hpp"
#include "normalkit/normals.hpp"

namespace nk {
namespace {

std::size_t count_components(const MeshView& mesh) {
  std::vector<std::uint32_t> parent(mesh.vertex_count());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];  // path halving
    return v;
  };
  std::vector<std::uint8_t> used(mesh.vertex_count(), 0);
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const std::uint32_t first = find(mesh.indices[mesh.face_begin(f)]);
    for (std::size_t c = mesh.face_begin(f); c < mesh.face_end(f); ++c) {
      used[mesh.indices[c]] = 1;
      const std::uint32_t root = find(mesh.indices[c]);
      if (root != first) parent[root] = first;
    }
  }
  std::size_t components = 0;
  for (std::uint32_t v = 0; v < parent.size(); ++v) components += used[v] && find(v) == v;
  return components;
}

}  // namespace

MeshReport analyze(const MeshView& mesh) {
  MeshReport report;
  {  // face_normals validates the mesh and counts zero-area faces
    std::vector<Vec3> normals(mesh.face_count());
    report.degenerate_faces = face_normals(mesh, normals).degenerate_faces;
  }
  if (!mesh.positions.empty()) {
    report.bounds_min = report.bounds_max = mesh.positions[0];
    for (const Vec3& p : mesh.positions) {
      report.bounds_min = {std::min(report.bounds_min.x, p.x), std::min(report.bounds_min.y, p.y),
                           std::min(report.bounds_min.z, p.z)};
      report.bounds_max = {std::max(report.bounds_max.x, p.x), std::max(report.bounds_max.y, p.y),
                           std::max(report.bounds_max.z, p.z)};
    }
  }
  std::vector<std::uint8_t> used(mesh.vertex_count(), 0);
  std::vector<std::uint64_t> half_edges;
  half_edges.reserve(mesh.indices.size());
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
    report.triangles += size == 3;
    for (std::size_t k = 0; k < size; ++k) {
      const std::uint32_t a = mesh.indices[begin + k], b = mesh.indices[begin + (k + 1) % size];
      used[a] = 1;
      if (a != b) half_edges.push_back(std::uint64_t(a) << 32 | b);
    }
  }
  report.unused_vertices = std::size_t(std::count(used.begin(), used.end(), std::uint8_t(0)));
  tbb::parallel_sort(half_edges.begin(), half_edges.end());
  auto count_of = [&](std::uint64_t key) {
    auto [lo, hi] = std::equal_range(half_edges.begin(), half_edges.end(), key);
    return std::size_t(hi - lo);
  };
  for (std::size_t i = 0; i < half_edges.size();) {
    const std::uint64_t key = half_edges[i];
    std::size_t run = 1;
    while (i + run < half_edges.size() && half_edges[i + run] == key) ++run;
    i += run;
    const auto a = std::uint32_t(key >> 32), b = std::uint32_t(key);
    const std::uint64_t reverse = std::uint64_t(b) << 32 | a;
    const std::size_t reverse_run = count_of(reverse);
    if (a > b && reverse_run > 0) continue;  // counted with its reverse run
    const std::size_t uses = run + reverse_run;
    ++report.edges;
    if (uses == 1)
      ++report.boundary_edges;
    else if (uses > 2)
      ++report.non_manifold_edges;
    else if (run == 2 || reverse_run == 2)
      ++report.inconsistent_edges;
  }
  report.components = count_components(mesh);
  return report;
}

}  // namespace nk

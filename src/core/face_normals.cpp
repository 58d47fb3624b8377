// Face normals: the normalised cross product of two edge vectors for a triangle, Newell's
// vector for a polygon (exact for planar polygons, concave ones included, and the standard
// best-fit direction for non-planar ones).

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "corner_terms.hpp"
#include "mesh_scan.hpp"
#include "vertex_sums.hpp"

namespace nk {
using detail::operator-;
using detail::operator*;

Diagnostics face_normals(const MeshView& mesh, std::span<Vec3> out, const NormalOptions& options) {
  const float scale = detail::check_positions(mesh.positions);
  detail::check_faces(mesh);
  detail::check_indices(mesh);
  detail::check_output_size(out.size(), mesh.face_count(), "faces");
  Diagnostics diagnostics;
  diagnostics.degenerate_faces = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.face_count(), detail::faces_per_block), std::size_t(0),
      [&](const tbb::blocked_range<std::size_t>& range, std::size_t degenerate) {
        for (std::size_t f = range.begin(); f < range.end(); ++f) {
          const std::uint32_t* corner = mesh.indices.data() + mesh.face_begin(f);
          auto position = [&](std::size_t k) { return mesh.positions[corner[k]]; };
          const Vec3 vector = mesh.face_size(f) == 3 ? detail::cross((position(1) - position(0)) * scale,
                                                                     (position(2) - position(0)) * scale)
                                                     : detail::newell_vector(mesh.face_size(f), position, scale);
          const float length = detail::length(vector);
          if (length > 0) {
            out[f] = vector * (1.0f / length);
          } else {
            out[f] = Vec3{};
            ++degenerate;
          }
        }
        return degenerate;
      },
      [](std::size_t a, std::size_t b) { return a + b; });
  detail::enforce_strict(options, diagnostics);
  return diagnostics;
}

std::vector<Vec3> face_normals(const MeshView& mesh, const NormalOptions& options) {
  std::vector<Vec3> out(mesh.face_count());
  face_normals(mesh, out, options);
  return out;
}

}  // namespace nk

// Face normals: the normalised cross product of two edge vectors for a triangle, Newell's
// vector for a polygon (exact for planar polygons, concave ones included, and the standard
// best-fit direction for non-planar ones).

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "corner_terms.hpp"
#include "mesh_scan.hpp"
#include "vertex_sums.hpp"

namespace nk {
using detail::operator-;
using detail::operator*;

namespace {

// Unit normals of triangles [begin, end) into out; returns how many are degenerate (zero
// vector). 64 faces at a time: the cross products into a small structure of arrays, then
// normalised in one loop the compiler vectorises, square root and division 16 lanes at a time
// instead of one face at a time (measured: docs/normals.md, Face normals). The expressions are
// the polygon path's, so the bits are the same.
std::size_t triangle_normals(const Vec3* positions, const std::uint32_t* indices, std::size_t begin, std::size_t end,
                             float scale, Vec3* out) {
  constexpr std::size_t batch = 64;
  alignas(64) float nx[batch], ny[batch], nz[batch];
  std::size_t degenerate = 0;
  for (std::size_t f0 = begin; f0 < end; f0 += batch) {
    const std::size_t count = std::min(batch, end - f0);
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint32_t* v = indices + 3 * (f0 + i);
      const Vec3 p0 = positions[v[0]];
      const Vec3 n = detail::cross((positions[v[1]] - p0) * scale, (positions[v[2]] - p0) * scale);
      nx[i] = n.x, ny[i] = n.y, nz[i] = n.z;
    }
    float* __restrict o = &out[f0].x;
    std::uint32_t zero = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const float length = std::sqrt(nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i]);
      const bool usable = length > 0;
      const float inverse = 1.0f / length;
      o[3 * i] = usable ? nx[i] * inverse : 0.0f;
      o[3 * i + 1] = usable ? ny[i] * inverse : 0.0f;
      o[3 * i + 2] = usable ? nz[i] * inverse : 0.0f;
      zero += !usable;
    }
    degenerate += zero;
  }
  return degenerate;
}

// The same for any face: Newell's vector for a polygon.
std::size_t polygon_normals(const MeshView& mesh, std::size_t begin, std::size_t end, float scale, Vec3* out) {
  std::size_t degenerate = 0;
  for (std::size_t f = begin; f < end; ++f) {
    const std::uint32_t* corner = mesh.indices.data() + mesh.face_begin(f);
    auto position = [&](std::size_t k) { return mesh.positions[corner[k]]; };
    const Vec3 vector = mesh.face_size(f) == 3
                            ? detail::cross((position(1) - position(0)) * scale, (position(2) - position(0)) * scale)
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
}

}  // namespace

Diagnostics face_normals(const MeshView& mesh, std::span<Vec3> out, const NormalOptions& options) {
  const float scale = detail::check_positions(mesh.positions);
  detail::check_faces(mesh);
  detail::check_indices(mesh);
  detail::check_output_size(out.size(), mesh.face_count(), "faces");
  Diagnostics diagnostics;
  diagnostics.degenerate_faces = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.face_count(), detail::faces_per_block), std::size_t(0),
      [&](const tbb::blocked_range<std::size_t>& range, std::size_t degenerate) {
        return degenerate + (mesh.triangles_only()
                                 ? triangle_normals(mesh.positions.data(), mesh.indices.data(), range.begin(),
                                                    range.end(), scale, out.data())
                                 : polygon_normals(mesh, range.begin(), range.end(), scale, out.data()));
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

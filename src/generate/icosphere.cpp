// Icosphere by repeated 1-to-4 subdivision of the icosahedron, projected onto the unit sphere.
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>

#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"

namespace nk {
namespace {

Vec3 unit(double x, double y, double z) {
  const double length = std::sqrt(x * x + y * y + z * z);
  return {float(x / length), float(y / length), float(z / length)};
}

// Renumbers vertices in order of first use by the faces.
void order_by_first_use(Mesh& mesh) {
  constexpr std::uint32_t unset = ~0u;
  std::vector<std::uint32_t> new_index(mesh.positions.size(), unset);
  std::vector<Vec3> positions;
  positions.reserve(mesh.positions.size());
  for (std::uint32_t& index : mesh.indices) {
    if (new_index[index] == unset) {
      new_index[index] = std::uint32_t(positions.size());
      positions.push_back(mesh.positions[index]);
    }
    index = new_index[index];
  }
  mesh.positions = std::move(positions);
}

}  // namespace

Mesh icosphere(int subdivisions) {
  if (subdivisions < 0 || subdivisions > 11) throw Error("icosphere: subdivisions must be in 0..11");
  // Exact positions are kept in double during subdivision so that every level is as accurate
  // as float storage allows.
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> points = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                               {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                               {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : points) {
    const double length = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (double& c : p) c /= length;
  }
  std::vector<std::uint32_t> faces = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                                      4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                                      6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int level = 0; level < subdivisions; ++level) {
    std::unordered_map<std::uint64_t, std::uint32_t> midpoints;
    midpoints.reserve(faces.size());
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, inserted] = midpoints.try_emplace(key, std::uint32_t(points.size()));
      if (inserted) {
        std::array<double, 3> m{};
        for (int i = 0; i < 3; ++i) m[i] = points[a][i] + points[b][i];
        const double length = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        for (double& c : m) c /= length;
        points.push_back(m);
      }
      return it->second;
    };
    std::vector<std::uint32_t> next;
    next.reserve(faces.size() * 4);
    for (std::size_t f = 0; f < faces.size(); f += 3) {
      const std::uint32_t a = faces[f], b = faces[f + 1], c = faces[f + 2];
      const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    faces = std::move(next);
  }
  Mesh mesh;
  mesh.positions.reserve(points.size());
  for (const auto& p : points) mesh.positions.push_back(unit(p[0], p[1], p[2]));
  mesh.indices = std::move(faces);
  order_by_first_use(mesh);
  return mesh;
}

Mesh shuffle_vertices(const Mesh& mesh, std::uint64_t seed) {
  std::vector<std::uint32_t> order(mesh.positions.size());
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 random(seed);
  std::shuffle(order.begin(), order.end(), random);  // order[new] = old
  Mesh shuffled = mesh;
  std::vector<std::uint32_t> new_of_old(order.size());
  for (std::uint32_t n = 0; n < order.size(); ++n) {
    new_of_old[order[n]] = n;
    shuffled.positions[n] = mesh.positions[order[n]];
  }
  for (std::uint32_t& index : shuffled.indices) index = new_of_old[index];
  return shuffled;
}

}  // namespace nk

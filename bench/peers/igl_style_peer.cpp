// libigl-style crease normals: igl::per_corner_normals(V, F, corner_threshold, CN) as libigl
// documents it, written here because libigl is not packaged in Debian 12 (nor on npm).
//
//   nk_peer_igl_style [--runs N] [--max-triangles N] mesh.raw...
//
// libigl's documentation: "Compute per corner normals for a triangle mesh by computing the
// area-weighted average of normals at incident faces whose normals deviate less than the
// provided threshold." So, in libigl's own structures -- V and F as Eigen matrices (column
// major, double and int, as igl's MatrixXd / MatrixXi calls take them), the face normals FN
// (igl::per_face_normals) and the vertex-to-face lists VF as a vector of vectors
// (igl::vertex_triangle_adjacency) -- every corner (f, j) sums area(g) * FN(g) over the faces g
// at its vertex with FN(f) . FN(g) >= cos(threshold), and normalises. Each corner compares the
// other faces with its own face only: not the transitive fans of normalkit's corner_normals,
// so on a mesh with sharp edges the two differ (docs/sharp-features.md), while on a smooth
// sphere at 30° every face passes and both give the area-weighted vertex normal. One thread:
// recent libigl runs the corner loop with igl::parallel_for, which on two cores could at best
// halve that loop; the face normals and the lists stay serial there too.
//
// Timed: the whole call (face normals, lists, corners), as one per_corner_normals(V, F, ...)
// call does it. Build: copying the raw mesh into V and F.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "harness.hpp"

namespace {

void per_corner_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, double threshold_degrees,
                        Eigen::MatrixXd& CN) {
  const Eigen::Index faces = F.rows();
  Eigen::MatrixXd FN(faces, 3);
  Eigen::VectorXd area(faces);
  for (Eigen::Index f = 0; f < faces; ++f) {
    const Eigen::RowVector3d p0 = V.row(F(f, 0));
    const Eigen::RowVector3d e1 = V.row(F(f, 1)) - p0, e2 = V.row(F(f, 2)) - p0;
    const Eigen::RowVector3d n = e1.cross(e2);
    area(f) = n.norm();
    FN.row(f) = area(f) > 0 ? Eigen::RowVector3d(n / area(f)) : Eigen::RowVector3d::Zero();
  }
  std::vector<std::vector<int>> VF(std::size_t(V.rows()));
  for (Eigen::Index f = 0; f < faces; ++f)
    for (int j = 0; j < 3; ++j) VF[std::size_t(F(f, j))].push_back(int(f));
  const double cos_threshold = std::cos(threshold_degrees * std::numbers::pi / 180);
  CN.setZero(3 * faces, 3);
  for (Eigen::Index f = 0; f < faces; ++f) {
    const Eigen::RowVector3d own = FN.row(f);
    for (int j = 0; j < 3; ++j) {
      Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
      for (const int g : VF[std::size_t(F(f, j))]) {
        const Eigen::RowVector3d other = FN.row(g);
        if (own.dot(other) >= cos_threshold) sum += area(g) * other;
      }
      const double length = sum.norm();
      CN.row(3 * f + j) = length > 0 ? Eigen::RowVector3d(sum / length) : Eigen::RowVector3d::Zero();
    }
  }
}

}  // namespace

int main(int argc, char** argv) try {
  const bench::Arguments arguments = bench::parse_arguments(argc, argv);
  std::size_t max_triangles = 6'000'000;
  for (std::size_t i = 0; i + 1 < arguments.rest.size(); ++i)
    if (arguments.rest[i] == "--max-triangles") max_triangles = std::stoull(arguments.rest[i + 1]);
  const std::string library = "libigl-style (reimplemented)", method = "per_corner_normals 30°";
  const std::string weighting = "area, crease 30° against the own face";
  for (const std::string& path : arguments.meshes) {
    const bench::RawMesh raw = bench::read_raw(path);
    if (raw.triangle_count() > max_triangles) {
      bench::print_capped(raw, library, method, weighting,
                          "single-threaded vector-of-vectors adjacency; run up to " +
                              std::to_string(max_triangles / 1000) + " k triangles");
      continue;
    }
    const auto build_start = bench::Clock::now();
    Eigen::MatrixXd V(Eigen::Index(raw.vertex_count()), 3);
    Eigen::MatrixXi F(Eigen::Index(raw.triangle_count()), 3);
    for (Eigen::Index v = 0; v < V.rows(); ++v)
      for (int k = 0; k < 3; ++k) V(v, k) = raw.positions[std::size_t(3 * v + k)];
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) F(f, k) = int(raw.indices[std::size_t(3 * f + k)]);
    const double build_ms = bench::elapsed_ms(build_start);

    Eigen::MatrixXd CN;
    const bench::Timing timing = bench::measure(arguments.runs, [&] { per_corner_normals(V, F, 30.0, CN); });
    bench::print_result(raw, library, method, weighting, 1, build_ms, timing, "double; Eigen, VF lists");
    const Eigen::MatrixXd rows = CN.transpose();  // x y z per corner, as the other programs sum them
    std::fprintf(stderr, "igl-style: %s checksum %.6g\n", raw.name.c_str(), bench::checksum(rows.data(), rows.size()));
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "igl-style: %s\n", e.what());
  return 2;
}

// Face order (include/normalkit/face_order.hpp): renumber_faces moves everything per face and
// per corner with its face; vertex_cache_face_order is a permutation, keeps runs together, and
// makes the faces share vertices (measured as a FIFO cache's misses per triangle).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <deque>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include <tbb/global_control.h>

#include "normalkit/face_order.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/split.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using test::error_of;

std::vector<std::uint32_t> shuffled(std::size_t n, std::uint64_t seed) {
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 random(seed);
  std::shuffle(order.begin(), order.end(), random);
  return order;
}

// Vertices transformed per triangle by a FIFO cache of `size` entries (the GPU model Tipsify
// optimises for), divided by the triangle count: 3 with no reuse, about 0.5 at best on a
// closed triangle mesh. Polygons count as their fans.
double fifo_misses_per_triangle(const MeshView& mesh, std::size_t size = 16) {
  std::deque<std::uint32_t> cache;
  std::size_t misses = 0, triangles = 0;
  auto touch = [&](std::uint32_t v) {
    if (std::find(cache.begin(), cache.end(), v) != cache.end()) return;
    ++misses;
    cache.push_back(v);
    if (cache.size() > size) cache.pop_front();
  };
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const std::uint32_t* c = mesh.indices.data() + mesh.face_begin(f);
    for (std::size_t k = 1; k + 1 < mesh.face_size(f); ++k, ++triangles) touch(c[0]), touch(c[k]), touch(c[k + 1]);
  }
  return double(misses) / double(triangles);
}

bool is_permutation_of_faces(const std::vector<std::uint32_t>& order, std::size_t faces) {
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint32_t> identity(faces);
  std::iota(identity.begin(), identity.end(), 0u);
  return sorted == identity;
}

// Three faces (quad, triangle, pentagon) with every per-face and per-corner field set.
Mesh three_faces() {
  Mesh m;
  m.positions.resize(8);
  m.indices = {0, 1, 2, 3, /**/ 4, 5, 6, /**/ 0, 2, 4, 6, 7};
  m.face_offsets = {0, 4, 7, 12};
  m.normals.resize(12);
  m.normal_indices = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  m.texcoords.resize(12);
  m.texcoord_indices = {11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0};
  m.face_properties.push_back({.name = "quality", .values = {10, 20, 30}});
  m.face_properties.push_back(
      {.name = "tags", .is_list = true, .values = {1, 2, /**/ /**/ 3, 4, 5}, .list_offsets = {0, 2, 2, 5}});
  m.face_smoothing_groups = {1, 0, 2};
  m.face_materials = {0, -1, 1};
  m.face_groups = {2, 1, 0};
  return m;
}

TEST(RenumberFaces, MovesEveryFaceAndCornerFieldWithItsFace) {
  const Mesh r = renumber_faces(three_faces(), std::vector<std::uint32_t>{2, 0, 1});
  EXPECT_EQ(r.indices, (std::vector<std::uint32_t>{0, 2, 4, 6, 7, /**/ 0, 1, 2, 3, /**/ 4, 5, 6}));
  EXPECT_EQ(r.face_offsets, (std::vector<std::uint32_t>{0, 5, 9, 12}));
  EXPECT_EQ(r.normal_indices, (std::vector<std::uint32_t>{7, 8, 9, 10, 11, 0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(r.texcoord_indices, (std::vector<std::uint32_t>{4, 3, 2, 1, 0, 11, 10, 9, 8, 7, 6, 5}));
  EXPECT_EQ(r.face_properties[0].values, (std::vector<double>{30, 10, 20}));
  EXPECT_EQ(r.face_properties[1].values, (std::vector<double>{3, 4, 5, 1, 2}));
  EXPECT_EQ(r.face_properties[1].list_offsets, (std::vector<std::uint32_t>{0, 3, 5, 5}));
  EXPECT_EQ(r.face_smoothing_groups, (std::vector<std::uint32_t>{2, 1, 0}));
  EXPECT_EQ(r.face_materials, (std::vector<std::int32_t>{1, 0, -1}));
  EXPECT_EQ(r.face_groups, (std::vector<std::int32_t>{0, 2, 1}));
  // Vertices and what is per vertex do not move.
  EXPECT_EQ(r.positions, three_faces().positions);
  EXPECT_EQ(r.normals, three_faces().normals);
}

TEST(RenumberFaces, TrianglesWithoutOffsetsStayWithout) {
  const Mesh sphere = icosphere(2);
  const std::vector<std::uint32_t> order = shuffled(sphere.face_count(), 7);
  const Mesh r = renumber_faces(sphere, order);
  EXPECT_TRUE(r.face_offsets.empty());
  ASSERT_EQ(r.indices.size(), sphere.indices.size());
  for (std::size_t n = 0; n < order.size(); ++n)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(r.indices[3 * n + k], sphere.indices[3 * order[n] + k]) << "face " << n;
}

TEST(RenumberFaces, RejectsWhatIsNoPermutationOrDoesNotFit) {
  EXPECT_EQ(error_of([] {
              renumber_faces(three_faces(), std::vector<std::uint32_t>{0, 1});
            }),
            "renumber_faces: the order has 2 entries, but the mesh has 3 faces");
  EXPECT_EQ(error_of([] {
              renumber_faces(three_faces(), std::vector<std::uint32_t>{0, 3, 1});
            }),
            "renumber_faces: entry 1 of the order is 3, out of range");
  EXPECT_EQ(error_of([] {
              renumber_faces(three_faces(), std::vector<std::uint32_t>{1, 0, 1});
            }),
            "renumber_faces: entry 2 of the order is 1, which an earlier entry already names");
  const std::vector<std::uint32_t> order{2, 0, 1};
  Mesh m = three_faces();
  m.texcoord_indices.pop_back();
  EXPECT_EQ(error_of([&] { renumber_faces(m, order); }),
            "renumber_faces: texcoord_indices has 11 entries, but there are 12 corners");
  m = three_faces();
  m.face_materials.push_back(0);
  EXPECT_EQ(error_of([&] { renumber_faces(m, order); }),
            "renumber_faces: face_materials has 4 entries, but the mesh has 3 faces");
  m = three_faces();
  m.face_properties[1].list_offsets = {0, 2, 5};
  EXPECT_EQ(error_of([&] { renumber_faces(m, order); }),
            "renumber_faces: face property 'tags' does not hold one value per face (3 faces)");
  m = three_faces();
  m.indices[5] = 8;
  EXPECT_EQ(error_of([&] { renumber_faces(m, order); }), "index 5 of face 1 is 8, but there are 8 vertices");
}

TEST(VertexCacheFaceOrder, ShuffledSphereComesBackSharingVertices) {
  const Mesh sphere = icosphere(5);  // 20,480 triangles
  const Mesh scattered = renumber_faces(sphere, shuffled(sphere.face_count(), 11));
  const double before = fifo_misses_per_triangle(scattered.view());
  const std::vector<std::uint32_t> order = vertex_cache_face_order(scattered.view());
  ASSERT_TRUE(is_permutation_of_faces(order, sphere.face_count()));
  const Mesh ordered = renumber_faces(scattered, order);
  const double after = fifo_misses_per_triangle(ordered.view());
  EXPECT_GT(before, 2.5);  // shuffled: almost no reuse
  // Tipsify for an 8-entry cache sweeps the mesh (face_order.cpp): about one miss per triangle
  // (0.99 here), a third of the shuffled order's.
  EXPECT_LT(after, 1.05);
  // Each face is the same face, corners in the same order: face normals are bitwise those of
  // the face it came from.
  std::vector<Vec3> old_normals(sphere.face_count()), new_normals(sphere.face_count());
  face_normals(scattered.view(), old_normals);
  face_normals(ordered.view(), new_normals);
  for (std::size_t n = 0; n < order.size(); ++n) ASSERT_EQ(new_normals[n], old_normals[order[n]]) << "face " << n;
}

TEST(VertexCacheFaceOrder, TheGpuOrderSuitsAGpuCacheAndTheCpuOrderDoesNot) {
  // The same shuffled sphere ordered for each target (face_order.hpp, FaceOrderFor). On a
  // 16-entry FIFO the GPU order transforms 0.61 vertices per triangle, the CPU order 0.99. (Even
  // on an 8-entry FIFO the CPU order misses as often, 0.99 against 0.97: what makes it faster
  // for the CPU passes is that it sweeps the mesh, which only their timings show.)
  const Mesh sphere = icosphere(5);
  const Mesh scattered = renumber_faces(sphere, shuffled(sphere.face_count(), 11));
  const std::vector<std::uint32_t> gpu = vertex_cache_face_order(scattered.view(), FaceOrderFor::Gpu);
  const std::vector<std::uint32_t> cpu = vertex_cache_face_order(scattered.view(), FaceOrderFor::CpuPasses);
  ASSERT_TRUE(is_permutation_of_faces(gpu, sphere.face_count()));
  EXPECT_EQ(cpu, vertex_cache_face_order(scattered.view()));  // the default target
  const Mesh for_gpu = renumber_faces(scattered, gpu), for_cpu = renumber_faces(scattered, cpu);
  EXPECT_LT(fifo_misses_per_triangle(for_gpu.view(), 16), 0.65);
  EXPECT_GT(fifo_misses_per_triangle(for_cpu.view(), 16), 0.9);
  // The GPU order keeps runs too: the Mesh overload with one material change at face 5000.
  Mesh runs = scattered;
  runs.face_materials.assign(runs.face_count(), 0);
  std::fill(runs.face_materials.begin() + 5000, runs.face_materials.end(), 1);
  const std::vector<std::uint32_t> in_runs = vertex_cache_face_order(runs, FaceOrderFor::Gpu);
  ASSERT_TRUE(is_permutation_of_faces(in_runs, runs.face_count()));
  for (std::size_t n = 0; n < in_runs.size(); ++n) ASSERT_EQ(n < 5000, in_runs[n] < 5000) << "face " << n;
}

TEST(VertexCacheFaceOrder, VertexNormalsChangeOnlyByRounding) {
  const Mesh scattered = renumber_faces(icosphere(4), shuffled(icosphere(4).face_count(), 5));
  const Mesh ordered = renumber_faces(scattered, vertex_cache_face_order(scattered.view()));
  std::vector<Vec3> a(scattered.vertex_count()), b(scattered.vertex_count());
  vertex_normals(scattered.view(), a, {.weighting = Weighting::Area});
  vertex_normals(ordered.view(), b, {.weighting = Weighting::Area});
  for (std::size_t v = 0; v < a.size(); ++v) ASSERT_LT(test::angle_degrees(a[v], b[v]), 1e-3) << "vertex " << v;
}

TEST(VertexCacheFaceOrder, PolygonsMoveAsWholeFaces) {
  // A 30 x 30 grid of quads, faces shuffled: the order must place every quad once, and cut the
  // misses of its fans.
  Mesh grid;
  const std::uint32_t n = 31;
  for (std::uint32_t y = 0; y < n; ++y)
    for (std::uint32_t x = 0; x < n; ++x) grid.positions.push_back({float(x), float(y), 0});
  grid.face_offsets = {0};
  for (std::uint32_t y = 0; y + 1 < n; ++y)
    for (std::uint32_t x = 0; x + 1 < n; ++x) {
      grid.indices.insert(grid.indices.end(), {y * n + x, y * n + x + 1, (y + 1) * n + x + 1, (y + 1) * n + x});
      grid.face_offsets.push_back(std::uint32_t(grid.indices.size()));
    }
  const Mesh scattered = renumber_faces(grid, shuffled(grid.face_count(), 3));
  const std::vector<std::uint32_t> order = vertex_cache_face_order(scattered.view());
  ASSERT_TRUE(is_permutation_of_faces(order, grid.face_count()));
  const Mesh ordered = renumber_faces(scattered, order);
  EXPECT_LT(fifo_misses_per_triangle(ordered.view()), 0.55 * fifo_misses_per_triangle(scattered.view()));
}

TEST(VertexCacheFaceOrder, RepeatedAndDegenerateTrianglesAreEachPlacedOnce) {
  Mesh m = icosphere(1);
  const std::size_t original = m.face_count();
  m.indices.insert(m.indices.end(), {m.indices[0], m.indices[1], m.indices[2]});  // face 0 again
  m.indices.insert(m.indices.end(), {m.indices[4], m.indices[5], m.indices[3]});  // face 1 rotated
  m.indices.insert(m.indices.end(), {5, 5, 7});                                   // collapsed
  m.indices.insert(m.indices.end(), {2, 2, 2});
  EXPECT_TRUE(is_permutation_of_faces(vertex_cache_face_order(m.view()), original + 4));
}

TEST(VertexCacheFaceOrder, FewerThanThreeFacesKeepTheirOrder) {
  Mesh two;
  two.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  two.indices = {1, 3, 2, 0, 1, 2};
  EXPECT_EQ(vertex_cache_face_order(two.view()), (std::vector<std::uint32_t>{0, 1}));
}

TEST(VertexCacheFaceOrder, FacesStayInTheirRunOfMaterialGroupSmoothingGroupAndPrimitive) {
  // The sphere's own face order is coherent (each face's four children together), so its runs
  // of consecutive faces are patches; their faces are then shuffled within each run.
  Mesh m = icosphere(4);  // 5,120 faces
  const std::size_t faces = m.face_count();
  // Runs: materials change at 1000 and 3000, the group at 2000, the smoothing group at 2500, the
  // glTF primitive at 4000; material 0 comes back after 3000, which is a new run all the same.
  const std::size_t starts[] = {0, 1000, 2000, 2500, 3000, 4000, faces};
  m.face_materials.assign(faces, 0);
  std::fill(m.face_materials.begin() + 1000, m.face_materials.begin() + 3000, 1);
  m.face_groups.assign(faces, 0);
  std::fill(m.face_groups.begin() + 2000, m.face_groups.end(), 1);
  m.face_smoothing_groups.assign(faces, 1);
  std::fill(m.face_smoothing_groups.begin() + 2500, m.face_smoothing_groups.end(), 2);
  m.face_properties.push_back({.name = "gltf_primitive", .values = std::vector<double>(faces, 0)});
  std::fill(m.face_properties[0].values.begin() + 4000, m.face_properties[0].values.end(), 1);
  std::vector<std::uint32_t> within_runs(faces);
  std::iota(within_runs.begin(), within_runs.end(), 0u);
  std::mt19937_64 random(9);
  for (std::size_t r = 0; r + 1 < std::size(starts); ++r)
    std::shuffle(within_runs.begin() + std::ptrdiff_t(starts[r]), within_runs.begin() + std::ptrdiff_t(starts[r + 1]),
                 random);
  m = renumber_faces(std::move(m), within_runs);
  const std::vector<std::uint32_t> order = vertex_cache_face_order(m);
  ASSERT_TRUE(is_permutation_of_faces(order, faces));
  for (std::size_t r = 0; r + 1 < std::size(starts); ++r)
    for (std::size_t n = starts[r]; n < starts[r + 1]; ++n)
      ASSERT_TRUE(order[n] >= starts[r] && order[n] < starts[r + 1]) << "face " << n << " from " << order[n];
  // Within the runs the faces were reordered.
  EXPECT_LT(fifo_misses_per_triangle(renumber_faces(m, order).view()), 0.5 * fifo_misses_per_triangle(m.view()));
  // The MeshView overload sees no runs.
  const std::vector<std::uint32_t> whole = vertex_cache_face_order(m.view());
  EXPECT_FALSE(std::equal(whole.begin(), whole.begin() + 1000, order.begin()));
}

TEST(VertexCacheFaceOrder, ManyRunsGiveTheSameOrderOnAnyThreadCount) {
  // 21 runs (the material changes every 1000 faces), ordered in parallel (face_order.cpp): on
  // one thread and on four the order is the same, and every run keeps its faces. The sphere's
  // own order makes each run a patch; its faces are shuffled within the run.
  const Mesh sphere = icosphere(5);
  std::vector<std::uint32_t> within_runs(sphere.face_count());
  std::iota(within_runs.begin(), within_runs.end(), 0u);
  std::mt19937_64 random(13);
  for (std::size_t start = 0; start < within_runs.size(); start += 1000)
    std::shuffle(within_runs.begin() + std::ptrdiff_t(start),
                 within_runs.begin() + std::ptrdiff_t(std::min(start + 1000, within_runs.size())), random);
  Mesh m = renumber_faces(sphere, within_runs);
  m.face_materials.resize(m.face_count());
  for (std::size_t f = 0; f < m.face_count(); ++f) m.face_materials[f] = std::int32_t(f / 1000 % 2);
  std::vector<std::uint32_t> one, four;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = vertex_cache_face_order(m, FaceOrderFor::Gpu);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 4);
    four = vertex_cache_face_order(m, FaceOrderFor::Gpu);
  }
  EXPECT_EQ(one, four);
  ASSERT_TRUE(is_permutation_of_faces(four, m.face_count()));
  for (std::size_t n = 0; n < four.size(); ++n) ASSERT_EQ(four[n] / 1000, n / 1000) << "face " << n;
  EXPECT_LT(fifo_misses_per_triangle(renumber_faces(m, four).view()), 0.5 * fifo_misses_per_triangle(m.view()));
}

TEST(VertexCacheFaceOrder, RejectsInvalidMeshesAndMisfitFaceData) {
  Mesh m = icosphere(1);
  m.face_groups.assign(3, 0);
  EXPECT_EQ(error_of([&] { vertex_cache_face_order(m); }),
            "vertex_cache_face_order: face_groups has 3 entries, but the mesh has 80 faces");
  m.face_groups.clear();
  m.indices[7] = 1000;
  EXPECT_EQ(error_of([&] { vertex_cache_face_order(m.view()); }),
            "index 7 of face 2 is 1000, but there are 42 vertices");
  EXPECT_EQ(error_of([&] { vertex_cache_face_order(m); }), "index 7 of face 2 is 1000, but there are 42 vertices");
}

TEST(VertexCacheFaceOrder, RealScanInSubdivisionOrder) {
  NK_REQUIRE_DATA("meshes/refined_elephant.off");
  const Mesh elephant = read_mesh(test::shared_data("meshes/refined_elephant.off"));
  const std::vector<std::uint32_t> order = vertex_cache_face_order(elephant);
  ASSERT_TRUE(is_permutation_of_faces(order, elephant.face_count()));
  const Mesh ordered = renumber_faces(elephant, order);
  EXPECT_LT(fifo_misses_per_triangle(ordered.view()), 0.55 * fifo_misses_per_triangle(elephant.view()));
  // For a GPU: 1.97 vertices per triangle on a 16-entry FIFO as read, 0.96 in the CPU order, 0.65
  // in the GPU order.
  const Mesh for_gpu = renumber_faces(elephant, vertex_cache_face_order(elephant, FaceOrderFor::Gpu));
  EXPECT_LT(fifo_misses_per_triangle(for_gpu.view()), 0.7);
  // Renumbering the vertices after it, as the CLI does, changes no face normal.
  const Mesh renumbered = renumber_vertices(ordered, first_use_order(ordered.view()));
  std::vector<Vec3> a(elephant.face_count()), b(elephant.face_count());
  face_normals(elephant.view(), a);
  face_normals(renumbered.view(), b);
  for (std::size_t n = 0; n < order.size(); ++n) ASSERT_EQ(b[n], a[order[n]]) << "face " << n;
}

}  // namespace
}  // namespace nk

// The face ranges of record_sums.cpp (docs/normals.md, Face ranges): on more than one thread a
// triangle mesh in good order is split into ranges of faces, each vertex owned by the range that
// uses it first, later ranges' corners of it deferred to that owner; from scratch each range
// also checks its blocks' indices as it sums them. Tested here: where they apply; that every
// weighting gives the one-thread bits and diagnostics through them, over a Topology too, with
// deferred corners reaching vertices of every kind (degenerate faces, a vertex its owner never
// uses, the guarded last vertex); a wrong guess of the owners and a bad index, which fall back to
// the checked path with the same bits and the same error message as on one thread.
#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "../../src/core/mesh_scan.hpp"
#include "../../src/core/record_sums.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"
#include "reference_normals.hpp"

namespace {

using nk::Weighting;

template <typename F>
auto on_threads(int threads, const F& f) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  return tbb::task_arena(threads).execute(f);
}

using nk::reference::all_weightings;

bool applies(const nk::Mesh& m) { return nk::detail::face_ranges_apply(m.view(), nk::detail::check_indices(m.view())); }

void reverse_faces(nk::Mesh& m) {
  const std::size_t faces = m.face_count();
  for (std::size_t f = 0; f < faces / 2; ++f)
    std::swap_ranges(m.indices.begin() + std::ptrdiff_t(3 * f), m.indices.begin() + std::ptrdiff_t(3 * f + 3),
                     m.indices.begin() + std::ptrdiff_t(3 * (faces - 1 - f)));
}

// Vertex numbers a and b exchanged in the indices and positions: the same surface.
void swap_vertices(nk::Mesh& m, std::uint32_t a, std::uint32_t b) {
  for (std::uint32_t& v : m.indices) v = v == a ? b : v == b ? a : v;
  std::swap(m.positions[a], m.positions[b]);
}

// The 327,680-face sphere with zero-area faces (each 61st face's second corner moved onto its
// first), and that sphere with two vertices exchanged. On two threads its 80 blocks make 8 ranges of 10, and range
// 2 owns the numbers from one more than the largest index of blocks 0-19 to one more than the
// largest of blocks 0-29. Number `inner`, a vertex first used (and only used) in the middle of
// range 2, goes to a vertex first used just after range 3 begins, so its owner, range 2, never
// uses it and all its terms are deferred; the other number is used in range 2, a little above
// its interval, which moves the next owner's start by a few vertices. The last vertex stays last.
nk::Mesh damaged_sphere() {
  nk::Mesh m = nk::icosphere(7);
  for (std::size_t f = 0; f < m.face_count(); f += 61)
    m.positions[m.indices[3 * f + 1]] = m.positions[m.indices[3 * f]];
  return m;
}

nk::Mesh awkward_sphere() {
  nk::Mesh m = damaged_sphere();
  const std::size_t block = nk::detail::faces_per_block;
  auto largest_before = [&](std::size_t face) {
    return *std::max_element(m.indices.begin(), m.indices.begin() + std::ptrdiff_t(3 * face));
  };
  const std::uint32_t range2 = largest_before(20 * block) + 1, range3 = largest_before(30 * block) + 1;
  // Each vertex's first and last face.
  std::vector<std::size_t> first(m.positions.size(), m.face_count()), last(m.positions.size(), 0);
  for (std::size_t c = 0; c < m.indices.size(); ++c)
    first[m.indices[c]] = std::min(first[m.indices[c]], c / 3),
    last[m.indices[c]] = std::max(last[m.indices[c]], c / 3);
  std::uint32_t inner = range2;
  while (inner < range3 && !(first[inner] >= 25 * block && last[inner] < 30 * block)) ++inner;
  const std::uint32_t outer = range3 + 5;
  EXPECT_LT(inner, range3);
  EXPECT_GE(first[outer], 30 * block);
  swap_vertices(m, inner, outer);
  return m;
}

void expect_bitwise(const std::vector<nk::Vec3>& a, const std::vector<nk::Vec3>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(nk::Vec3)), 0) << what;
}

void expect_same_diagnostics(const nk::Diagnostics& a, const nk::Diagnostics& b, const std::string& what) {
  EXPECT_EQ(a.degenerate_faces, b.degenerate_faces) << what;
  EXPECT_EQ(a.isolated_vertices, b.isolated_vertices) << what;
  EXPECT_EQ(a.cancelled_vertices, b.cancelled_vertices) << what;
}

// Under every weighting, from scratch and over a Topology, on `threads` threads: the one-thread
// normals bit for bit and the one-thread diagnostics.
void expect_one_thread_results(const nk::Mesh& m, int threads) {
  const nk::Topology topology = nk::Topology::build(m.view());
  for (const Weighting w : all_weightings) {
    const nk::NormalOptions options{.weighting = w};
    const std::string what = std::string(nk::to_string(w)) + " on " + std::to_string(threads) + " threads";
    std::vector<nk::Vec3> one(m.positions.size()), scratch(one.size()), reused(one.size());
    const nk::Diagnostics d1 = on_threads(1, [&] { return nk::vertex_normals(m.view(), one, options); });
    const nk::Diagnostics ds = on_threads(threads, [&] { return nk::vertex_normals(m.view(), scratch, options); });
    const nk::Diagnostics dr =
        on_threads(threads, [&] { return nk::vertex_normals(topology, m.positions, reused, options); });
    expect_bitwise(one, scratch, what + ", from scratch");
    expect_bitwise(one, reused, what + ", over a Topology");
    expect_same_diagnostics(d1, ds, what + ", from scratch");
    expect_same_diagnostics(d1, dr, what + ", over a Topology");
    EXPECT_GT(d1.degenerate_faces, 0u);
  }
}

TEST(FaceRanges, ApplyOnSeveralThreadsToAMeshInGoodOrderOnly) {
  nk::Mesh m = nk::icosphere(7);
  EXPECT_TRUE(on_threads(2, [&] { return applies(m); }));
  EXPECT_TRUE(on_threads(7, [&] { return applies(m); }));
  EXPECT_FALSE(on_threads(1, [&] { return applies(m); }));  // one range: nothing to defer
  const nk::Mesh small = nk::icosphere(5);                  // 20,480 faces
  EXPECT_TRUE(on_threads(2, [&] { return applies(small); }));
  const nk::Mesh smaller = nk::icosphere(4);  // 5,120 faces: below parallel_face_threshold
  EXPECT_FALSE(on_threads(2, [&] { return applies(smaller); }));
  reverse_faces(m);  // the first faces reach up to the last vertices: most corners deferred
  EXPECT_FALSE(on_threads(2, [&] { return applies(m); }));
}

TEST(FaceRanges, EveryWeightingGivesTheOneThreadBitsAndDiagnostics) {
  const nk::Mesh damaged = damaged_sphere();
  for (const int threads : {2, 3, 7}) {
    EXPECT_TRUE(on_threads(threads, [&] { return applies(damaged); })) << threads;
    expect_one_thread_results(damaged, threads);
  }
  // On more ranges the exchanged vertex's early use moves the start of several owners far
  // enough that more than 1 corner in 20 would be deferred: vertex ranges there.
  const nk::Mesh awkward = awkward_sphere();
  EXPECT_TRUE(on_threads(2, [&] { return applies(awkward); }));
  EXPECT_FALSE(on_threads(7, [&] { return applies(awkward); }));
  for (const int threads : {2, 7}) expect_one_thread_results(awkward, threads);
}

TEST(FaceRanges, AVertexItsOwnerNeverUsesIsFinishedFromItsDeferredCornersAlone) {
  // The isolated count is kept per range: a vertex with no term of its owner's counts as
  // isolated there, until its deferred corners arrive.
  nk::Mesh m = awkward_sphere();
  m.positions.push_back({5, 5, 5});  // and one vertex no face uses: isolated on every path
  for (const int threads : {2, 7}) {
    std::vector<nk::Vec3> one(m.positions.size()), many(one.size());
    const nk::Diagnostics d1 = on_threads(1, [&] { return nk::vertex_normals(m.view(), one); });
    const nk::Diagnostics dn = on_threads(threads, [&] { return nk::vertex_normals(m.view(), many); });
    EXPECT_EQ(d1.isolated_vertices, 1u);
    expect_same_diagnostics(d1, dn, std::to_string(threads) + " threads");
    expect_bitwise(one, many, std::to_string(threads) + " threads");
  }
}

// From scratch the owners are guessed from the block before each range (the indices are not
// checked yet). Here range 0's first face uses the last vertex, so the guess for range 1 is too
// small: the sums stop, report nothing, and vertex_normals checks the indices and sums as usual.
TEST(FaceRanges, AWrongGuessOfTheOwnersFallsBackToTheCheckedSums) {
  nk::Mesh m = nk::icosphere(7);
  const auto last = std::uint32_t(m.positions.size() - 1);
  swap_vertices(m, m.indices[0], last);
  const nk::MeshView view = m.view();
  on_threads(2, [&] {
    std::vector<nk::Vec3> out(view.vertex_count());
    std::vector<std::uint8_t> undecided(view.vertex_count());
    nk::detail::BlockBounds bounds;
    EXPECT_FALSE(
        nk::detail::checking_face_range_sums(view, Weighting::Area, 1.0f, out, undecided.data(), bounds).has_value());
    const nk::Mesh good = nk::icosphere(7);
    std::vector<nk::Vec3> good_out(good.positions.size());
    std::vector<std::uint8_t> good_undecided(good.positions.size());
    ASSERT_TRUE(nk::detail::checking_face_range_sums(good.view(), Weighting::Area, 1.0f, good_out,
                                                     good_undecided.data(), bounds)
                    .has_value());
    // The bounds it found are check_indices' own.
    const nk::detail::BlockBounds checked = nk::detail::check_indices(good.view());
    EXPECT_EQ(bounds.min_vertex, checked.min_vertex);
    EXPECT_EQ(bounds.max_vertex, checked.max_vertex);
  });
  for (const Weighting w : {Weighting::Area, Weighting::Angle}) {
    std::vector<nk::Vec3> one(m.positions.size()), two(one.size());
    on_threads(1, [&] { nk::vertex_normals(view, one, {.weighting = w}); });
    on_threads(2, [&] { nk::vertex_normals(view, two, {.weighting = w}); });
    expect_bitwise(one, two, nk::to_string(w));
  }
}

std::string error_of(const nk::MeshView& mesh, int threads) {
  std::vector<nk::Vec3> out(mesh.vertex_count());
  try {
    on_threads(threads, [&] { nk::vertex_normals(mesh, out); });
  } catch (const nk::Error& e) {
    return e.what();
  }
  return "no error";
}

// A bad index found while summing: the same message as the check before the sums gives, naming
// the first bad corner in order even when a later range met another one first.
TEST(FaceRanges, ABadIndexGivesTheOneThreadErrorMessage) {
  nk::Mesh m = nk::icosphere(7);
  const std::size_t corners = m.indices.size();
  const auto vertices = std::uint32_t(m.positions.size());
  m.indices[corners - 2] = vertices + 7;  // in the last range's last block
  EXPECT_EQ(error_of(m.view(), 2), "index " + std::to_string(corners - 2) + " of face " +
                                       std::to_string((corners - 2) / 3) + " is " + std::to_string(vertices + 7) +
                                       ", but there are " + std::to_string(vertices) + " vertices");
  EXPECT_EQ(error_of(m.view(), 2), error_of(m.view(), 1));
  m.indices[corners / 2 + 1] = vertices;  // and one in a middle range, before it
  EXPECT_EQ(error_of(m.view(), 7), error_of(m.view(), 1));
  EXPECT_NE(error_of(m.view(), 1).find("index " + std::to_string(corners / 2 + 1) + " "), std::string::npos);
}

}  // namespace

// The faces a Topology lists per vertex range for its per-frame sums (src/core/range_faces.hpp):
// exactly the faces of shared blocks that reach into each range, in spans, and sums over them
// bitwise the from-scratch ones, under every weighting, with degenerate faces, on the thread
// counts that use the lists and on one that does not. Also the walk from scratch over a shared
// block's 16-face groups (src/core/touching_faces.hpp).
#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <tuple>
#include <utility>
#include <vector>

#include "../../src/core/mesh_scan.hpp"
#include "../../src/core/range_faces.hpp"
#include "../../src/core/touching_faces.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/topology.hpp"

namespace {

using nk::detail::BlockBounds;
using nk::detail::RangeFaces;
using nk::detail::VertexPartition;

constexpr std::size_t block = nk::detail::faces_per_block;

// f() with `threads` threads, more than the machine has if asked: nk::thread_count() is the
// arena's concurrency capped by the global limit, so both are raised (or lowered) to `threads`.
template <typename F>
auto on_threads(int threads, const F& f) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  return tbb::task_arena(threads).execute(f);
}

// A span as (begin, end, whole), to compare.
using Span = std::tuple<std::uint32_t, std::uint32_t, bool>;
using Spans = std::vector<Span>;

Spans as_tuples(std::span<const nk::detail::FaceSpan> spans) {
  Spans out;
  for (const nk::detail::FaceSpan& s : spans) out.emplace_back(s.begin, std::uint32_t(s.end), bool(s.whole));
  return out;
}

// Per range, the listing by its definition: every face, in order, whose block meets the range
// without lying inside it and which has a corner in the range, in spans of consecutive faces of
// one block that all have every corner in the range (whole) or all not.
std::vector<Spans> listing_by_definition(const nk::MeshView& mesh, const BlockBounds& bounds,
                                         const VertexPartition& p) {
  std::vector<Spans> lists(p.ranges);
  for (std::size_t r = 0; r < p.ranges; ++r) {
    const std::uint32_t first = p.first(r), end = p.end(r);
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
      const std::size_t b = f / block;
      const bool shared = bounds.max_vertex[b] >= first && bounds.min_vertex[b] < end &&
                          !(bounds.min_vertex[b] >= first && bounds.max_vertex[b] < end);
      int in = 0;
      for (int k = 0; k < 3; ++k) in += mesh.indices[3 * f + k] >= first && mesh.indices[3 * f + k] < end;
      if (!shared || in == 0) continue;
      Spans& list = lists[r];
      const bool whole = in == 3;
      const bool extends =
          !list.empty() && std::get<1>(list.back()) == f && f % block != 0 && std::get<2>(list.back()) == whole;
      if (extends)
        ++std::get<1>(list.back());
      else
        list.emplace_back(std::uint32_t(f), std::uint32_t(f + 1), whole);
    }
  }
  return lists;
}

TEST(RangeFaces, ListsExactlyTheFacesOfSharedBlocksThatReachIntoEachRange) {
  const nk::Mesh m = nk::icosphere(7);  // 327,680 faces in 80 blocks; later faces reach back
  const nk::MeshView mesh = m.view();
  const BlockBounds bounds = nk::detail::check_indices(mesh);
  const VertexPartition partition{mesh.vertex_count(), 8};
  const RangeFaces listed = nk::detail::list_range_faces(mesh, bounds, partition, mesh.face_count());
  ASSERT_EQ(listed.ranges(), 8u);
  const std::vector<Spans> expected = listing_by_definition(mesh, bounds, partition);
  std::size_t faces = 0, whole_faces = 0, spans = 0;
  for (std::size_t r = 0; r < 8; ++r) {
    EXPECT_EQ(as_tuples(listed.of(r)), expected[r]) << "range " << r;
    for (const auto& [begin, end, whole] : expected[r]) faces += end - begin, whole_faces += whole ? end - begin : 0u;
    spans += expected[r].size();
  }
  EXPECT_GT(faces, mesh.face_count() / 20);  // a mesh whose shared blocks matter
  EXPECT_LT(faces, mesh.face_count());
  EXPECT_GT(whole_faces, faces / 2);  // most lie in their range whole,
  EXPECT_LT(whole_faces, faces);      // not all
  EXPECT_LT(spans * 8, faces);        // in spans far fewer than the faces
}

TEST(TouchingFaces, GroupReachCountsTheCornersInTheRange) {
  // Three faces: corners 0-2 in [10, 20), two of 3-5 in it, 6-8 outside.
  const std::uint32_t indices[9] = {10, 11, 19, 9, 12, 19, 0, 5, 25};
  using nk::detail::GroupReach;
  EXPECT_EQ(nk::detail::group_reach(indices, 0, 1, 10, 20), GroupReach::all);
  EXPECT_EQ(nk::detail::group_reach(indices, 1, 2, 10, 20), GroupReach::some);
  EXPECT_EQ(nk::detail::group_reach(indices, 2, 3, 10, 20), GroupReach::none);
  EXPECT_EQ(nk::detail::group_reach(indices, 0, 3, 10, 20), GroupReach::some);
  EXPECT_EQ(nk::detail::group_reach(indices, 0, 3, 0, 26), GroupReach::all);
}

// Every face with a corner in the range visited once, in face order: untested (`inside`, a run
// of the group's faces) exactly when its whole group of 16 lies in the range, tested otherwise.
TEST(TouchingFaces, GroupsWhollyInTheRangeAreVisitedUntested) {
  const nk::Mesh m = nk::icosphere(7);
  const nk::MeshView mesh = m.view();
  const VertexPartition partition{mesh.vertex_count(), 8};
  std::size_t whole = 0, tested = 0;
  for (std::size_t r = 0; r < partition.ranges; ++r) {
    const std::uint32_t first = partition.first(r), end = partition.end(r);
    std::vector<std::pair<std::size_t, bool>> visited, expected;
    const std::uint32_t* indices = mesh.indices.data();
    nk::detail::for_touching_groups(
        indices, 0, mesh.face_count(), first, end,
        [&](const std::uint32_t* v, std::size_t count) {
          for (std::size_t f = 0; f < count; ++f) visited.emplace_back((v - indices) / 3 + f, true);
        },
        [&](const std::uint32_t* v) { visited.emplace_back((v - indices) / 3, false); });
    for (std::size_t g = 0; g < mesh.face_count(); g += 16) {
      const std::size_t g_end = std::min(mesh.face_count(), g + 16);
      auto in = [&](std::size_t c) { return mesh.indices[c] >= first && mesh.indices[c] < end; };
      bool all = true;
      for (std::size_t c = 3 * g; c < 3 * g_end; ++c) all &= in(c);
      for (std::size_t f = g; f < g_end; ++f)
        if (in(3 * f) || in(3 * f + 1) || in(3 * f + 2)) expected.emplace_back(f, all);
    }
    EXPECT_EQ(visited, expected) << "range " << r;
    for (const auto& [f, untested] : expected) (untested ? whole : tested) += 1;
  }
  EXPECT_GT(whole, 0u);
  EXPECT_GT(tested, 0u);
}

TEST(RangeFaces, NothingIsListedForOneRangeOrBeyondTheCapOrForPolygons) {
  const nk::Mesh m = nk::icosphere(7);
  const nk::MeshView mesh = m.view();
  const BlockBounds bounds = nk::detail::check_indices(mesh);
  EXPECT_EQ(nk::detail::list_range_faces(mesh, bounds, {mesh.vertex_count(), 1}, mesh.face_count()).ranges(), 0u);
  const VertexPartition partition{mesh.vertex_count(), 8};
  std::size_t total = 0;
  for (const Spans& list : listing_by_definition(mesh, bounds, partition)) total += list.size();
  EXPECT_EQ(nk::detail::list_range_faces(mesh, bounds, partition, total).spans.size(), total);
  EXPECT_EQ(nk::detail::list_range_faces(mesh, bounds, partition, total - 1).ranges(), 0u);

  // A Topology lists nothing on one thread, nor for a mesh with face offsets (its sums are not
  // the records' that use the lists), here the same triangles.
  const nk::Topology one_thread = nk::Topology::build(mesh);
  EXPECT_EQ(on_threads(1, [&] { return one_thread.range_faces(); }), nullptr);
  std::vector<std::uint32_t> offsets(mesh.face_count() + 1);
  for (std::size_t f = 0; f < offsets.size(); ++f) offsets[f] = std::uint32_t(3 * f);
  const nk::Topology polygons = nk::Topology::build({m.positions, m.indices, offsets});
  EXPECT_EQ(on_threads(2, [&] { return polygons.range_faces(); }), nullptr);
}

// A sphere with zero-area faces throughout (each 61st face's second corner moved onto its
// first, which also flattens the faces that share that edge) and new positions per frame.
nk::Mesh damaged_sphere() {
  nk::Mesh m = nk::icosphere(7);
  for (std::size_t f = 0; f < m.indices.size() / 3; f += 61)
    m.positions[m.indices[3 * f + 1]] = m.positions[m.indices[3 * f]];
  return m;
}

void expect_bitwise(const std::vector<nk::Vec3>& a, const std::vector<nk::Vec3>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(nk::Vec3)), 0) << what;
}

// Under the calling arena: the per-frame normals of both frames over a Topology equal the
// from-scratch ones bit for bit, and the first of those calls listed the shared blocks' faces
// for this thread count's partition, including the guarded last vertex's.
void expect_per_frame_sums_bitwise(const nk::Mesh& m, const nk::MeshView& next, int threads) {
  const nk::Topology topology = nk::Topology::build(m.view());
  for (const nk::Weighting w :
       {nk::Weighting::Uniform, nk::Weighting::Angle, nk::Weighting::Area, nk::Weighting::Max,
        nk::Weighting::InverseEdgeLength, nk::Weighting::InverseSqrtEdgeLength, nk::Weighting::AreaAngle}) {
    const nk::NormalOptions options{.weighting = w};
    for (const nk::MeshView& frame : {m.view(), next}) {
      std::vector<nk::Vec3> scratch(frame.vertex_count()), reused(frame.vertex_count());
      const nk::Diagnostics a = nk::vertex_normals(frame, scratch, options);
      const nk::Diagnostics b = nk::vertex_normals(topology, frame.positions, reused, options);
      expect_bitwise(scratch, reused, nk::to_string(w));
      EXPECT_GT(a.degenerate_faces, 0u);
      EXPECT_EQ(a.degenerate_faces, b.degenerate_faces) << nk::to_string(w);
      EXPECT_EQ(a.isolated_vertices, b.isolated_vertices) << nk::to_string(w);
      EXPECT_EQ(a.cancelled_vertices, b.cancelled_vertices) << nk::to_string(w);
    }
  }
  ASSERT_NE(topology.range_faces(), nullptr) << threads << " threads";
  const BlockBounds bounds = nk::detail::check_indices(m.view());
  EXPECT_EQ(topology.range_faces()->partition,
            nk::detail::vertex_partition(m.positions.size(), m.indices.size() / 3, bounds));
  const auto last = std::uint32_t(m.positions.size() - 1);
  bool guarded_listed = false;
  for (const nk::detail::FaceSpan& span : topology.range_faces()->spans)
    guarded_listed |= bounds.max_vertex[span.begin / block] == last;
  EXPECT_TRUE(guarded_listed);
  const nk::Topology copy = topology;  // copies share them
  EXPECT_EQ(copy.range_faces(), topology.range_faces());
}

TEST(RangeFaces, PerFrameSumsOverTheListsAreBitwiseTheFromScratchOnes) {
  const nk::Mesh m = damaged_sphere();
  std::vector<nk::Vec3> moved = m.positions;  // the next frame: every vertex moved
  for (std::size_t v = 0; v < moved.size(); ++v) {
    const float s = 1.0f + 1e-3f * float(v % 7);
    moved[v] = {moved[v].x * s, moved[v].y * s, moved[v].z * s};
  }
  const nk::MeshView next{moved, m.indices, {}};
  for (const int threads : {2, 3}) {
    on_threads(threads, [&] { expect_per_frame_sums_bitwise(m, next, threads); });
  }
}

TEST(RangeFaces, ListsForAnotherThreadCountAreLeftUnusedAndChangeNothing) {
  const nk::Mesh m = damaged_sphere();
  const nk::Topology topology = nk::Topology::build(m.view());
  // First used on four threads: listed for that partition.
  ASSERT_NE(on_threads(4, [&] { return topology.range_faces(); }), nullptr);
  for (const int threads : {1, 2, 3}) {
    on_threads(threads, [&] {
      const BlockBounds bounds = nk::detail::check_indices(m.view());
      EXPECT_NE(nk::detail::vertex_partition(m.positions.size(), m.indices.size() / 3, bounds),
                topology.range_faces()->partition);
      std::vector<nk::Vec3> scratch(m.positions.size()), reused(m.positions.size());
      const nk::NormalOptions options{.weighting = nk::Weighting::Area};
      nk::vertex_normals(m.view(), scratch, options);
      nk::vertex_normals(topology, m.positions, reused, options);
      expect_bitwise(scratch, reused, "area");
    });
  }
}

}  // namespace

// Face order for vertex locality (include/normalkit/face_order.hpp;
// docs/gpu-output-and-orientation.md, Face order).
//
// The ordering itself is meshoptimizer's meshopt_optimizeVertexCacheFifo (Tipsify: Sander,
// Nehab and Barczak, "Fast Triangle Reordering for Vertex Locality and Reduced Overdraw", 2007).
// We chose it over meshopt_optimizeVertexCache (Forsyth's scoring), measured on the subdivided
// elephant of the benchmarks (5.7 M triangles) with a 16-entry model: 490 against 1305 ms to
// compute, and the vertex normals after it 14.6 against 16.4 ms (from 32.4 as is; two threads).
// meshoptimizer returns reordered indices, not the permutation, so each output triangle is
// matched back to the input triangle it is: input triangles are bucketed by their smallest
// vertex with their corners rotated to start there (a rotation is the same triangle;
// meshoptimizer never reverses one), and each output triangle takes the first unused input
// triangle of its bucket with the same rotated corners. Identical triangles are
// interchangeable, so any of them is right. (A vertex id of none cannot occur: validate() caps
// the vertex count below it.)
#include "normalkit/face_order.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <string>

#include <meshoptimizer.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "normalkit/error.hpp"
#include "normalkit/huge_pages.hpp"
#include "vertex_attributes.hpp"

namespace nk {
namespace {

constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

// The size of the FIFO cache Tipsify models for each target (meshoptimizer's documentation asks
// for one below the GPU's; 16 is the usual choice). Measured on 2026-12-25 (docs/gpu-output-and-
// orientation.md, Face order):
// - CpuPasses, 8. Two threads, area weighting, medians of 7: on the subdivided elephant the
//   vertex normals over a Topology took 9.5-9.6 ms after an order for 7 or 8 entries, against
//   11.6-12.4 for 9, 10, 12 and 16 and 12.7-12.8 for 4 and 6; from scratch 11.3-11.4 against
//   13.0-14.7; corner normals at 30 degrees 37-38 against 41-45. On a face-shuffled 5.2 M sphere
//   the same: 8.9-9.0 against 9.5-10.6 ms over a Topology. With 8 entries Tipsify rarely finds a
//   next vertex that would stay cached and moves on through the mesh, so the order sweeps it.
// - Gpu, 16. meshopt_analyzeVertexCache on the subdivided elephant: 0.62 vertices per triangle
//   on a 16-entry FIFO (8 entries: 0.98), 0.83 on the NVIDIA-like model (32, 32, 32), 0.70 on
//   the AMD-like (14, 64, 128), 0.60 on the Intel-like (128); meshopt_optimizeVertexCache
//   (Forsyth's scoring) gave 0.68, 0.84, 0.74 and 0.60 in 2.5 times the time.
unsigned cache_size(FaceOrderFor target) { return target == FaceOrderFor::Gpu ? 16 : 8; }

using Triangle = std::array<std::uint32_t, 3>;

// t rotated so that its smallest vertex comes first.
Triangle rotated_to_smallest(Triangle t) {
  const auto smallest = std::min_element(t.begin(), t.end());
  std::rotate(t.begin(), smallest, t.end());
  return t;
}

// An input triangle in the bucket of its smallest vertex: its other corners, in order after it.
struct BucketEntry {
  std::uint32_t second, third, triangle;
};

// Scratch reused across the runs of one call, so that many small runs cost what their faces cost.
// Huge pages: on the machines we measure on, the page faults of fresh 4 KiB pages cost more than
// the work on them (normalkit/huge_pages.hpp).
template <typename T>
using Scratch = std::vector<T, FillLaterAllocator<T>>;
struct RunScratch {
  Scratch<std::uint32_t> local;    // per mesh vertex: its number within the run, or none (made on first use)
  Scratch<std::uint32_t> touched;  // the mesh vertices numbered in this run
  Scratch<std::uint32_t> triangles, reordered, triangle_face, bucket_offsets;
  Scratch<BucketEntry> bucket;
  Scratch<std::uint8_t> placed;
};

// The run's triangles over run-local vertex numbers (meshoptimizer's work is per vertex number),
// into s.triangles and s.triangle_face (each triangle's face, from begin). Returns the number of
// local vertices.
std::size_t run_triangles(const MeshView& mesh, std::size_t begin, std::size_t end, RunScratch& s) {
  if (s.local.empty()) s.local.assign(mesh.vertex_count(), none);
  s.triangles.clear(), s.triangle_face.clear(), s.touched.clear();
  const std::size_t corners = mesh.face_begin(end) - mesh.face_begin(begin);
  s.triangles.reserve(3 * (corners - 2 * (end - begin)));
  s.triangle_face.reserve(corners - 2 * (end - begin));
  auto local_of = [&](std::uint32_t v) {
    if (s.local[v] == none) s.local[v] = std::uint32_t(s.touched.size()), s.touched.push_back(v);
    return s.local[v];
  };
  for (std::size_t f = begin; f < end; ++f) {
    const std::uint32_t* corner = mesh.indices.data() + mesh.face_begin(f);
    const std::size_t size = mesh.face_size(f);
    const std::uint32_t first = local_of(corner[0]);
    for (std::size_t k = 1; k + 1 < size; ++k) {
      const std::uint32_t second = local_of(corner[k]), third = local_of(corner[k + 1]);
      s.triangles.insert(s.triangles.end(), {first, second, third});
      s.triangle_face.push_back(std::uint32_t(f - begin));
    }
  }
  for (const std::uint32_t v : s.touched) s.local[v] = none;
  return s.touched.size();
}

// The faces [begin, end) of mesh in FIFO vertex-cache order, into order[begin, end). A polygon
// goes in as the fan (c0, ci, ci+1) and takes the place of the first of its triangles in the
// output. A triangle mesh ordered whole goes in as it is, without a run-local copy.
void order_run(const MeshView& mesh, std::size_t begin, std::size_t end, unsigned cache, RunScratch& s,
               std::uint32_t* order) {
  std::uint32_t* next = order + begin;
  if (end - begin < 3) {  // nothing to reorder
    for (std::size_t f = begin; f < end; ++f) *next++ = std::uint32_t(f);
    return;
  }
  const bool as_is = mesh.triangles_only() && begin == 0 && end == mesh.face_count();
  const std::size_t vertices = as_is ? mesh.vertex_count() : run_triangles(mesh, begin, end, s);
  const std::span<const std::uint32_t> triangles = as_is ? mesh.indices : std::span<const std::uint32_t>(s.triangles);
  const std::size_t triangle_count = triangles.size() / 3;
  auto face_of = [&](std::size_t t) { return as_is ? std::uint32_t(t) : s.triangle_face[t]; };

  s.reordered.resize(triangles.size());
  meshopt_optimizeVertexCacheFifo(s.reordered.data(), triangles.data(), triangles.size(), vertices, cache);

  // Buckets of input triangles by smallest vertex (counting sort), each entry holding the other
  // two corners in rotated order and the triangle, so that a match reads one bucket and no
  // triangle; a matched entry is marked used by its second corner set to none.
  s.bucket_offsets.assign(vertices + 1, 0);
  for (std::size_t t = 0; t < triangle_count; ++t)
    ++s.bucket_offsets[1 + *std::min_element(&triangles[3 * t], &triangles[3 * t] + 3)];
  for (std::size_t v = 0; v < vertices; ++v) s.bucket_offsets[v + 1] += s.bucket_offsets[v];
  s.bucket.resize(triangle_count);
  for (std::size_t t = 0; t < triangle_count; ++t) {
    const Triangle r = rotated_to_smallest({triangles[3 * t], triangles[3 * t + 1], triangles[3 * t + 2]});
    s.bucket[s.bucket_offsets[r[0]]++] = {r[1], r[2], std::uint32_t(t)};
  }
  for (std::size_t v = vertices; v > 0; --v) s.bucket_offsets[v] = s.bucket_offsets[v - 1];
  s.bucket_offsets[0] = 0;

  s.placed.assign(end - begin, 0);
  for (std::size_t o = 0; o < triangle_count; ++o) {
    const Triangle key = rotated_to_smallest({s.reordered[3 * o], s.reordered[3 * o + 1], s.reordered[3 * o + 2]});
    BucketEntry* entry = s.bucket.data() + s.bucket_offsets[key[0]];
    BucketEntry* const stop = s.bucket.data() + s.bucket_offsets[key[0] + 1];
    while (entry != stop && !(entry->second == key[1] && entry->third == key[2])) ++entry;
    if (entry == stop)  // meshoptimizer's output is a permutation of its input triangles
      throw Error("vertex_cache_face_order: internal error: a reordered triangle is none of the input's");
    entry->second = none;
    const std::uint32_t face = face_of(entry->triangle);
    if (!s.placed[face]) s.placed[face] = 1, *next++ = std::uint32_t(begin + face);
  }
}

// Ordering each run of faces [run_starts[i], run_starts[i + 1]) for target. The runs are
// independent and each fills its own part of the order, so they are ordered in parallel
// (meshoptimizer's call is sequential within a run), with the same result on any thread count;
// each worker keeps one RunScratch for all its runs.
std::vector<std::uint32_t> order_runs(const MeshView& mesh, std::span<const std::size_t> run_starts,
                                      FaceOrderFor target) {
  std::vector<std::uint32_t> order(mesh.face_count());
  const std::size_t runs = run_starts.size() - 1;
  const unsigned cache = cache_size(target);
  tbb::enumerable_thread_specific<RunScratch> scratch;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, runs), [&](const tbb::blocked_range<std::size_t>& range) {
    RunScratch& s = scratch.local();
    for (std::size_t r = range.begin(); r < range.end(); ++r)
      order_run(mesh, run_starts[r], run_starts[r + 1], cache, s, order.data());
  });
  return order;
}

void check_face_properties(const Mesh& mesh, const char* caller) {
  const std::size_t faces = mesh.face_count();
  for (const Property& property : mesh.face_properties) {
    if (!detail::holds_one_per_element(property, faces))
      throw Error(std::string(caller) + ": face property '" + property.name + "' does not hold one value per face (" +
                  std::to_string(faces) + " faces)");
  }
}

void check_face_data(const Mesh& mesh, const char* caller) {
  const std::size_t faces = mesh.face_count();
  // The per-face arrays of a Mesh, each empty or with one entry per face.
  const std::string prefix = std::string(caller) + ": ";
  detail::require_per_face(mesh.face_materials.size(), faces, prefix + "face_materials");
  detail::require_per_face(mesh.face_groups.size(), faces, prefix + "face_groups");
  detail::require_per_face(mesh.face_smoothing_groups.size(), faces, prefix + "face_smoothing_groups");
  check_face_properties(mesh, caller);
}

const Property* gltf_primitive(const Mesh& mesh) {
  for (const Property& property : mesh.face_properties)
    if (property.name == "gltf_primitive" && !property.is_list) return &property;
  return nullptr;
}

// Where a new run starts: face f differs from face f - 1 in material, group, smoothing group or
// glTF primitive. Returns the run starts followed by face_count.
std::vector<std::size_t> run_starts(const Mesh& mesh) {
  const std::size_t faces = mesh.face_count();
  const Property* primitive = gltf_primitive(mesh);
  auto differs = [](const auto& values, std::size_t f) { return !values.empty() && values[f] != values[f - 1]; };
  std::vector<std::size_t> starts{0};
  for (std::size_t f = 1; f < faces; ++f)
    if (differs(mesh.face_materials, f) || differs(mesh.face_groups, f) || differs(mesh.face_smoothing_groups, f) ||
        (primitive && differs(primitive->values, f)))
      starts.push_back(f);
  starts.push_back(faces);
  return starts;
}

// Corner values of each face in the new face order, rewritten in place: built in scratch and
// copied back into the array's own (already resident) memory, since fresh pages cost more than
// the copy (normalkit/huge_pages.hpp).
void reorder_corners(std::vector<std::uint32_t>& values, const MeshView& mesh,
                     std::span<const std::uint32_t> new_to_old) {
  Scratch<std::uint32_t> reordered(values.size());
  std::uint32_t* out = reordered.data();
  for (const std::uint32_t f : new_to_old) {
    const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
    std::copy_n(values.data() + begin, size, out);
    out += size;
  }
  std::copy(reordered.begin(), reordered.end(), values.begin());
}

}  // namespace

std::vector<std::uint32_t> vertex_cache_face_order(const MeshView& mesh, FaceOrderFor target) {
  validate(mesh);
  const std::size_t starts[] = {0, mesh.face_count()};
  return order_runs(mesh, starts, target);
}

std::vector<std::uint32_t> vertex_cache_face_order(const Mesh& mesh, FaceOrderFor target) {
  validate(mesh.view());
  check_face_data(mesh, "vertex_cache_face_order");
  return order_runs(mesh.view(), run_starts(mesh), target);
}

Mesh renumber_faces(Mesh mesh, std::span<const std::uint32_t> new_to_old) {
  const std::size_t faces = mesh.face_count();
  detail::inverse_permutation(new_to_old, faces, "renumber_faces", "faces");  // checks it is a permutation
  validate(mesh.view());
  detail::require_per_corner(mesh.normal_indices, mesh.indices.size(), "renumber_faces", "normal_indices");
  detail::require_per_corner(mesh.texcoord_indices, mesh.indices.size(), "renumber_faces", "texcoord_indices");
  check_face_data(mesh, "renumber_faces");

  // The corners first, while face_offsets still describe the old order.
  const MeshView view = mesh.view();
  for (std::vector<std::uint32_t>* values : {&mesh.normal_indices, &mesh.texcoord_indices, &mesh.indices})
    if (!values->empty()) reorder_corners(*values, view, new_to_old);
  if (!mesh.face_offsets.empty()) {
    std::vector<std::uint32_t> offsets{0};
    offsets.reserve(faces + 1);
    for (const std::uint32_t f : new_to_old) offsets.push_back(offsets.back() + std::uint32_t(view.face_size(f)));
    mesh.face_offsets = std::move(offsets);
  }
  for (Property& property : mesh.face_properties) detail::gather_property(property, new_to_old);
  if (!mesh.face_smoothing_groups.empty())
    mesh.face_smoothing_groups = detail::gather(mesh.face_smoothing_groups, new_to_old);
  if (!mesh.face_materials.empty()) mesh.face_materials = detail::gather(mesh.face_materials, new_to_old);
  if (!mesh.face_groups.empty()) mesh.face_groups = detail::gather(mesh.face_groups, new_to_old);
  return mesh;
}

}  // namespace nk

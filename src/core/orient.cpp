// orient_faces: consistent winding by breadth-first search over manifold edges, then a facing
// per component (the rules are in orient.hpp).
//
// 1. Edges. Each vertex a collects, from its corners (nk::Topology), the uses of its edges
//    {a, b} with b > a, and sorts them by b: a run of equal b is one edge. (No global sort of
//    all half-edges: per-vertex lists are short, and vertices are independent, so this runs in
//    parallel.) A face that appears twice in a run is collapsed along the edge and drops out of
//    the run. Runs of two faces are manifold and link those faces; longer runs are non-manifold.
// 2. Search. From the lowest face not yet reached, breadth first across links. Two linked faces
//    agree when they traverse their edge in opposite directions, so a neighbour's parity
//    (reverse it or not, relative to the start face) is ours, toggled when the two traverse the
//    edge the same way. A link whose faces end with parities that contradict it is a conflict:
//    the component is not orientable.
// 3. Facing. Per component, in double: the area centroid c, then the signed cone volume of
//    each face from c. Positions are taken relative to c (and each face's area relative to its
//    first corner) before any product, so a mesh far from the origin loses nothing to float
//    rounding. The component's parities are kept or all inverted, by the sign of the volume or
//    by the majority of area.
#include "normalkit/orient.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <tbb/parallel_for.h>

#include "face_corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/topology.hpp"
#include "vertex_attributes.hpp"

namespace nk {
namespace {

using Edge = std::array<std::uint32_t, 2>;

// --- 1. edges -------------------------------------------------------------------------------

// Two faces that share a manifold edge, and whether both traverse it the same way: 16 bytes,
// since on the machines we measure fresh memory costs more than the work done in it.
struct Link {
  Edge edge;
  std::uint32_t face_a;
  std::uint32_t face_b_and_direction;  // face_b << 1 | same_direction
  std::uint32_t face_b() const { return face_b_and_direction >> 1; }
  std::uint32_t same_direction() const { return face_b_and_direction & 1; }
};

// The edges of one block of vertices (see classify_edges).
struct Edges {
  std::vector<Link> links;         // sorted by edge, then by face
  std::vector<Edge> non_manifold;  // sorted
  std::size_t boundary = 0;
};

// One use of edge {a, b}, a < b, seen from vertex a.
struct EdgeUse {
  std::uint32_t other;  // b
  std::uint32_t face;
  std::uint32_t forward;  // 1 when the face goes from a to b
};

// The edges {a, b} with a < b of the vertices a in [first, end), in order of (a, b). Each
// half-edge x -> y is seen exactly once: from the corner of min(x, y), as its next or previous
// corner. Runs of uses of one edge are then classified as in the comment at the top.
void classify_vertex_range(const MeshView& mesh, const Topology& topology, std::uint32_t first, std::uint32_t end,
                           Edges& edges) {
  std::vector<EdgeUse> uses, kept;
  for (std::uint32_t a = first; a < end; ++a) {
    uses.clear();
    for (const std::uint32_t c : topology.corners_of(a)) {
      const std::uint32_t f = topology.face_of_corner(c);
      const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f), k = c - begin;
      const auto [next, previous] = detail::corner_neighbours(mesh.indices.data() + begin, size, k);
      if (next > a) uses.push_back({next, f, 1});
      if (previous > a) uses.push_back({previous, f, 0});
    }
    std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
      return x.other != y.other ? x.other < y.other : x.face < y.face;
    });
    for (std::size_t i = 0; i < uses.size();) {
      std::size_t run_end = i;
      while (run_end < uses.size() && uses[run_end].other == uses[i].other) ++run_end;
      kept.clear();
      for (std::size_t j = i; j < run_end;) {  // a face using the edge twice is collapsed along it
        std::size_t same_face = j;
        while (same_face < run_end && uses[same_face].face == uses[j].face) ++same_face;
        if (same_face - j == 1) kept.push_back(uses[j]);
        j = same_face;
      }
      const Edge edge{a, uses[i].other};
      if (kept.size() == 2)
        edges.links.push_back({edge, kept[0].face, kept[1].face << 1 | (kept[0].forward == kept[1].forward ? 1u : 0u)});
      else if (kept.size() == 1)
        ++edges.boundary;
      else if (kept.size() > 2)
        edges.non_manifold.push_back(edge);
      i = run_end;
    }
  }
}

// In parallel over fixed blocks of vertices; read in block order, the blocks give the same
// result for any thread count. They are not concatenated (that would be fresh memory again).
std::vector<Edges> classify_edges(const MeshView& mesh, const Topology& topology) {
  constexpr std::size_t block = 1 << 14;
  const std::size_t vertex_count = mesh.vertex_count();
  std::vector<Edges> parts((vertex_count + block - 1) / block);
  tbb::parallel_for(std::size_t(0), parts.size(), [&](std::size_t b) {
    const std::size_t first = b * block, end = std::min(vertex_count, first + block);
    parts[b].links.reserve(3 * (end - first));  // a closed triangle mesh has 3 edges per vertex
    classify_vertex_range(mesh, topology, std::uint32_t(first), std::uint32_t(end), parts[b]);
  });
  return parts;
}

// --- 2. search ------------------------------------------------------------------------------

// Links as adjacency lists (CSR): neighbour << 1 | same_direction, in link order.
struct Adjacency {
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> neighbours;
};

Adjacency adjacency_of(std::size_t face_count, const std::vector<Edges>& parts) {
  Adjacency adjacency;
  std::vector<std::uint32_t>& offsets = adjacency.offsets;
  offsets.assign(face_count + 1, 0);
  for (const Edges& part : parts)
    for (const Link& link : part.links) ++offsets[link.face_a + 1], ++offsets[link.face_b() + 1];
  for (std::size_t f = 0; f < face_count; ++f) offsets[f + 1] += offsets[f];
  adjacency.neighbours.resize(offsets.back());
  // offsets[f] serves as the cursor of face f, then is shifted back to be its start.
  for (const Edges& part : parts)
    for (const Link& link : part.links) {
      adjacency.neighbours[offsets[link.face_a]++] = link.face_b() << 1 | link.same_direction();
      adjacency.neighbours[offsets[link.face_b()]++] = link.face_a << 1 | link.same_direction();
    }
  std::copy_backward(offsets.begin(), offsets.end() - 1, offsets.end());
  offsets[0] = 0;
  return adjacency;
}

// A face is open when some edge of it (other than from a vertex to itself) links no neighbour:
// a boundary, non-manifold or collapsed edge.
bool is_open(const MeshView& mesh, const Adjacency& adjacency, std::size_t f) {
  const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
  std::size_t edges = 0;
  for (std::size_t k = 0; k < size; ++k) edges += mesh.indices[begin + k] != mesh.indices[begin + (k + 1) % size];
  return adjacency.offsets[f + 1] - adjacency.offsets[f] != edges;
}

constexpr std::uint32_t unreached = 0xffffffffu;

// Fills component (per face) and parity; returns the number of components.
std::size_t search(const Adjacency& adjacency, std::vector<std::uint32_t>& component,
                   std::vector<std::uint8_t>& parity) {
  const std::size_t face_count = adjacency.offsets.size() - 1;
  component.assign(face_count, unreached);
  parity.assign(face_count, 0);
  std::vector<std::uint32_t> queue;
  queue.reserve(face_count);
  std::uint32_t components = 0;
  for (std::uint32_t start = 0; start < face_count; ++start) {
    if (component[start] != unreached) continue;
    component[start] = components;
    queue.assign(1, start);
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::uint32_t f = queue[head];
      for (std::uint32_t k = adjacency.offsets[f]; k < adjacency.offsets[f + 1]; ++k) {
        const std::uint32_t g = adjacency.neighbours[k] >> 1;
        if (component[g] != unreached) continue;
        component[g] = components;
        parity[g] = std::uint8_t(parity[f] ^ (adjacency.neighbours[k] & 1));
        queue.push_back(g);
      }
    }
    ++components;
  }
  return components;
}

// --- 3. facing ------------------------------------------------------------------------------

struct Point {
  double x, y, z;
};
Point operator-(const Point& a, const Point& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Point cross(const Point& a, const Point& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(const Point& a, const Point& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double norm(const Point& a) { return std::sqrt(dot(a, a)); }
Point point(const Vec3& v) { return {v.x, v.y, v.z}; }

// Per component, accumulated in face order.
struct Sums {
  double area = 0, weighted[3] = {0, 0, 0};  // area and area-weighted triangle centroids
  double corner_sum[3] = {0, 0, 0};          // for a component of zero area
  std::size_t corners = 0;
  double volume_kept = 0;   // cone volume with the search's parities
  double area_flipped = 0;  // area the search's parities reverse
  std::size_t faces_flipped = 0;
  double radius = 0;
};

// Area and area centroid of a face as a fan of triangles from its first corner.
double add_face_area(const MeshView& mesh, std::size_t f, Sums& sums) {
  const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
  const Point p0 = point(mesh.positions[mesh.indices[begin]]);
  double face_area = 0;
  for (std::size_t k = 1; k + 1 < size; ++k) {
    const Point e1 = point(mesh.positions[mesh.indices[begin + k]]) - p0;
    const Point e2 = point(mesh.positions[mesh.indices[begin + k + 1]]) - p0;
    const double area = 0.5 * norm(cross(e1, e2));
    // centroid = p0 + (e1 + e2) / 3
    sums.weighted[0] += area * (p0.x + (e1.x + e2.x) / 3);
    sums.weighted[1] += area * (p0.y + (e1.y + e2.y) / 3);
    sums.weighted[2] += area * (p0.z + (e1.z + e2.z) / 3);
    face_area += area;
  }
  sums.area += face_area;
  for (std::size_t k = 0; k < size; ++k) {
    const Vec3& p = mesh.positions[mesh.indices[begin + k]];
    sums.corner_sum[0] += p.x, sums.corner_sum[1] += p.y, sums.corner_sum[2] += p.z;
  }
  sums.corners += size;
  return face_area;
}

Point centroid_of(const Sums& sums) {
  if (sums.area > 0) return {sums.weighted[0] / sums.area, sums.weighted[1] / sums.area, sums.weighted[2] / sums.area};
  const double n = double(std::max<std::size_t>(sums.corners, 1));
  return {sums.corner_sum[0] / n, sums.corner_sum[1] / n, sums.corner_sum[2] / n};
}

// Signed volume of the cone from c to a face (fan from its first corner), and the largest
// distance of its corners from c.
double cone_volume(const MeshView& mesh, std::size_t f, const Point& c, double& radius) {
  const std::size_t begin = mesh.face_begin(f), size = mesh.face_size(f);
  auto at = [&](std::size_t k) { return point(mesh.positions[mesh.indices[begin + k]]) - c; };
  const Point p0 = at(0);
  radius = std::max(radius, norm(p0));
  double volume = 0;
  Point previous = at(1);
  radius = std::max(radius, norm(previous));
  for (std::size_t k = 2; k < size; ++k) {
    const Point current = at(k);
    radius = std::max(radius, norm(current));
    volume += dot(p0, cross(previous, current));
    previous = current;
  }
  return volume / 6;
}

// Whether to invert all parities of a component, and why.
bool choose_inversion(const Sums& sums, std::size_t face_count, const OrientOptions& options, OrientedComponent& out) {
  const double denominator = sums.area * sums.radius;
  const double score = denominator > 0 ? 3 * sums.volume_kept / denominator : 0.0;
  // A closed surface's volume is its own: only a numerically zero one (a flat two-sided sheet) is undecided.
  const double threshold = out.closed ? 1e-9 : options.min_open_score;
  if (options.facing == Facing::Outward && out.orientable && std::abs(score) > threshold) {
    out.decided_by = out.closed ? FacingRule::EnclosedVolume : FacingRule::ConeVolume;
    return score < 0;
  }
  out.decided_by = FacingRule::Majority;
  const double area_kept = sums.area - sums.area_flipped;  // area the search leaves as it was
  if (sums.area_flipped != area_kept) return sums.area_flipped > area_kept;
  return 2 * sums.faces_flipped > face_count;
}

void check_flip_size(std::size_t flips, std::size_t faces) {
  if (flips != faces)
    throw Error("flip has " + std::to_string(flips) + " entries, but the mesh has " + std::to_string(faces) + " faces");
}

}  // namespace

Orientation orient_faces(const MeshView& mesh, const OrientOptions& options) {
  if (!(options.min_open_score >= 0)) throw Error("orient_faces: min_open_score must be >= 0");
  const Topology topology = Topology::build_borrowing(mesh);  // validates the mesh
  const std::size_t face_count = mesh.face_count();
  const std::vector<Edges> edges = classify_edges(mesh, topology);
  const Adjacency adjacency = adjacency_of(face_count, edges);
  std::vector<std::uint8_t> parity;
  Orientation result;
  OrientReport& report = result.report;
  const std::size_t component_count = search(adjacency, report.face_component, parity);
  for (const Edges& part : edges) {
    report.boundary_edges += part.boundary;
    report.non_manifold_edges.insert(report.non_manifold_edges.end(), part.non_manifold.begin(),
                                     part.non_manifold.end());
  }

  report.components.resize(component_count);
  for (std::size_t f = face_count; f-- > 0;) {
    OrientedComponent& component = report.components[report.face_component[f]];
    component.first_face = std::uint32_t(f);
    ++component.face_count;
  }
  for (OrientedComponent& component : report.components) component.closed = true;
  for (std::size_t f = 0; f < face_count; ++f)
    if (is_open(mesh, adjacency, f)) report.components[report.face_component[f]].closed = false;
  for (const Edges& part : edges)
    for (const Link& link : part.links) {
      if ((parity[link.face_a] ^ parity[link.face_b()]) == link.same_direction()) continue;
      report.conflict_edges.push_back(link.edge);
      report.components[report.face_component[link.face_a]].orientable = false;
    }

  std::vector<Sums> sums(component_count);
  for (std::size_t f = 0; f < face_count; ++f) {
    Sums& component = sums[report.face_component[f]];
    const double area = add_face_area(mesh, f, component);
    if (parity[f]) component.area_flipped += area, ++component.faces_flipped;
  }
  std::vector<Point> centroid(component_count);
  for (std::size_t i = 0; i < component_count; ++i) centroid[i] = centroid_of(sums[i]);
  for (std::size_t f = 0; f < face_count; ++f) {
    const std::uint32_t i = report.face_component[f];
    const double volume = cone_volume(mesh, f, centroid[i], sums[i].radius);
    sums[i].volume_kept += parity[f] ? -volume : volume;
  }

  std::vector<std::uint8_t> invert(component_count);
  for (std::size_t i = 0; i < component_count; ++i) {
    OrientedComponent& component = report.components[i];
    invert[i] = choose_inversion(sums[i], component.face_count, options, component);
    const double sign = invert[i] ? -1.0 : 1.0;
    component.area = sums[i].area;
    component.volume = sign * sums[i].volume_kept;
    const double denominator = sums[i].area * sums[i].radius;
    component.score = denominator > 0 ? 3 * component.volume / denominator : 0.0;
    component.centroid = {centroid[i].x, centroid[i].y, centroid[i].z};
    component.flipped_faces = invert[i] ? component.face_count - sums[i].faces_flipped : sums[i].faces_flipped;
    report.flipped_faces += component.flipped_faces;
  }
  result.flip.resize(face_count);
  for (std::size_t f = 0; f < face_count; ++f)
    result.flip[f] = std::uint8_t(parity[f] ^ invert[report.face_component[f]]);
  return result;
}

// --- applying flips -------------------------------------------------------------------------

namespace {

std::size_t face_begin(std::span<const std::uint32_t> offsets, std::size_t f) {
  return offsets.empty() ? 3 * f : offsets[f];
}
std::size_t face_end(std::span<const std::uint32_t> offsets, std::size_t f) {
  return offsets.empty() ? 3 * f + 3 : offsets[f + 1];
}

// (c0, c1, ..., c[k-1]) -> (c0, c[k-1], ..., c1), for groups of `group` values per corner.
template <typename T>
void reverse_after_first(T* values, std::size_t corners, std::size_t group) {
  for (std::size_t i = 1, j = corners - 1; i < j; ++i, --j)
    std::swap_ranges(values + i * group, values + (i + 1) * group, values + j * group);
}

// The number of values per corner of a face list property, or 0 when it is not per corner.
std::size_t values_per_corner(const Property& property, const Mesh& mesh) {
  const std::size_t faces = mesh.face_count();
  if (!property.is_list || property.list_offsets.size() != faces + 1 || faces == 0) return 0;
  const MeshView view = mesh.view();
  const std::size_t group = (property.list_offsets[1] - property.list_offsets[0]) / view.face_size(0);
  if (group == 0) return 0;
  for (std::size_t f = 0; f < faces; ++f)
    if (property.list_offsets[f + 1] - property.list_offsets[f] != group * view.face_size(f)) return 0;
  return property.list_offsets.back() == property.values.size() ? group : 0;
}

}  // namespace

void flip_corners(std::span<std::uint32_t> corner_values, std::span<const std::uint32_t> face_offsets,
                  std::span<const std::uint8_t> flip) {
  const std::size_t faces = face_offsets.empty() ? corner_values.size() / 3 : face_offsets.size() - 1;
  check_flip_size(flip.size(), faces);
  const std::size_t corners = face_offsets.empty() ? 3 * faces : face_offsets.back();
  if (corner_values.size() != corners || (face_offsets.empty() && corner_values.size() % 3 != 0))
    throw Error("flip_corners: " + std::to_string(corner_values.size()) + " values, but the faces have " +
                std::to_string(corners) + " corners");
  for (std::size_t f = 0; f < faces; ++f) {
    if (!flip[f]) continue;
    const std::size_t begin = face_begin(face_offsets, f), end = face_end(face_offsets, f);
    if (end < begin || end > corners) throw Error("flip_corners: bad offsets of face " + std::to_string(f));
    reverse_after_first(corner_values.data() + begin, end - begin, 1);
  }
}

void flip_faces(Mesh& mesh, std::span<const std::uint8_t> flip) {
  validate(mesh.view());
  check_flip_size(flip.size(), mesh.face_count());
  detail::require_per_corner(mesh.normal_indices, mesh.indices.size(), "flip_faces", "normal_indices");
  detail::require_per_corner(mesh.texcoord_indices, mesh.indices.size(), "flip_faces", "texcoord_indices");
  flip_corners(mesh.indices, mesh.face_offsets, flip);
  if (!mesh.normal_indices.empty()) flip_corners(mesh.normal_indices, mesh.face_offsets, flip);
  if (!mesh.texcoord_indices.empty()) flip_corners(mesh.texcoord_indices, mesh.face_offsets, flip);
  const MeshView view = mesh.view();
  for (Property& property : mesh.face_properties) {
    const std::size_t group = values_per_corner(property, mesh);
    if (group == 0) continue;
    for (std::size_t f = 0; f < mesh.face_count(); ++f)
      if (flip[f]) reverse_after_first(property.values.data() + property.list_offsets[f], view.face_size(f), group);
  }
}

OrientReport orient(Mesh& mesh, const OrientOptions& options) {
  Orientation orientation = orient_faces(mesh.view(), options);
  flip_faces(mesh, orientation.flip);
  return std::move(orientation.report);
}

}  // namespace nk

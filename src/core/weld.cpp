// Welding vertices: exact (equal float coordinates) and within a tolerance (uniform grid).
//
// Both rules are described in include/normalkit/weld.hpp. This file is about doing them fast:
// a soup of 5 million triangles has 15 million corners, and welding them is on the path of
// every STL read.
//
// Exact weld. Positions are keyed by the bits of their three floats, with -0.0 turned into +0.0
// so that the two zeros weld. An open-addressing table (linear probing, at most half full) maps
// a key to its new vertex; the keys of the new vertices live in one compact array, so a probe
// costs one random access to the table and one to that array, and nothing is allocated per
// vertex. Both accesses are random by nature, so the loop prefetches a vertex's slot sixteen
// vertices ahead and the key that slot names eight ahead. Before the table, 1024 buckets of the
// last vertex found (RecentPositions, in L1) answer most of a soup's repeats. The table is sized
// from the share of distinct positions in the first 64K: on the virtual machines we measured on,
// first-touching fresh memory costs more than the hashing itself (docs/io-ply-stl.md has the
// numbers).
//
// Tolerance weld. A repeat of a position gets the answer of its first occurrence, so the exact
// weld runs first and the tolerance rule only sees distinct positions. Those go through a hash
// grid of representatives with cells at least two reaches wide, so a vertex's reach touches at
// most one neighbour cell per axis (2 x 2 x 2 cells, fewer deep inside a cell); each cell holds
// a chain of its representatives, and the vertex takes the lowest new index within reach or
// becomes a representative in its own cell.
#include "normalkit/weld.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "normalkit/error.hpp"
#include "vertex_attributes.hpp"

namespace nk {
namespace {

using detail::gather;
using detail::gather_property;
using detail::mix;

constexpr std::uint32_t empty_slot = std::numeric_limits<std::uint32_t>::max();

// --- where positions come from ------------------------------------------------------------

// The weld reads positions through one of two sources: a span of Vec3, or positions inside
// records (PositionRecords, a binary file's layout). Each gives size(), at(i) for the few random
// reads, and a Cursor for the reads in order, which is all the hot loops do (no division per
// position for the records).
struct SpanSource {
  std::span<const Vec3> positions;
  std::size_t size() const { return positions.size(); }
  Vec3 at(std::size_t i) const { return positions[i]; }
  struct Cursor {
    const Vec3* next_position;
    Vec3 next() { return *next_position++; }
  };
  Cursor cursor() const { return {positions.data()}; }
};

struct RecordSource {
  PositionRecords records;
  std::size_t size() const { return records.size(); }
  Vec3 at(std::size_t i) const { return records.position(i); }
  struct Cursor {
    const std::byte* record;
    std::size_t k;
    const PositionRecords* layout;
    Vec3 next() {
      const Vec3 p = load(record + layout->offset + k * sizeof(Vec3));
      if (++k == layout->per_record) k = 0, record += layout->record_bytes;
      return p;
    }
  };
  Cursor cursor() const { return {records.data, 0, &records}; }
  static Vec3 load(const std::byte* at) {
    Vec3 p;
    std::memcpy(&p, at, sizeof(Vec3));  // records need not be aligned
    return p;
  }
};

// --- validation ---------------------------------------------------------------------------

struct Bounds {
  double min[3] = {0, 0, 0};
  double max[3] = {0, 0, 0};
  double diagonal() const {
    const double dx = max[0] - min[0], dy = max[1] - min[1], dz = max[2] - min[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  }
};

std::string describe(const Vec3& p) {
  return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) + ")";
}

template <typename Source>
void require_finite(const Source& positions) {
  auto cursor = positions.cursor();
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const Vec3 p = cursor.next();
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error("weld: position of vertex " + std::to_string(v) + " is not finite " + describe(p));
  }
}

void require_valid_tolerance(double tolerance) {
  if (!std::isfinite(tolerance) || tolerance < 0)
    throw Error("weld: tolerance must be finite and >= 0, got " + std::to_string(tolerance));
}

template <typename Source>
Bounds bounds_of(const Source& positions) {
  Bounds bounds;
  if (positions.size() == 0) return bounds;
  for (int axis = 0; axis < 3; ++axis) {
    bounds.min[axis] = std::numeric_limits<double>::infinity();
    bounds.max[axis] = -std::numeric_limits<double>::infinity();
  }
  auto cursor = positions.cursor();
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const Vec3 p = cursor.next();
    const double c[3] = {p.x, p.y, p.z};
    for (int axis = 0; axis < 3; ++axis) {
      bounds.min[axis] = std::min(bounds.min[axis], c[axis]);
      bounds.max[axis] = std::max(bounds.max[axis], c[axis]);
    }
  }
  return bounds;
}

// --- hashing ------------------------------------------------------------------------------

// A power of two at least twice `count`, so that linear probing stays short.
std::size_t table_size_for(std::size_t count) { return std::bit_ceil(std::max<std::size_t>(16, 2 * count)); }

struct PositionKey {
  std::uint32_t x, y, z;
  friend bool operator==(const PositionKey&, const PositionKey&) = default;
};

std::uint32_t float_bits(float value) {
  if (value == 0.0f) return 0;  // -0.0 welds with +0.0
  return std::bit_cast<std::uint32_t>(value);
}

PositionKey key_of(const Vec3& p) { return {float_bits(p.x), float_bits(p.y), float_bits(p.z)}; }

std::uint64_t hash_of(const PositionKey& key) {
  return mix((std::uint64_t(key.x) << 32 | key.y) ^ mix(key.z + 0x9e3779b97f4a7c15ULL));
}

// --- exact weld ---------------------------------------------------------------------------

// Open-addressing map from position key to new vertex: a table of new vertex numbers, and the
// key of each new vertex in one compact array. It doubles when half full.
class PositionTable {
 public:
  explicit PositionTable(std::size_t expected_distinct) : table_(table_size_for(expected_distinct), empty_slot) {
    keys_.reserve(expected_distinct);
  }

  // Two-stage prefetch for a lookup coming soon: `prefetch_slot` some iterations ahead, then
  // `prefetch_key` (which reads the now cached slot) a few iterations later.
  void prefetch_slot(std::uint64_t hash) const { __builtin_prefetch(&table_[hash & mask()]); }
  void prefetch_key(std::uint64_t hash) const {
    const std::uint32_t found = table_[hash & mask()];
    if (found != empty_slot) __builtin_prefetch(&keys_[found]);
  }

  // The new vertex of `key`; a new one numbered size() when the key is not there yet.
  std::uint32_t find_or_insert(const PositionKey& key, std::uint64_t hash) {
    for (std::size_t slot = hash & mask();; slot = (slot + 1) & mask()) {
      const std::uint32_t found = table_[slot];
      if (found == empty_slot) {
        const auto vertex = static_cast<std::uint32_t>(keys_.size());
        table_[slot] = vertex;
        keys_.push_back(key);
        if (2 * keys_.size() > table_.size()) grow();
        return vertex;
      }
      if (keys_[found] == key) return found;
    }
  }

  std::size_t size() const { return keys_.size(); }

 private:
  std::size_t mask() const { return table_.size() - 1; }

  void grow() {
    std::vector<std::uint32_t> bigger(2 * table_.size(), empty_slot);
    const std::size_t bigger_mask = bigger.size() - 1;
    for (std::size_t vertex = 0; vertex < keys_.size(); ++vertex) {
      std::size_t slot = hash_of(keys_[vertex]) & bigger_mask;
      while (bigger[slot] != empty_slot) slot = (slot + 1) & bigger_mask;
      bigger[slot] = static_cast<std::uint32_t>(vertex);
    }
    table_ = std::move(bigger);
  }

  std::vector<std::uint32_t> table_;
  std::vector<PositionKey> keys_;
};

// How many distinct positions to expect, from the first 64K: a soup has about one in six, a
// welded mesh all. Sizing the table right saves its regrowth, and sizing it no bigger than
// needed saves touching fresh memory, which on the virtual machines we measured on costs more
// than the hashing itself.
template <typename Source>
std::size_t estimate_distinct(const Source& positions) {
  const std::size_t sample = std::min<std::size_t>(positions.size(), 1 << 16);
  PositionTable table(sample);
  auto cursor = positions.cursor();
  for (std::size_t v = 0; v < sample; ++v) {
    const PositionKey key = key_of(cursor.next());
    table.find_or_insert(key, hash_of(key));
  }
  if (sample == 0) return 0;
  return static_cast<std::size_t>(double(table.size()) / double(sample) * double(positions.size()) * 1.25) + 16;
}

// The vertex last found for each of 1024 hash buckets (16 KiB, in L1). In a soup the corners of
// neighbouring faces repeat the same positions: on the 5.2 M sphere's soup 81% of the corners,
// and 77% on the subdivided elephant's, find their vertex here without the table's two random
// accesses (a soup has five repeats in six corners). An entry holds what the table answered for
// its key, so the weld is the same.
class RecentPositions {
 public:
  // The vertex of key if it is the one remembered in its bucket, else empty_slot.
  std::uint32_t find(const PositionKey& key, std::uint64_t hash) const {
    const Entry& entry = entries_[bucket(hash)];
    return entry.key == key ? entry.vertex : empty_slot;
  }
  void remember(const PositionKey& key, std::uint64_t hash, std::uint32_t vertex) {
    entries_[bucket(hash)] = {key, vertex};
  }

 private:
  struct Entry {
    PositionKey key{};
    std::uint32_t vertex = empty_slot;  // empty_slot: no key yet (then find answers empty_slot)
  };
  // The hash's top bits: the table uses its low ones.
  static std::size_t bucket(std::uint64_t hash) { return std::size_t(hash >> 54); }
  std::array<Entry, 1024> entries_{};
};

template <typename Source>
Weld weld_exact(const Source& positions) {
  const std::size_t count = positions.size();
  Weld weld;
  weld.remap.resize(count);
  const std::size_t expected = std::min(count, estimate_distinct(positions));
  weld.representatives.reserve(expected);
  PositionTable table(expected);
  RecentPositions recent;

  // Keys are computed `slot_lookahead` vertices early (through a cursor of their own); a ring
  // buffer holds them and their hashes until use. Keys that the recent positions hold at that
  // point are not prefetched: they will most likely be found there.
  constexpr std::size_t slot_lookahead = 16, key_lookahead = 8, ring = 16;
  static_assert(slot_lookahead <= ring && key_lookahead < slot_lookahead);
  std::array<PositionKey, ring> keys{};
  std::array<std::uint64_t, ring> hashes{};
  std::array<bool, ring> recent_ahead{};
  auto ahead = positions.cursor();
  auto look_ahead = [&](std::size_t v) {
    const std::size_t r = v % ring;
    keys[r] = key_of(ahead.next());
    hashes[r] = hash_of(keys[r]);
    recent_ahead[r] = recent.find(keys[r], hashes[r]) != empty_slot;
    if (!recent_ahead[r]) table.prefetch_slot(hashes[r]);
  };
  for (std::size_t v = 0; v < std::min(count, slot_lookahead); ++v) look_ahead(v);

  for (std::size_t v = 0; v < count; ++v) {
    const std::size_t soon = (v + key_lookahead) % ring;
    if (v + key_lookahead < count && !recent_ahead[soon]) table.prefetch_key(hashes[soon]);
    const PositionKey key = keys[v % ring];
    const std::uint64_t hash = hashes[v % ring];
    if (v + slot_lookahead < count) look_ahead(v + slot_lookahead);
    std::uint32_t vertex = recent.find(key, hash);
    if (vertex == empty_slot) {
      const std::size_t before = table.size();
      vertex = table.find_or_insert(key, hash);
      if (table.size() != before) weld.representatives.push_back(static_cast<std::uint32_t>(v));
      recent.remember(key, hash, vertex);
    }
    weld.remap[v] = vertex;
  }
  return weld;
}

// --- tolerance weld -----------------------------------------------------------------------

struct Cell {
  std::int64_t x, y, z;
  friend bool operator==(const Cell&, const Cell&) = default;
};

std::uint64_t hash_of(const Cell& cell) {
  return mix(std::uint64_t(cell.x) * 0x9e3779b97f4a7c15ULL ^ std::uint64_t(cell.y) * 0xc2b2ae3d27d4eb4fULL ^
             std::uint64_t(cell.z) * 0x165667b19e3779f9ULL);
}

// Where a point lies along one axis of the grid: its cell, and which neighbour cells the ball
// of radius `reach` around it can touch. Cells are at least two reaches wide, so the ball
// touches at most one neighbour per axis, and none when the point is deep inside its cell.
// `slack` widens the test by more than the rounding error of the division, so a point exactly
// at the reach is never missed.
struct AxisPlace {
  std::int64_t cell;
  bool lower, upper;
};

AxisPlace place_on_axis(double offset_from_min, double cell_size, double reach_in_cells) {
  // Clamping keeps cell numbers in range for absurdly small tolerances (below ~1e-18 of the
  // diagonal); it only makes the search slower, never wrong, since then both neighbours are
  // searched and clamped points share a cell.
  constexpr double limit = 4.0e18;
  const double scaled = offset_from_min / cell_size;
  if (!(scaled < limit)) return {static_cast<std::int64_t>(limit), true, true};
  const double cell = std::floor(scaled);
  const double within = scaled - cell;
  const double slack = 1e-9 + scaled * 1e-15;
  return {static_cast<std::int64_t>(cell), within < reach_in_cells + slack, within >= 1 - reach_in_cells - slack};
}

// A hash grid of representatives: an open-addressing table from cell to a chain of the
// representatives in it, newest first.
class Grid {
 public:
  Grid(std::size_t expected, const Bounds& bounds, double cell_size, double reach)
      : bounds_(bounds),
        cell_size_(cell_size),
        reach_in_cells_(reach / cell_size),
        table_(table_size_for(expected), empty_slot) {}

  std::array<AxisPlace, 3> place_of(const Vec3& p) const {
    return {place_on_axis(double(p.x) - bounds_.min[0], cell_size_, reach_in_cells_),
            place_on_axis(double(p.y) - bounds_.min[1], cell_size_, reach_in_cells_),
            place_on_axis(double(p.z) - bounds_.min[2], cell_size_, reach_in_cells_)};
  }

  // Newest representative in `cell`, or empty_slot when there is none; older ones follow
  // through next_in_cell().
  std::uint32_t newest_in(const Cell& cell) const {
    for (std::size_t slot = hash_of(cell) & mask();; slot = (slot + 1) & mask()) {
      const std::uint32_t found = table_[slot];
      if (found == empty_slot) return empty_slot;
      if (cells_[found].cell == cell) return cells_[found].newest;
    }
  }
  std::uint32_t next_in_cell(std::uint32_t representative) const { return next_in_cell_[representative]; }

  // Adds representatives in increasing order: `representative` must be the count so far.
  void add(const Cell& cell, std::uint32_t representative) {
    std::size_t slot = hash_of(cell) & mask();
    for (;; slot = (slot + 1) & mask()) {
      const std::uint32_t found = table_[slot];
      if (found == empty_slot) break;
      if (cells_[found].cell == cell) {
        next_in_cell_.push_back(cells_[found].newest);
        cells_[found].newest = representative;
        return;
      }
    }
    table_[slot] = static_cast<std::uint32_t>(cells_.size());
    cells_.push_back({cell, representative});
    next_in_cell_.push_back(empty_slot);
    if (2 * cells_.size() > table_.size()) grow();
  }

 private:
  struct Entry {
    Cell cell;
    std::uint32_t newest;
  };
  std::size_t mask() const { return table_.size() - 1; }
  void grow() {
    std::vector<std::uint32_t> bigger(2 * table_.size(), empty_slot);
    const std::size_t bigger_mask = bigger.size() - 1;
    for (std::size_t index = 0; index < cells_.size(); ++index) {
      std::size_t slot = hash_of(cells_[index].cell) & bigger_mask;
      while (bigger[slot] != empty_slot) slot = (slot + 1) & bigger_mask;
      bigger[slot] = static_cast<std::uint32_t>(index);
    }
    table_ = std::move(bigger);
  }

  Bounds bounds_;
  double cell_size_;
  double reach_in_cells_;
  std::vector<std::uint32_t> table_;
  std::vector<Entry> cells_;
  std::vector<std::uint32_t> next_in_cell_;  // representative -> next older one in its cell
};

double squared_distance(const Vec3& a, const Vec3& b) {
  const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = double(a.z) - b.z;
  return dx * dx + dy * dy + dz * dz;
}

// The neighbour offsets along one axis that the ball around a point can reach.
std::array<int, 3> offsets_to_search(const AxisPlace& place, int& count) {
  std::array<int, 3> offsets{};
  count = 0;
  if (place.lower) offsets[count++] = -1;
  offsets[count++] = 0;
  if (place.upper) offsets[count++] = 1;
  return offsets;
}

// Cells two reaches wide at least; wider when the tolerance is far below the spacing of the
// points, so that a query finds its few neighbours in one or two occupied cells instead of
// probing eight empty ones (each a cache miss). diagonal / sqrt(count) is about the spacing of
// points on a surface, the common case (meshes and scans of surfaces).
double cell_size_for(std::size_t count, const Bounds& bounds, double reach) {
  const double spacing = bounds.diagonal() / std::sqrt(double(std::max<std::size_t>(count, 1)));
  return std::max(2 * reach, 2 * spacing);
}

// The first-come rule on distinct positions, in their order.
Weld weld_within(std::span<const Vec3> positions, const Bounds& bounds, double reach) {
  const std::size_t count = positions.size();
  const double reach_squared = reach * reach;
  Weld weld;
  weld.remap.resize(count);
  Grid grid(count / 4, bounds, cell_size_for(count, bounds, reach), reach);

  for (std::size_t v = 0; v < count; ++v) {
    const Vec3& p = positions[v];
    const std::array<AxisPlace, 3> place = grid.place_of(p);
    int nx = 0, ny = 0, nz = 0;
    const std::array<int, 3> ox = offsets_to_search(place[0], nx), oy = offsets_to_search(place[1], ny),
                             oz = offsets_to_search(place[2], nz);
    std::uint32_t best = empty_slot;
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j)
        for (int k = 0; k < nz; ++k) {
          // Cells are clamped to [0, 4e18], so neighbours cannot overflow; cell -1 is never occupied.
          const Cell cell{place[0].cell + ox[i], place[1].cell + oy[j], place[2].cell + oz[k]};
          for (std::uint32_t r = grid.newest_in(cell); r != empty_slot; r = grid.next_in_cell(r)) {
            if (r < best && squared_distance(p, positions[weld.representatives[r]]) <= reach_squared) best = r;
          }
        }
    if (best == empty_slot) {
      best = static_cast<std::uint32_t>(weld.representatives.size());
      weld.representatives.push_back(static_cast<std::uint32_t>(v));
      grid.add({place[0].cell, place[1].cell, place[2].cell}, best);
    }
    weld.remap[v] = best;
  }
  return weld;
}

// Repeats of a position get the answer of its first occurrence: the representatives within
// reach then are the same ones, plus newer ones with higher numbers that the lowest-number rule
// ignores. So the tolerance rule runs on the distinct positions only (a sixth of a soup's
// corners) and the two welds are composed.
template <typename Source>
Weld weld_tolerant(const Source& positions, const Bounds& bounds, double reach) {
  Weld exact = weld_exact(positions);
  std::vector<Vec3> distinct;
  distinct.reserve(exact.representatives.size());
  for (const std::uint32_t old_vertex : exact.representatives) distinct.push_back(positions.at(old_vertex));
  const Weld within = weld_within(distinct, bounds, reach);
  for (std::uint32_t& vertex : exact.remap) vertex = within.remap[vertex];
  std::vector<std::uint32_t> representatives;
  representatives.reserve(within.representatives.size());
  for (const std::uint32_t distinct_vertex : within.representatives)
    representatives.push_back(exact.representatives[distinct_vertex]);
  exact.representatives = std::move(representatives);
  return exact;
}

// --- carrying attributes ------------------------------------------------------------------

void require_per_vertex(const Property& property, std::size_t vertex_count) {
  if (!property.is_list && property.values.size() != vertex_count)
    throw Error("apply_weld: vertex property '" + property.name + "' has " + std::to_string(property.values.size()) +
                " values, but there are " + std::to_string(vertex_count) + " vertices");
  if (property.is_list && !detail::holds_one_per_element(property, vertex_count))
    throw Error("apply_weld: vertex list property '" + property.name + "' does not hold one list per vertex");
}

// The weld of either source (weld_vertices).
template <typename Source>
Weld weld_source(const Source& positions, const WeldOptions& options) {
  require_valid_tolerance(options.tolerance);
  if (positions.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error("weld: " + std::to_string(positions.size()) + " vertices do not fit 32-bit indices");
  require_finite(positions);
  if (options.tolerance == 0) return weld_exact(positions);
  const Bounds bounds = bounds_of(positions);
  const double reach = options.tolerance * bounds.diagonal();
  // All positions equal (or one vertex): the diagonal is zero and only equal positions exist.
  if (!(reach > 0) || !std::isfinite(reach)) return weld_exact(positions);
  return weld_tolerant(positions, bounds, reach);
}

}  // namespace

Weld weld_vertices(std::span<const Vec3> positions, const WeldOptions& options) {
  return weld_source(SpanSource{positions}, options);
}

Weld weld_position_records(const PositionRecords& positions, const WeldOptions& options) {
  const bool fits =
      positions.per_record > 0 && positions.record_bytes >= positions.offset + positions.per_record * sizeof(Vec3);
  if (positions.records > 0 && !fits)
    throw Error("weld: records of " + std::to_string(positions.record_bytes) + " bytes cannot hold " +
                std::to_string(positions.per_record) + " positions from byte " + std::to_string(positions.offset));
  return weld_source(RecordSource{positions}, options);
}

void apply_weld(const Weld& weld, Mesh& mesh) {
  const std::size_t vertex_count = mesh.positions.size();
  if (weld.remap.size() != vertex_count)
    throw Error("apply_weld: the weld has " + std::to_string(weld.remap.size()) + " entries, but the mesh has " +
                std::to_string(vertex_count) + " vertices");
  for (std::size_t corner = 0; corner < mesh.indices.size(); ++corner) {
    if (mesh.indices[corner] >= vertex_count)
      throw Error("apply_weld: index of corner " + std::to_string(corner) + " is " +
                  std::to_string(mesh.indices[corner]) + ", but there are " + std::to_string(vertex_count) +
                  " vertices");
  }
  for (const std::uint32_t old_vertex : weld.representatives) {
    if (old_vertex >= vertex_count) throw Error("apply_weld: representative out of range");
  }
  for (const Property& property : mesh.vertex_properties) require_per_vertex(property, vertex_count);
  // Validation is done; from here nothing throws except allocation.
  for (Property& property : mesh.vertex_properties) gather_property(property, weld.representatives);
  if (mesh.has_per_vertex_normals()) mesh.normals = gather(mesh.normals, weld.representatives);
  if (mesh.texcoord_indices.empty() && mesh.texcoords.size() == vertex_count)
    mesh.texcoords = gather(mesh.texcoords, weld.representatives);
  mesh.positions = gather(mesh.positions, weld.representatives);
  for (std::uint32_t& index : mesh.indices) index = weld.remap[index];
}

}  // namespace nk

// Tests of nk::weld_vertices, nk::weld_position_records and nk::apply_weld: exact welding
// (including the two zeros), the tolerance boundary, first-come order, idempotence, a cube soup,
// positions read in place from records of several layouts, and every error.
#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/weld.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

using Indices = std::vector<std::uint32_t>;

using nk::test::error_of;

// The 12 triangles of the unit cube as a soup: 36 corners, each corner position stored again.
std::vector<Vec3> cube_soup() {
  const Vec3 corner[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const std::uint32_t triangles[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                          {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::vector<Vec3> soup;
  for (const auto& triangle : triangles)
    for (const std::uint32_t v : triangle) soup.push_back(corner[v]);
  return soup;
}

TEST(Weld, EmptyInput) {
  const Weld weld = weld_vertices({});
  EXPECT_TRUE(weld.remap.empty());
  EXPECT_TRUE(weld.representatives.empty());
  EXPECT_EQ(weld.merged(), 0u);
}

TEST(Weld, ExactMergesEqualPositionsInOrderOfFirstOccurrence) {
  const std::vector<Vec3> positions = {{1, 2, 3}, {4, 5, 6}, {1, 2, 3}, {7, 8, 9}, {4, 5, 6}, {1, 2, 3.0000002f}};
  const Weld weld = weld_vertices(positions);
  EXPECT_EQ(weld.remap, (Indices{0, 1, 0, 2, 1, 3}));
  EXPECT_EQ(weld.representatives, (Indices{0, 1, 3, 5}));
  EXPECT_EQ(weld.merged(), 2u);
}

TEST(Weld, ExactTreatsPlusAndMinusZeroAsEqual) {
  const std::vector<Vec3> positions = {
      {0.0f, -0.0f, 1}, {-0.0f, 0.0f, 1}, {-0.0f, -0.0f, 1}, {0, 0, -1}, {0, -0.0f, -1}};
  const Weld weld = weld_vertices(positions);
  EXPECT_EQ(weld.remap, (Indices{0, 0, 0, 1, 1}));
  EXPECT_EQ(weld.representatives, (Indices{0, 3}));
}

TEST(Weld, ExactKeepsNeighbouringFloatsApart) {
  const float x = 1.0f, next = std::nextafter(1.0f, 2.0f);
  const std::vector<Vec3> positions = {{x, x, x}, {next, x, x}, {x, next, x}, {x, x, next}, {x, x, x}};
  const Weld weld = weld_vertices(positions);
  EXPECT_EQ(weld.remap, (Indices{0, 1, 2, 3, 0}));
}

TEST(Weld, CubeSoupWeldsTo8Vertices) {
  const std::vector<Vec3> soup = cube_soup();
  ASSERT_EQ(soup.size(), 36u);
  const Weld weld = weld_vertices(soup);
  ASSERT_EQ(weld.representatives.size(), 8u);
  EXPECT_EQ(weld.merged(), 28u);
  for (std::size_t v = 0; v < soup.size(); ++v) EXPECT_EQ(soup[weld.representatives[weld.remap[v]]], soup[v]) << v;
  // First occurrences: corners 0, 2, 1 of the first triangle, then 3, then 4 5 6, then 7.
  EXPECT_EQ(weld.representatives, (Indices{0, 1, 2, 4, 6, 7, 8, 11}));
  // The same with a tolerance smaller than the edge gives the same answer.
  const Weld within = weld_vertices(soup, {.tolerance = 0.1});
  EXPECT_EQ(within.remap, weld.remap);
  EXPECT_EQ(within.representatives, weld.representatives);
}

TEST(Weld, IsIdempotent) {
  std::vector<Vec3> soup = cube_soup();
  for (const double tolerance : {0.0, 0.01}) {
    const Weld first = weld_vertices(soup, {.tolerance = tolerance});
    std::vector<Vec3> welded;
    for (const std::uint32_t old_vertex : first.representatives) welded.push_back(soup[old_vertex]);
    const Weld second = weld_vertices(welded, {.tolerance = tolerance});
    EXPECT_EQ(second.merged(), 0u) << tolerance;
    Indices identity(welded.size());
    for (std::size_t v = 0; v < identity.size(); ++v) identity[v] = std::uint32_t(v);
    EXPECT_EQ(second.remap, identity);
    EXPECT_EQ(second.representatives, identity);
  }
}

// The bounding box runs from 0 to 4 along x only, so its diagonal is 4 and a relative tolerance
// of 1/16 reaches exactly 0.25. All numbers here are exact in float and double.
TEST(Weld, ToleranceBoundaryMergesAtExactlyTheDistance) {
  const float just_above = std::nextafter(0.25f, 1.0f);
  {
    const Weld weld = weld_vertices(std::vector<Vec3>{{0, 0, 0}, {0.25f, 0, 0}, {4, 0, 0}}, {.tolerance = 1.0 / 16});
    EXPECT_EQ(weld.remap, (Indices{0, 0, 1}));
  }
  {
    const Weld weld =
        weld_vertices(std::vector<Vec3>{{0, 0, 0}, {just_above, 0, 0}, {4, 0, 0}}, {.tolerance = 1.0 / 16});
    EXPECT_EQ(weld.remap, (Indices{0, 1, 2}));
  }
  // Distance is Euclidean, not per axis: (0.25, 0.25, 0) is 0.354 from the origin and stays
  // apart, (0.2, 0, 0) joins. The box is 4 x 0.25, so the reach is 0.25 up to rounding.
  {
    const double diagonal = std::sqrt(16.0 + 0.0625);
    const Weld weld = weld_vertices(std::vector<Vec3>{{0, 0, 0}, {0.25f, 0.25f, 0}, {4, 0, 0}, {0.2f, 0, 0}},
                                    {.tolerance = 0.25 / diagonal});
    EXPECT_EQ(weld.remap, (Indices{0, 1, 2, 0}));
  }
}

TEST(Weld, ToleranceIsFirstComeAndNotTransitive) {
  // a=0, b=0.2, c=0.4 on a line with reach 0.25: b joins a; c is 0.4 from a (the only
  // representative nearby) and stays separate, although it is within reach of b.
  const std::vector<Vec3> line = {{0, 0, 0}, {0.2f, 0, 0}, {0.4f, 0, 0}, {4, 0, 0}};
  const Weld weld = weld_vertices(line, {.tolerance = 1.0 / 16});
  EXPECT_EQ(weld.remap, (Indices{0, 0, 1, 2}));
  EXPECT_EQ(weld.representatives, (Indices{0, 2, 3}));
  // Order matters: starting from b, both a and c join it.
  const std::vector<Vec3> reordered = {{0.2f, 0, 0}, {0, 0, 0}, {0.4f, 0, 0}, {4, 0, 0}};
  const Weld other = weld_vertices(reordered, {.tolerance = 1.0 / 16});
  EXPECT_EQ(other.remap, (Indices{0, 0, 0, 1}));
}

TEST(Weld, ToleranceTakesTheLowestRepresentativeWithinReach) {
  // Representatives 0 (x=0) and 1 (x=0.3); a vertex at 0.16 is within 0.25 of both and joins 0,
  // although 1 is nearer.
  const std::vector<Vec3> positions = {{0, 0, 0}, {0.3f, 0, 0}, {0.16f, 0, 0}, {4, 0, 0}};
  const Weld weld = weld_vertices(positions, {.tolerance = 1.0 / 16});
  EXPECT_EQ(weld.remap, (Indices{0, 1, 0, 2}));
}

TEST(Weld, ToleranceAcrossCellBordersAndNegativeCoordinates) {
  // Pairs straddling cell borders in every axis, with the box starting at negative coordinates.
  std::vector<Vec3> positions;
  for (int i = 0; i < 50; ++i) {
    const float base = -10.0f + 0.5f * float(i);
    positions.push_back({base, -base, base * 0.5f});
    positions.push_back({base + 0.001f, -base - 0.001f, base * 0.5f + 0.001f});
  }
  const Weld weld = weld_vertices(positions, {.tolerance = 0.0001});
  ASSERT_EQ(weld.representatives.size(), 50u);
  for (std::uint32_t i = 0; i < 50; ++i) {
    EXPECT_EQ(weld.remap[2 * i], i);
    EXPECT_EQ(weld.remap[2 * i + 1], i);
  }
}

TEST(Weld, ToleranceWithAllPositionsEqual) {
  const Weld weld = weld_vertices(std::vector<Vec3>{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, {.tolerance = 0.5});
  EXPECT_EQ(weld.remap, (Indices{0, 0, 0}));
}

TEST(Weld, TinyToleranceStillFindsEqualPositions) {
  // 1e-30 of the diagonal: cell coordinates are clamped, equal positions still weld.
  const Weld weld = weld_vertices(std::vector<Vec3>{{0, 0, 0}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}}, {.tolerance = 1e-30});
  EXPECT_EQ(weld.remap, (Indices{0, 1, 0, 1}));
}

TEST(Weld, IcosphereSoupWeldsBackToTheIcosphere) {
  const Mesh sphere = icosphere(4);
  std::vector<Vec3> soup;
  for (const std::uint32_t index : sphere.indices) soup.push_back(sphere.positions[index]);
  for (const double tolerance : {0.0, 1e-4}) {
    const Weld weld = weld_vertices(soup, {.tolerance = tolerance});
    // icosphere numbers vertices in order of first use by the faces, as the weld does.
    ASSERT_EQ(weld.representatives.size(), sphere.positions.size()) << tolerance;
    for (std::size_t corner = 0; corner < soup.size(); ++corner) ASSERT_EQ(weld.remap[corner], sphere.indices[corner]);
  }
}

TEST(Weld, RejectsNonFinitePositionsNamingTheVertex) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(error_of([&] {
              weld_vertices(std::vector<Vec3>{{0, 0, 0}, {1, 1, 1}, {0, nan, 0}});
            }),
            "weld: position of vertex 2 is not finite (0.000000, nan, 0.000000)");
  EXPECT_EQ(error_of([&] {
              weld_vertices(std::vector<Vec3>{{-inf, 0, 0}}, {.tolerance = 0.1});
            }),
            "weld: position of vertex 0 is not finite (-inf, 0.000000, 0.000000)");
}

TEST(Weld, RejectsBadTolerances) {
  const std::vector<Vec3> positions = {{0, 0, 0}};
  EXPECT_EQ(error_of([&] { weld_vertices(positions, {.tolerance = -0.5}); }),
            "weld: tolerance must be finite and >= 0, got -0.500000");
  EXPECT_EQ(error_of([&] { weld_vertices(positions, {.tolerance = std::numeric_limits<double>::infinity()}); }),
            "weld: tolerance must be finite and >= 0, got inf");
  EXPECT_EQ(error_of([&] { weld_vertices(positions, {.tolerance = std::nan("")}); }),
            "weld: tolerance must be finite and >= 0, got nan");
  EXPECT_NO_THROW(weld_vertices(positions, {.tolerance = -0.0}));
}

// The positions laid into records of `record_bytes` bytes, `per_record` positions from byte
// `offset` of each, every other byte 0xA5 (so a read of the wrong bytes shows).
std::vector<std::byte> as_records(const std::vector<Vec3>& positions, std::size_t record_bytes, std::size_t offset,
                                  std::size_t per_record) {
  const std::size_t records = (positions.size() + per_record - 1) / per_record;
  std::vector<std::byte> bytes(records * record_bytes + 1, std::byte{0xA5});
  for (std::size_t i = 0; i < positions.size(); ++i)
    std::memcpy(bytes.data() + 1 + (i / per_record) * record_bytes + offset + (i % per_record) * sizeof(Vec3),
                &positions[i], sizeof(Vec3));
  return bytes;  // from byte 1: unaligned
}

TEST(WeldPositionRecords, TheSameWeldAsTheSpanInEveryLayout) {
  const Mesh sphere = icosphere(4);
  std::vector<Vec3> soup;
  for (const std::uint32_t index : sphere.indices) soup.push_back(sphere.positions[index]);
  struct Layout {
    std::size_t record_bytes, offset, per_record;
  };
  for (const Layout layout : {Layout{50, 12, 3}, Layout{16, 4, 1}, Layout{30, 3, 2}, Layout{12, 0, 1}}) {
    const std::vector<std::byte> bytes = as_records(soup, layout.record_bytes, layout.offset, layout.per_record);
    const PositionRecords records{bytes.data() + 1, soup.size() / layout.per_record, layout.record_bytes, layout.offset,
                                  layout.per_record};
    ASSERT_EQ(records.size(), soup.size());
    for (const double tolerance : {0.0, 1e-4, 0.05}) {
      SCOPED_TRACE(testing::Message() << "record " << layout.record_bytes << " tolerance " << tolerance);
      const Weld expected = weld_vertices(soup, {.tolerance = tolerance});
      const Weld weld = weld_position_records(records, {.tolerance = tolerance});
      EXPECT_EQ(weld.remap, expected.remap);
      EXPECT_EQ(weld.representatives, expected.representatives);
    }
  }
  EXPECT_EQ(weld_position_records({}).remap.size(), 0u);
}

TEST(WeldPositionRecords, RejectsRecordsTooSmallAndNonFinitePositions) {
  const std::vector<std::byte> bytes(100);
  EXPECT_EQ(error_of([&] {
              weld_position_records({bytes.data(), 2, 30, 12, 2});
            }),
            "weld: records of 30 bytes cannot hold 2 positions from byte 12");
  EXPECT_EQ(error_of([&] {
              weld_position_records({bytes.data(), 2, 30, 0, 0});
            }),
            "weld: records of 30 bytes cannot hold 0 positions from byte 0");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<std::byte> records = as_records({{0, 0, 0}, {1, 2, 3}, {4, nan, 6}}, 50, 12, 3);
  EXPECT_EQ(error_of([&] {
              weld_position_records({records.data() + 1, 1, 50, 12, 3});
            }),
            "weld: position of vertex 2 is not finite (4.000000, nan, 6.000000)");
}

TEST(ApplyWeld, CarriesPerVertexAttributesOfRepresentatives) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 3, 2, 5, 4};
  mesh.normals = {{0, 0, 1}, {0, 0, 2}, {0, 0, 3}, {0, 0, 4}, {0, 0, 5}, {0, 0, 6}};
  mesh.texcoords = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}};
  Property quality{
      .name = "quality", .type = ScalarType::UInt8, .values = {10, 11, 12, 13, 14, 15}, .list_offsets = {}};
  Property lists{.name = "tags",
                 .type = ScalarType::Int32,
                 .is_list = true,
                 .values = {1, 2, 3, 4, 5, 6, 7},
                 .list_offsets = {0, 1, 3, 3, 4, 6, 7}};
  mesh.vertex_properties = {quality, lists};
  const Weld weld = weld_vertices(mesh.positions);
  EXPECT_EQ(weld.remap, (Indices{0, 1, 0, 2, 1, 2}));
  apply_weld(weld, mesh);
  EXPECT_EQ(mesh.positions, (std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 0, 2, 1}));
  EXPECT_EQ(mesh.normals, (std::vector<Vec3>{{0, 0, 1}, {0, 0, 2}, {0, 0, 4}}));
  EXPECT_EQ(mesh.texcoords, (std::vector<Vec2>{{0, 0}, {1, 0}, {3, 0}}));
  EXPECT_EQ(mesh.vertex_properties[0].values, (std::vector<double>{10, 11, 13}));
  EXPECT_EQ(mesh.vertex_properties[1].values, (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(mesh.vertex_properties[1].list_offsets, (Indices{0, 1, 3, 4}));
}

TEST(ApplyWeld, LeavesPerCornerAttributesAlone) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}};
  mesh.indices = {0, 1, 2, 3, 2, 1};
  mesh.normals = {{0, 0, 1}, {0, 0, -1}};
  mesh.normal_indices = {0, 0, 0, 1, 1, 1};
  apply_weld(weld_vertices(mesh.positions), mesh);
  EXPECT_EQ(mesh.indices, (Indices{0, 1, 2, 0, 2, 1}));
  EXPECT_EQ(mesh.normals.size(), 2u);
  EXPECT_EQ(mesh.normal_indices, (Indices{0, 0, 0, 1, 1, 1}));
}

TEST(ApplyWeld, RejectsMismatchedInput) {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2};
  const Weld weld = weld_vertices(mesh.positions);
  Mesh bigger = mesh;
  bigger.positions.push_back({5, 5, 5});
  EXPECT_EQ(error_of([&] { apply_weld(weld, bigger); }),
            "apply_weld: the weld has 3 entries, but the mesh has 4 vertices");
  Mesh bad_index = mesh;
  bad_index.indices[1] = 3;
  EXPECT_EQ(error_of([&] { apply_weld(weld, bad_index); }),
            "apply_weld: index of corner 1 is 3, but there are 3 vertices");
  Mesh bad_property = mesh;
  bad_property.vertex_properties.push_back({.name = "red", .values = {1, 2}, .list_offsets = {}});
  EXPECT_EQ(error_of([&] { apply_weld(weld, bad_property); }),
            "apply_weld: vertex property 'red' has 2 values, but there are 3 vertices");
  EXPECT_EQ(bad_property.positions, mesh.positions);  // unchanged on error
}

}  // namespace
}  // namespace nk

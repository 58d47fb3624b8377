// The parallel ascii STL read (src/io/stl.cpp, io::read_stl_in_chunks): every layout the
// sequential reader accepts in one solid gives its mesh, field for field, in any number of
// pieces, several solids included; every error is declined, and read_stl then reports the
// sequential reader's error at its line.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <tbb/global_control.h>

#include "../../src/io/io_common.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

// Every field the STL reader fills.
void expect_same_stl_mesh(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.face_offsets, b.face_offsets);
  EXPECT_EQ(a.comments, b.comments);
  EXPECT_EQ(a.source_encoding, b.source_encoding);
  EXPECT_EQ(a.face_properties.size(), b.face_properties.size());
  EXPECT_EQ(a.vertex_properties.size(), b.vertex_properties.size());
}

// How an ascii STL of icosphere(subdivisions) is spelled: exporters differ in case, line ends,
// indentation, how many facets share a line, signs and exponents, the solid's name, and whether
// the facets come in several solids (a new one every 700 facets, every third without a name).
struct StlStyle {
  bool upper = false, crlf = false, tabs = false, one_line_per_facet = false, plus_signs = false, exponents = false,
       blank_lines = false, name = true, repeat_name = true, trailing_space = false, solids = false;
  int subdivisions = 4;
};

std::string stl_text(const StlStyle& style) {
  const Mesh sphere = icosphere(style.subdivisions);
  const std::string eol = style.crlf ? "\r\n" : "\n";
  const std::string indent = style.tabs ? "\t" : "  ";
  const std::string end_line = style.one_line_per_facet ? " " : eol;
  auto keyword = [&](std::string word) {
    if (style.upper)
      std::transform(word.begin(), word.end(), word.begin(),
                     [](char c) { return char(c - 32 * (c >= 'a' && c <= 'z')); });
    return word;
  };
  std::ostringstream out;
  out.precision(9);
  if (style.exponents) out.setf(std::ios::scientific);
  auto number = [&](float value) {
    if (style.plus_signs && value >= 0) out << '+';
    out << value;
  };
  auto vector = [&](const Vec3& v) { number(v.x), out << ' ', number(v.y), out << ' ', number(v.z); };
  out << keyword("solid") << (style.name ? "  a sphere  " : "") << eol;
  for (std::size_t f = 0; f < sphere.face_count(); ++f) {
    const Vec3* p[3] = {&sphere.positions[sphere.indices[3 * f]], &sphere.positions[sphere.indices[3 * f + 1]],
                        &sphere.positions[sphere.indices[3 * f + 2]]};
    out << indent << keyword("facet") << ' ' << keyword("normal") << ' ';
    vector(*p[0]);
    out << end_line << indent << indent << keyword("outer") << ' ' << keyword("loop") << end_line;
    for (const Vec3* corner : p) {
      out << indent << indent << indent << keyword("vertex") << ' ';
      vector(*corner);
      out << (style.trailing_space ? "  " : "") << end_line;
    }
    out << indent << indent << keyword("endloop") << end_line << indent << keyword("endfacet") << eol;
    if (style.blank_lines && f % 97 == 0) out << eol << "   " << eol;
    if (style.solids && f % 700 == 699) {
      const std::size_t solid = f / 700 + 1;
      out << keyword("endsolid") << " part " << solid - 1 << eol << keyword("solid");
      if (solid % 3 != 0) out << " part " << solid;
      out << eol;
    }
  }
  out << keyword("endsolid") << (style.name && style.repeat_name ? " a sphere" : "") << eol;
  if (style.blank_lines) out << eol << "  \t" << eol;
  return out.str();
}

std::optional<Mesh> stl_in_chunks(const std::string& text, std::size_t chunks, const ReadOptions& options = {}) {
  return io::read_stl_in_chunks(text, "t.stl", chunks, options);
}

TEST(StlInChunks, EveryLayoutGivesTheSequentialMesh) {
  for (int layout = 0; layout < 1024; layout += 31) {  // 34 of the 1024 combinations
    StlStyle style;
    style.upper = layout & 1, style.crlf = layout & 2, style.tabs = layout & 4, style.one_line_per_facet = layout & 8;
    style.plus_signs = layout & 16, style.exponents = layout & 32, style.blank_lines = layout & 64;
    style.name = !(layout & 128), style.repeat_name = !(layout & 256), style.trailing_space = layout & 512;
    style.solids = (layout / 31) % 2 == 1;
    const std::string text = stl_text(style);
    for (const bool weld : {true, false}) {
      const Mesh sequential = read_stl(text, "t.stl", {.weld_stl = weld});
      EXPECT_EQ(sequential.face_count(), 5120u);
      // Solids start after facets 699, 1399, ..., 4899; parts 3 and 6 have no name.
      EXPECT_EQ(sequential.comments.size(), (style.name ? 1u : 0u) + (style.solids ? 5u : 0u));
      for (const std::size_t chunks : {1, 2, 13, 64}) {
        SCOPED_TRACE("layout " + std::to_string(layout) + ", weld " + std::to_string(weld) + ", " +
                     std::to_string(chunks) + " pieces");
        const std::optional<Mesh> parallel = stl_in_chunks(text, chunks, {.weld_stl = weld});
        ASSERT_TRUE(parallel.has_value());
        expect_same_stl_mesh(*parallel, sequential);
      }
    }
  }
}

// Three facets in 64 pieces: most pieces hold no line that starts a facet, and so belong to the
// run before them.
TEST(StlInChunks, PiecesWithoutAFacetBelongToTheRunBefore) {
  const std::string text =
      "solid tiny\n"
      "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
      "facet normal 0 0 1 outer loop\nvertex 1 0 0\nvertex 1 1 0 vertex 0 1 0 endloop\nendfacet\n"
      "  facet normal 0 0 1\nouter loop vertex 0 0 0\nvertex 0 1 0\nvertex -1 0 0\nendloop endfacet endsolid tiny\n";
  const Mesh sequential = read_stl(text, "t.stl");
  ASSERT_EQ(sequential.positions.size(), 5u);
  EXPECT_EQ(sequential.indices, (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2, 0, 2, 4}));
  for (std::size_t chunks = 1; chunks <= 64; ++chunks) {
    const std::optional<Mesh> parallel = stl_in_chunks(text, chunks);
    ASSERT_TRUE(parallel.has_value()) << chunks;
    expect_same_stl_mesh(*parallel, sequential);
  }
}

// Every error is declined; the sequential reader reports it at its line, as before.
TEST(StlInChunks, ErrorsAreLeftToTheSequentialReader) {
  StlStyle style;
  style.subdivisions = 2;
  const std::string good = stl_text(style);
  const std::size_t last_facet = good.rfind("  facet");
  const std::string two_solids = good +
                                 "solid second\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                 "vertex 0 1 0\nendloop\nendfacet\nendsolid second\n";
  EXPECT_EQ(read_stl(two_solids, "t.stl").comments, (std::vector<std::string>{"a sphere", "second"}));
  for (const std::size_t chunks : {1, 3, 16}) {
    const std::optional<Mesh> parallel = stl_in_chunks(two_solids, chunks);
    ASSERT_TRUE(parallel.has_value());
    expect_same_stl_mesh(*parallel, read_stl(two_solids, "t.stl"));
  }
  // Line 2 + 7 * 100 holds facet 100's "facet normal"; line 2 + 7 * 100 + 2 its first vertex.
  const std::size_t facet_100 = [&] {
    std::size_t at = 0;
    for (int line = 1; line < 2 + 7 * 100; ++line) at = good.find('\n', at) + 1;
    return at;
  }();
  ASSERT_EQ(good.substr(facet_100, 7), "  facet");
  const std::size_t vertex_100 = good.find("vertex", facet_100);
  auto replaced = [&](std::size_t at, std::size_t length, const std::string& with) {
    std::string text = good;
    return text.replace(at, length, with);
  };
  const std::size_t x_end = good.find(' ', vertex_100 + 7);
  const std::size_t third_vertex = good.find("vertex", good.find("vertex", vertex_100 + 1) + 1);
  const std::pair<std::string, std::string> cases[] = {
      {replaced(vertex_100 + 7, x_end - vertex_100 - 7, "zero"),
       "t.stl:704: expected a number (vertex x), found 'zero'"},
      {replaced(vertex_100 + 7, x_end - vertex_100 - 7, "1e39"),
       "t.stl:704: vertex x '1e39' is out of range for a float"},
      {replaced(vertex_100 + 7, x_end - vertex_100 - 7, "inf"),
       "t.stl:704: vertex 0 of facet 100 is not finite (inf, "},
      {replaced(vertex_100, 6, "vertx"), "t.stl:704: expected 'vertex' or 'endloop', found 'vertx'"},
      {replaced(good.find("outer loop", facet_100), 10, "outer lop"), "t.stl:703: expected 'loop', found 'lop'"},
      {replaced(vertex_100, 0, "vertex 0 0 0\n"),
       "t.stl:707: facet 100 has more than 3 vertices (STL facets are triangles)"},
      {replaced(third_vertex, good.find('\n', third_vertex) + 1 - third_vertex, ""),
       "t.stl:706: facet 100 has 2 vertices; STL facets have 3"},
      {good.substr(0, last_facet), "t.stl:2235: file ends before 'endsolid'"},
      {good.substr(0, good.find("endfacet", last_facet)),
       "t.stl:2241: file ends inside facet 319 (expected 'endfacet')"},
      {good + "garbage\n", "t.stl:2243: unexpected data after 'endsolid': 'garbage'"},
      {replaced(good.find("  facet", vertex_100), 0, "endsolid a sphere\n"),
       "t.stl:710: unexpected data after 'endsolid': 'facet'"},
      {replaced(good.find("  facet", vertex_100), 0, "endsolid a sphere\nsolidus\n"),
       "t.stl:710: unexpected data after 'endsolid': 'solidus'"},
  };
  for (const auto& [text, message] : cases) {
    SCOPED_TRACE(message);
    for (const std::size_t chunks : {1, 3, 16}) EXPECT_FALSE(stl_in_chunks(text, chunks).has_value());
    const std::string error = test::error_of([&] { read_stl(text, "t.stl"); });
    EXPECT_EQ(error.substr(0, message.size()), message);
  }
  // Binary files and files that are no STL at all are not this path's either.
  Mesh sphere = read_stl(good, "t.stl");
  const std::filesystem::path path = test::temp_dir("stl_in_chunks") / "binary.stl";
  write_mesh(path, sphere);
  const std::string binary = [&] {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
  }();
  EXPECT_FALSE(stl_in_chunks(binary, 3).has_value());
  EXPECT_FALSE(stl_in_chunks("", 3).has_value());
  EXPECT_FALSE(stl_in_chunks("solidarity\nfacet", 3).has_value());
}

// The ascii STL files of the shared test data, as their exporters wrote them (a tab after
// "solid", names, indentation): the sequential reader's mesh in any number of pieces.
TEST(StlInChunks, RealAsciiFilesGiveTheSequentialMesh) {
  for (const char* relative : {"meshes/Spider_ascii.stl", "meshes/sphereWithHole.stl"}) {
    NK_REQUIRE_DATA(relative);
    SCOPED_TRACE(relative);
    std::ifstream in(test::shared_data(relative), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    const std::string text = bytes.str();
    const Mesh sequential = read_stl(text, "t.stl");
    ASSERT_GT(sequential.face_count(), 0u);
    for (const std::size_t chunks : {1, 3, 16, 64}) {
      const std::optional<Mesh> parallel = stl_in_chunks(text, chunks);
      ASSERT_TRUE(parallel.has_value()) << chunks;
      expect_same_stl_mesh(*parallel, sequential);
    }
  }
}

// A file large enough for read_stl to cut up itself (16 MB and more, two threads): the same mesh
// as on one thread, where it reads sequentially, and an error in its middle named at its line.
TEST(StlInChunks, ReadStlCutsUpLargeFilesItself) {
  StlStyle style;
  style.subdivisions = 6;  // 81,920 facets, ~17 MB
  std::string text = stl_text(style);
  ASSERT_GT(text.size(), std::size_t(16) << 20);
  ASSERT_TRUE(stl_in_chunks(text, 16).has_value());  // what read_stl does with it
  tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
  const Mesh parallel = read_stl(text, "big.stl");
  Mesh sequential;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    sequential = read_stl(text, "big.stl");
  }
  EXPECT_EQ(parallel.face_count(), 81920u);
  EXPECT_EQ(parallel.positions.size(), 40962u);
  expect_same_stl_mesh(parallel, sequential);
  // Facet 50,000's second vertex: line 2 + 7 * 50,000 + 3.
  std::size_t at = 0;
  for (int line = 1; line < 2 + 7 * 50000 + 3; ++line) at = text.find('\n', at) + 1;
  const std::size_t x = text.find("vertex", at) + 7;
  text.replace(x, text.find(' ', x) - x, "q");
  EXPECT_EQ(test::error_of([&] { read_stl(text, "big.stl"); }),
            "big.stl:350005: expected a number (vertex x), found 'q'");
}

}  // namespace
}  // namespace nk

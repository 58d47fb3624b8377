// Parallel text I/O (src/io): OBJ, OFF and ascii PLY read in chunks give the mesh, or the
// error, that the sequential reader gives; io::write_items writes the text one thread would write.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <tbb/global_control.h>

#include "../../src/io/io_common.hpp"
#include "normalkit/error.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace nk {
namespace {

// Every field the OFF reader fills (what the OBJ reader fills too, below).
void expect_same_off_mesh(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.face_offsets, b.face_offsets);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.texcoords, b.texcoords);
  EXPECT_EQ(a.comments, b.comments);
  EXPECT_EQ(a.vertex_properties.size(), b.vertex_properties.size());
  EXPECT_EQ(a.face_properties.size(), b.face_properties.size());
}

// Every field the OBJ reader fills.
void expect_same_obj_mesh(const Mesh& a, const Mesh& b) {
  expect_same_off_mesh(a, b);
  EXPECT_EQ(a.texcoord_indices, b.texcoord_indices);
  EXPECT_EQ(a.normal_indices, b.normal_indices);
  EXPECT_EQ(a.face_groups, b.face_groups);
  EXPECT_EQ(a.group_names, b.group_names);
  EXPECT_EQ(a.group_is_object, b.group_is_object);
  EXPECT_EQ(a.face_materials, b.face_materials);
  EXPECT_EQ(a.material_names, b.material_names);
  EXPECT_EQ(a.material_libraries, b.material_libraries);
  EXPECT_EQ(a.face_smoothing_groups, b.face_smoothing_groups);
  EXPECT_EQ(a.obj_extra_statements, b.obj_extra_statements);
  ASSERT_EQ(a.vertex_properties.size(), b.vertex_properties.size());
  for (std::size_t p = 0; p < a.vertex_properties.size(); ++p)
    EXPECT_EQ(a.vertex_properties[p].values, b.vertex_properties[p].values);
}

// The test files are a few MB, below the size read_obj cuts up: it reads them sequentially.
Mesh sequential(const std::string& text) { return read_obj(text, "t.obj"); }
std::optional<Mesh> in_chunks(const std::string& text, std::size_t chunks = 13) {
  return io::read_obj_in_chunks(text, "t.obj", chunks);
}

// An OBJ file of icosphere(5) (20,480 triangles) with whatever `style` asks for: corner form,
// negative references, quads, state statements every 997 faces (so they fall inside chunks),
// CRLF, a byte order mark, blank lines and trailing comments.
struct Style {
  bool texcoords = false, normals = false, negative = false, quads = false, state = false, crlf = false;
};

std::string obj_text(const Style& style) {
  const Mesh sphere = icosphere(5);
  const char* eol = style.crlf ? "\r\n" : "\n";
  std::ostringstream out;
  out << "\xEF\xBB\xBF# generated" << eol << "#  second comment" << eol << eol;
  if (style.state) out << "mtllib a.mtl" << eol;
  for (const Vec3& p : sphere.positions) {
    out << "v " << p.x << ' ' << p.y << ' ' << p.z << eol;
    if (style.texcoords) out << "vt " << p.x * 0.5f + 0.5f << ' ' << p.y * 0.5f + 0.5f << eol;
    if (style.normals) out << "vn " << p.x << ' ' << p.y << ' ' << p.z << "  # unit" << eol;
  }
  const std::size_t vertices = sphere.positions.size();
  auto corner = [&](std::uint32_t v) {
    const std::string index =
        style.negative ? std::to_string(std::int64_t(v) - std::int64_t(vertices)) : std::to_string(v + 1);
    std::string text = index;
    if (style.texcoords) text += "/" + index;
    if (style.normals) text += (style.texcoords ? "/" : "//") + index;
    return text;
  };
  const std::size_t faces = sphere.face_count();
  for (std::size_t f = 0; f < faces; ++f) {
    if (style.state && f % 997 == 0) {
      out << (f % 3 == 0 ? "g part" : "o object") << f % 5 << eol;
      out << "usemtl m" << f % 4 << eol;
      out << (f % 2 ? "s off" : "s " + std::to_string(f % 7)) << eol;
    }
    if (f % 500 == 0) out << eol << "# a comment between faces" << eol;
    const std::uint32_t* v = sphere.indices.data() + 3 * f;
    out << "f " << corner(v[0]) << ' ' << corner(v[1]) << ' ' << corner(v[2]);
    if (style.quads && f % 10 == 0) out << ' ' << corner(v[0] == 0 ? 1 : 0);  // a (non-planar) quad
    out << eol;
  }
  return out.str();
}

TEST(ObjInChunks, EveryStyleGivesTheSequentialMesh) {
  const Style styles[] = {
      {},
      {.texcoords = true},
      {.normals = true},
      {.texcoords = true, .normals = true},
      {.negative = true},
      {.texcoords = true, .normals = true, .negative = true, .quads = true, .state = true, .crlf = true},
      {.quads = true},
      {.state = true}};
  for (const Style& style : styles) {
    const std::string text = obj_text(style);
    const Mesh expected = sequential(text);
    ASSERT_EQ(expected.face_count(), 20480u);
    for (std::size_t chunks : {2, 13, 64}) {
      SCOPED_TRACE(testing::Message() << "texcoords " << style.texcoords << " normals " << style.normals << " negative "
                                      << style.negative << " quads " << style.quads << " state " << style.state
                                      << " chunks " << chunks);
      const std::optional<Mesh> parallel = in_chunks(text, chunks);
      ASSERT_TRUE(parallel.has_value());
      expect_same_obj_mesh(*parallel, expected);
    }
  }
  // The state statements did land: groups, objects, materials and smoothing groups per face.
  const Mesh organised = sequential(obj_text({.state = true}));
  EXPECT_EQ(organised.face_groups.size(), 20480u);
  EXPECT_EQ(organised.material_names.size(), 4u);
  EXPECT_EQ(organised.material_libraries, std::vector<std::string>{"a.mtl"});
  EXPECT_EQ(organised.comments, (std::vector<std::string>{"generated", " second comment"}));
}

TEST(ObjInChunks, FilesThePathDoesNotTakeAreReadSequentially) {
  const std::string base = obj_text({});
  // Vertex colours, an l statement, a continued line, mixed corner forms: each is read the
  // sequential way, so the result is that reader's.
  const std::string variants[] = {
      base + "v 1 2 3 0.5 0.25 1\n",
      base + "l 1 2 3\n",
      base + "f 1 2 \\\n 3\n",
      base + "# a comment that continues \\\nv 1 2 3\n",
      base + "v 0 0 1\nvn 0 0 1\nf 1//1 2//1 3//1\n",
  };
  for (const std::string& text : variants) {
    EXPECT_FALSE(in_chunks(text).has_value());
    EXPECT_NO_THROW(sequential(text));
  }
  EXPECT_EQ(sequential(variants[0]).vertex_properties.size(), 3u);  // red green blue
}

TEST(ObjInChunks, FilesWithErrorsAreLeftToTheSequentialReader) {
  const std::string base = obj_text({});
  const std::string broken[] = {
      base + "f 1 2 99999\n",                         // out of range, in the last chunk
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n" + base,  // not a corner, in the first
      base.substr(0, base.size() / 2) + "\nv 1 nan 2\n" + base.substr(base.size() / 2),  // not finite, mid-file
      base + "s abc\n",  // a bad state statement (replayed)
      base + "f 1 2\n",  // too few corners
      "",                // empty
      "# only a comment\n",
  };
  for (const std::string& text : broken) {
    EXPECT_FALSE(in_chunks(text).has_value());
    EXPECT_THROW(sequential(text), Error);
  }
  // And read_obj, which takes the parallel path for large files, reports the sequential
  // reader's message with the line: a 20 MB file with a bad index on its last line.
  std::string large = obj_text({});
  std::size_t faces = 20480;
  while (large.size() < (std::size_t(20) << 20)) large += obj_text({}).substr(3), faces += 20480;  // without the BOM
  const std::size_t lines = std::size_t(std::count(large.begin(), large.end(), '\n'));
  large += "f 1 2 0\n";
  try {
    read_obj(large, "large.obj");
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    EXPECT_EQ(std::string(error.what()),
              "large.obj:" + std::to_string(lines + 1) + ": face " + std::to_string(faces) +
                  ", corner 2: vertex index 0 is invalid: OBJ indices start at 1 (negative ones count back)");
  }
}

// ---- OFF -----------------------------------------------------------------------------------

std::string off_text(bool normals, bool texcoords, bool quads, bool crlf) {
  const Mesh sphere = icosphere(5);
  const char* eol = crlf ? "\r\n" : "\n";
  std::ostringstream out;
  out << (texcoords ? "ST" : "") << (normals ? "N" : "") << "OFF # keyword" << eol;
  out << "# header comment" << eol;
  out << sphere.positions.size() << ' ' << sphere.face_count() << " 0" << eol << eol;
  out << "# before the data" << eol << "   " << eol;
  for (int k = 0; k < 20000; ++k) out << "# long comment block before the data, over several chunks" << eol;
  for (std::size_t v = 0; v < sphere.positions.size(); ++v) {
    const Vec3& p = sphere.positions[v];
    out << p.x << ' ' << p.y << '\t' << p.z;
    if (normals) out << ' ' << p.x << ' ' << p.y << ' ' << p.z;
    if (texcoords) out << ' ' << p.x * 0.5f << ' ' << p.y * 0.5f;
    if (v % 1000 == 0) out << " # a comment on a data line";
    out << eol;
    if (v % 777 == 0) out << "# between vertices" << eol << eol;
  }
  for (std::size_t f = 0; f < sphere.face_count(); ++f) {
    const std::uint32_t* i = sphere.indices.data() + 3 * f;
    if (quads && f % 9 == 0)
      out << "4 " << i[0] << ' ' << i[1] << ' ' << i[2] << ' ' << (i[0] == 0 ? 1 : 0) << eol;
    else
      out << "3 " << i[0] << ' ' << i[1] << ' ' << i[2] << eol;
  }
  return out.str();
}

TEST(OffInChunks, EveryLayoutGivesTheSequentialMesh) {
  for (int variant = 0; variant < 16; ++variant) {
    const bool normals = variant & 1, texcoords = variant & 2, quads = variant & 4, crlf = variant & 8;
    const std::string text = off_text(normals, texcoords, quads, crlf);
    const Mesh expected = read_off(text, "t.off");  // a few MB: read on one thread
    ASSERT_EQ(expected.face_count(), 20480u);
    ASSERT_EQ(expected.comments.size(), 20003u);
    EXPECT_EQ(expected.comments[2], "before the data");
    for (std::size_t chunks : {2, 13, 64}) {
      SCOPED_TRACE(testing::Message() << "variant " << variant << " chunks " << chunks);
      const std::optional<Mesh> parallel = io::read_off_in_chunks(text, "t.off", chunks);
      ASSERT_TRUE(parallel.has_value());
      expect_same_off_mesh(*parallel, expected);
    }
  }
}

TEST(OffInChunks, ColoursAndErrorsAreLeftToTheSequentialReader) {
  const std::string base = off_text(false, false, false, false);
  const std::string header = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  const std::string declined[] = {
      "C" + base.substr(0, base.find('\n')) + "\n" + "3 1 0\n0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n",
      header + "3 0 1 2 255 0 0\n",   // a face colour
      header + "3 0 1 3\n",           // out of range
      header + "3 0 1 x\n",           // not an index
      header + "2 0 1\n",             // too few corners
      header + "3 0 1 2\n3 0 1 2\n",  // more than declared
      "OFF\n3 1 0\n0 0 0\n1 0 0\n",   // truncated
      "OFF\n3 1 0\n0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n",
      "OFF\n3 1 0\n0 0\n1 0 0\n0 1 0\n3 0 1 2\n",  // a vertex short of a number
      "NOFF x\n",                                  // a header error
  };
  for (std::size_t k = 0; k < std::size(declined); ++k) {
    SCOPED_TRACE(k);
    EXPECT_FALSE(io::read_off_in_chunks(declined[k], "t.off", 4).has_value());
  }
  EXPECT_NO_THROW(read_off(declined[0], "t.off"));  // colours are fine, just not parallel
  EXPECT_NO_THROW(read_off(declined[1], "t.off"));
  for (std::size_t k = 2; k < std::size(declined); ++k) EXPECT_THROW(read_off(declined[k], "t.off"), Error) << k;
}

// Every field the PLY reader fills.
void expect_same_ply_mesh(const Mesh& a, const Mesh& b) {
  expect_same_off_mesh(a, b);
  EXPECT_EQ(a.obj_info, b.obj_info);
  EXPECT_EQ(a.source_encoding, b.source_encoding);
  EXPECT_EQ(a.ply_element_order, b.ply_element_order);
  auto same_columns = [](const std::vector<Property>& x, const std::vector<Property>& y) {
    ASSERT_EQ(x.size(), y.size());
    for (std::size_t p = 0; p < x.size(); ++p) {
      EXPECT_EQ(x[p].name, y[p].name);
      EXPECT_EQ(x[p].type, y[p].type);
      EXPECT_EQ(x[p].values, y[p].values) << x[p].name;
      EXPECT_EQ(x[p].list_offsets, y[p].list_offsets) << x[p].name;
    }
  };
  same_columns(a.vertex_properties, b.vertex_properties);
  same_columns(a.face_properties, b.face_properties);
  ASSERT_EQ(a.extra_elements.size(), b.extra_elements.size());
  for (std::size_t e = 0; e < a.extra_elements.size(); ++e) {
    EXPECT_EQ(a.extra_elements[e].count, b.extra_elements[e].count);
    same_columns(a.extra_elements[e].properties, b.extra_elements[e].properties);
  }
}

struct PlyStyle {
  bool normals = false, colours = false, quads = false, face_data = false, edges = false, crlf = false;
  int subdivisions = 5;
};

// An ascii PLY file of an icosphere, one instance per line as writers put them, with what
// `style` asks for: normals, uchar colours, every ninth face a quad, a face property and a
// list of the face's own, an edge element after the faces, CRLF line ends. Lines end in a
// space now and then, numbers carry a '+' now and then, and blank lines follow the body.
std::string ply_text(const PlyStyle& style) {
  const Mesh sphere = icosphere(style.subdivisions);
  const char* eol = style.crlf ? "\r\n" : "\n";
  std::ostringstream out;
  out << "ply" << eol << "format ascii 1.0" << eol << "comment parallel test" << eol;
  out << "element vertex " << sphere.vertex_count() << eol << "property float x" << eol << "property float y" << eol
      << "property float z" << eol;
  if (style.normals) out << "property float nx" << eol << "property float ny" << eol << "property float nz" << eol;
  if (style.colours) out << "property uchar red" << eol << "property uchar green" << eol;
  out << "element face " << sphere.face_count() << eol << "property list uchar int vertex_indices" << eol;
  if (style.face_data) out << "property int flag" << eol << "property list uchar float weights" << eol;
  const std::size_t edges = style.edges ? 1000 : 0;
  if (style.edges)
    out << "element edge " << edges << eol << "property int vertex1" << eol << "property int vertex2" << eol;
  out << "end_header" << eol;
  for (std::size_t v = 0; v < sphere.vertex_count(); ++v) {
    const Vec3& p = sphere.positions[v];
    out << (v % 101 == 0 ? "+" : "") << p.x << ' ' << p.y << '\t' << p.z;
    if (style.normals) out << ' ' << p.x << ' ' << p.y << ' ' << p.z;
    if (style.colours) out << ' ' << v % 256 << ' ' << (v * 7) % 256;
    out << (v % 13 == 0 ? " " : "") << eol;
  }
  for (std::size_t f = 0; f < sphere.face_count(); ++f) {
    const std::uint32_t* i = sphere.indices.data() + 3 * f;
    if (style.quads && f % 9 == 0)
      out << "4 " << i[0] << ' ' << i[1] << ' ' << i[2] << ' ' << (i[0] == 0 ? 1 : 0);
    else
      out << "3 " << i[0] << ' ' << i[1] << ' ' << i[2];
    if (style.face_data) {
      out << ' ' << f % 5 << ' ' << f % 3;
      for (std::size_t k = 0; k < f % 3; ++k) out << ' ' << 0.5f * float(k);
    }
    out << eol;
  }
  for (std::size_t e = 0; e < edges; ++e) out << e << " +" << e + 1 << eol;
  out << eol << "  " << eol;
  return out.str();
}

std::optional<Mesh> ply_in_chunks(const std::string& text, std::size_t chunks = 13) {
  return io::read_ply_in_chunks(text, "t.ply", chunks);
}

TEST(PlyInChunks, EveryLayoutGivesTheSequentialMesh) {
  for (int variant = 0; variant < 64; ++variant) {
    PlyStyle style;
    style.normals = variant & 1, style.colours = variant & 2, style.quads = variant & 4;
    style.face_data = variant & 8, style.edges = variant & 16, style.crlf = variant & 32;
    style.subdivisions = 4;
    const std::string text = ply_text(style);
    const Mesh expected = read_ply(text, "t.ply");  // a few MB: read on one thread
    ASSERT_EQ(expected.face_count(), 5120u);
    EXPECT_EQ(expected.face_offsets.empty(), !style.quads);
    EXPECT_EQ(expected.vertex_properties.size(), style.colours ? 2u : 0u);
    EXPECT_EQ(expected.face_properties.size(), style.face_data ? 2u : 0u);
    EXPECT_EQ(expected.extra_elements.size(), style.edges ? 1u : 0u);
    for (std::size_t chunks : {1, 2, 13, 64}) {
      SCOPED_TRACE(testing::Message() << "variant " << variant << " chunks " << chunks);
      const std::optional<Mesh> parallel = ply_in_chunks(text, chunks);
      ASSERT_TRUE(parallel.has_value());
      expect_same_ply_mesh(*parallel, expected);
    }
  }
}

// Bodies that do not hold one instance per line, binary files and errors are declined; read_ply
// then reads them sequentially: the same mesh as one instance per line, or the error at its line.
TEST(PlyInChunks, OtherLayoutsAndErrorsAreLeftToTheSequentialReader) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  ASSERT_TRUE(ply_in_chunks(header + body, 2).has_value());
  const Mesh triangle = read_ply(header + body, "t.ply");
  const std::string other_layouts[] = {
      header + "\n" + body,                         // a blank line first
      header + "0 0 0\n1 0 0\n\n0 1 0\n3 0 1 2\n",  // a blank line inside
      header + "0 0 0 1 0 0\n0 1 0\n3 0 1 2\n",     // two instances on one line
      header + "0 0\n0\n1 0 0\n0 1 0\n3 0 1\n2\n",  // instances split over lines
      header + "0 0 0\r1 0 0\r0 1 0\r3 0 1 2\r",    // old Mac line ends
  };
  for (std::size_t k = 0; k < std::size(other_layouts); ++k) {
    SCOPED_TRACE(k);
    EXPECT_FALSE(ply_in_chunks(other_layouts[k], 3).has_value());
    const Mesh mesh = read_ply(other_layouts[k], "t.ply");
    EXPECT_EQ(mesh.positions, triangle.positions);
    EXPECT_EQ(mesh.indices, triangle.indices);
  }
  struct Bad {
    std::string text, error;
  };
  const Bad errors[] = {
      {header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "t.ply:13: index 2 of face 0 is 3, but there are 3 vertices"},
      {header + "0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", "t.ply:11: vertex 1, property 'y': 'x' is not a number"},
      {header + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "t.ply:13: face 0 has 2 corners; a face needs at least 3"},
      {header + "0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", "t.ply:11: vertex 1: z is not finite (nan)"},
      {header + "0.0000 0.0000 0.0000\n1 0 0\n0 1 0\n", "t.ply:13: file ends inside face 0 of 1"},
      {header + body + "3 0 1 2\n", "t.ply:14: unexpected data after the last element: '3'"},
      {header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 -2\n", "t.ply:13: index 2 of face 0 is -2, but there are 3 vertices"},
      {header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999\n",
       "t.ply:13: face 0, property 'vertex_indices': 99999999999 is out of range for int"},
  };
  for (const Bad& bad : errors) {
    SCOPED_TRACE(bad.error);
    EXPECT_FALSE(ply_in_chunks(bad.text, 2).has_value());
    try {
      read_ply(bad.text, "t.ply");
      ADD_FAILURE() << "no error";
    } catch (const Error& error) {
      EXPECT_EQ(std::string(error.what()), bad.error);
    }
  }
  EXPECT_FALSE(ply_in_chunks("ply\nformat ascii 1.0\nelement vertex x\nend_header\n").has_value());  // header
  Mesh binary = read_ply(header + body, "t.ply");
  binary.source_encoding = "binary_little_endian";
  const std::filesystem::path path = test::temp_dir("ply_in_chunks") / "binary.ply";
  write_mesh(path, binary);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  EXPECT_FALSE(ply_in_chunks(bytes.str()).has_value());
}

// A body large enough for read_ply to cut up itself (16 MB and more, two threads): the same mesh
// as on one thread, where it reads sequentially, and an error in the middle named at its line.
TEST(PlyInChunks, ReadPlyCutsUpLargeBodiesItself) {
  PlyStyle style;
  style.normals = true, style.colours = true, style.subdivisions = 7;
  std::string text = ply_text(style);
  ASSERT_GT(text.size(), std::size_t(16) << 20);
  ASSERT_TRUE(io::read_ply_in_chunks(text, "big.ply", 16).has_value());  // what read_ply does with it
  const Mesh parallel = read_ply(text, "big.ply");
  Mesh sequential;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    sequential = read_ply(text, "big.ply");
  }
  EXPECT_EQ(parallel.face_count(), 327680u);
  expect_same_ply_mesh(parallel, sequential);
  // Vertex 100,000's y, on line 100,001 after the header's 15.
  const std::size_t body = text.find("end_header\n") + 11;
  ASSERT_EQ(std::count(text.begin(), text.begin() + body, '\n'), 15);
  std::size_t line_start = body;
  for (int vertex = 0; vertex < 100000; ++vertex) line_start = text.find('\n', line_start) + 1;
  text[text.find(' ', line_start) + 1] = 'q';
  try {
    read_ply(text, "big.ply");
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    EXPECT_EQ(std::string(error.what()).substr(0, 45), "big.ply:100016: vertex 100000, property 'y': ");
  }
}

TEST(Writer, IntegersAsDecimalText) {
  io::Writer out;
  for (const std::int64_t value : {std::int64_t(0), std::int64_t(7), std::int64_t(-42), std::int64_t(4294967295),
                                   std::numeric_limits<std::int64_t>::min()}) {
    out.integer(value);
    out.put(' ');
  }
  EXPECT_EQ(out.text(), "0 7 -42 4294967295 -9223372036854775808 ");
}

TEST(CutAtLines, PiecesEndAtLineEndsAndCoverTheText) {
  EXPECT_EQ(io::cut_at_lines("a\nbb\nccc\n", 2), (std::vector<std::string_view>{"a\nbb\n", "ccc\n"}));
  EXPECT_EQ(io::cut_at_lines("a\nbb\nccc\n", 1), (std::vector<std::string_view>{"a\nbb\nccc\n"}));
  EXPECT_EQ(io::cut_at_lines("a\nbb\nccc", 100), (std::vector<std::string_view>{"a\n", "bb\n", "ccc"}));
  EXPECT_TRUE(io::cut_at_lines("", 4).empty());
  const std::string text = obj_text({});
  for (std::size_t count : {3, 16, 1000}) {
    const auto pieces = io::cut_at_lines(text, count);
    EXPECT_LE(pieces.size(), count);
    std::string joined;
    for (const std::string_view piece : pieces) {
      EXPECT_EQ(piece.back(), '\n');
      joined += piece;
    }
    EXPECT_EQ(joined, text);
  }
}

TEST(WriteItems, WritesEveryItemInOrderAsOneThreadWould) {
  const std::size_t count = 300000;  // several pipeline chunks
  io::Writer parallel;
  io::write_items(parallel, count, [](io::Writer& out, std::size_t i) { out.print("{} {}\n", i, i * i); });
  std::string expected;
  for (std::size_t i = 0; i < count; ++i) expected += fmt::format("{} {}\n", i, i * i);
  EXPECT_EQ(parallel.text(), expected);
}

TEST(WriteItems, AnItemsExceptionReachesTheCaller) {
  io::Writer out;
  EXPECT_THROW(io::write_items(out, 300000,
                               [](io::Writer& text, std::size_t i) {
                                 if (i == 123456) throw std::runtime_error("item failed");
                                 text.write("x\n");
                               }),
               std::runtime_error);
}

// Blocks of a megabyte and more bypass the buffer: the file still holds every byte in order,
// what was buffered before a large block first; and such a block's failed write is reported.
TEST(FileWriter, LargeBlocksGoToTheFileInOrder) {
  const std::filesystem::path path = test::temp_dir("file_writer") / "blocks.bin";
  std::string large(std::size_t(3) << 20, '\0');
  for (std::size_t i = 0; i < large.size(); ++i) large[i] = char('a' + i % 23);
  std::FILE* file = std::fopen(path.c_str(), "wb");
  ASSERT_NE(file, nullptr);
  {
    io::Writer out(file);
    out.write("head ");
    out.write(large);
    out.print("{} tail", 42);
    out.write(std::string_view(large).substr(0, std::size_t(1) << 20));
    out.flush();
    EXPECT_FALSE(out.failed());
  }
  std::fclose(file);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream got;
  got << in.rdbuf();
  EXPECT_EQ(got.str(), "head " + large + "42 tail" + large.substr(0, std::size_t(1) << 20));
}

TEST(FileWriter, AFailedLargeBlockIsReported) {
  const std::string large(std::size_t(3) << 20, 'x');
  std::FILE* full = std::fopen("/dev/full", "wb");
  if (!full) GTEST_SKIP() << "no /dev/full on this system";
  {
    io::Writer out(full);
    out.write(large);
    EXPECT_TRUE(out.failed());
  }
  std::fclose(full);
}

TEST(WriteItems, LargeTextFilesRoundTrip) {
  // icosphere(7): 163,842 vertices and 327,680 faces, so vertex and face lines go through the
  // parallel writer in every text format.
  Mesh mesh = icosphere(7);
  mesh.normals = mesh.positions;
  const auto dir = test::temp_dir("parallel_text");
  for (const char* name : {"big.obj", "big.off", "big.ply", "big.stl"}) {
    WriteOptions options;
    options.ply_encoding = PlyEncoding::Ascii;
    options.stl_ascii = true;
    write_mesh(dir / name, mesh, options);
    const Mesh back = read_mesh(dir / name);
    EXPECT_EQ(back.positions, mesh.positions) << name;
    EXPECT_EQ(back.indices, mesh.indices) << name;
    if (std::string(name) != "big.stl") {
      EXPECT_EQ(back.normals, mesh.normals) << name;  // STL: facet normals
    }
  }
}

}  // namespace
}  // namespace nk

// `normalkit normals --encoding`: PLY written in each of its three encodings and STL in its two,
// the defaults without the flag (PLY as it was read, STL binary), and the usage errors for an
// encoding the output format does not have.
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_run.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "test_support.hpp"

namespace {

using nk::test::CliRun;
using nk::test::read_text;
using ::testing::HasSubstr;
using ::testing::StartsWith;

class EncodingCli : public nk::test::CliFilesTest {
 protected:
  EncodingCli() : CliFilesTest("encoding-cli") {}
  // The `format` line of a PLY's header.
  std::string ply_format(const std::string& name) const {
    const std::string text = read_text(path(name));
    const std::size_t at = text.find("format ");
    return at == std::string::npos ? "" : text.substr(at, text.find('\n', at) - at);
  }
};

TEST_F(EncodingCli, PlyInEachEncodingWithTheSameNormals) {
  nk::Mesh sphere = nk::icosphere(2);
  nk::write_mesh(path("in.ply"), sphere, {.ply_encoding = nk::PlyEncoding::Ascii});
  ASSERT_EQ(nk::test::run_cli("normals " + path("in.ply") + " -o " + path("as-read.ply")).exit_code, 0);
  EXPECT_EQ(ply_format("as-read.ply"), "format ascii 1.0");  // the default: as the input was
  const std::pair<const char*, const char*> encodings[] = {{"ascii", "format ascii 1.0"},
                                                           {"binary", "format binary_little_endian 1.0"},
                                                           {"binary-big-endian", "format binary_big_endian 1.0"}};
  const nk::Mesh reference = nk::read_mesh(path("as-read.ply"));
  ASSERT_EQ(reference.normals.size(), sphere.positions.size());
  for (const auto& [encoding, format] : encodings) {
    SCOPED_TRACE(encoding);
    const std::string out = std::string(encoding) + ".ply";
    const CliRun run = normals("in.ply", out, std::string("--encoding ") + encoding);
    ASSERT_EQ(run.exit_code, 0) << run.out;
    EXPECT_EQ(ply_format(out), format);
    const nk::Mesh written = nk::read_mesh(path(out));
    EXPECT_EQ(written.positions, reference.positions);
    EXPECT_EQ(written.indices, reference.indices);
    EXPECT_EQ(written.normals, reference.normals);  // shortest round-trip text: the same floats
  }
  // A binary input written as ascii, and read back to the same normals.
  ASSERT_EQ(normals("in.ply", "binary-in.ply", "--encoding binary").exit_code, 0);
  ASSERT_EQ(normals("binary-in.ply", "back.ply", "--encoding ascii").exit_code, 0);
  EXPECT_EQ(ply_format("back.ply"), "format ascii 1.0");
  EXPECT_EQ(nk::read_mesh(path("back.ply")).normals, reference.normals);
}

TEST_F(EncodingCli, StlBinaryByDefaultAsciiOnRequest) {
  nk::write_mesh(path("in.ply"), nk::icosphere(1));
  ASSERT_EQ(normals("in.ply", "default.stl").exit_code, 0);
  EXPECT_EQ(std::filesystem::file_size(path("default.stl")), 84u + 50u * 80u);  // 80 triangles, binary
  ASSERT_EQ(normals("in.ply", "binary.stl", "--encoding binary").exit_code, 0);
  EXPECT_EQ(read_text(path("binary.stl")), read_text(path("default.stl")));
  ASSERT_EQ(normals("in.ply", "ascii.stl", "--encoding ascii").exit_code, 0);
  EXPECT_THAT(read_text(path("ascii.stl")), StartsWith("solid"));
  const nk::Mesh ascii = nk::read_mesh(path("ascii.stl")), binary = nk::read_mesh(path("binary.stl"));
  EXPECT_EQ(ascii.source_encoding, "ascii");
  EXPECT_EQ(ascii.positions, binary.positions);
  EXPECT_EQ(ascii.indices, binary.indices);
}

TEST_F(EncodingCli, AnEncodingTheFormatLacksIsAUsageError) {
  nk::write_mesh(path("in.ply"), nk::icosphere(1));
  struct Case {
    const char* output;
    const char* flags;
    const char* message;
  };
  const Case cases[] = {
      {"out.obj", "--encoding ascii", "--encoding: applies to .ply and .stl output, not '.obj'"},
      {"out.glb", "--encoding binary", "--encoding: applies to .ply and .stl output, not '.glb'"},
      {"out.stl", "--encoding binary-big-endian",
       "--encoding: STL is ascii or binary (little endian); binary-big-endian is PLY's"},
      {"out.ply", "--encoding text", "--encoding: text not in {ascii,binary,binary-big-endian}"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.flags);
    const CliRun run = normals("in.ply", c.output, c.flags);
    EXPECT_EQ(run.exit_code, 1);
    EXPECT_THAT(run.out, HasSubstr(c.message));
    EXPECT_FALSE(std::filesystem::exists(path(c.output)));
  }
  // An output name without a known format is the run's error, as without --encoding.
  const CliRun run = normals("in.ply", "out.xyz", "--encoding ascii");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.out, HasSubstr("unknown mesh format '.xyz'"));
}

}  // namespace

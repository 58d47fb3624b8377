// libFuzzer target for the PLY reader: any input must give a mesh or an nk::Error, never a
// crash, a leak, an unbounded allocation or a hang. A mesh that reads is written back in all
// three encodings and read again, so the writer and the fast binary paths are fuzzed too.
// Differential as well: the parallel ascii read (the body in 3 pieces, which fuzz-sized inputs
// would not otherwise take) must give exactly the sequential reader's mesh, or decline.
//   clang++-14 -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -Iinclude \
//     tests/fuzz/fuzz_ply.cpp src/io/ply.cpp src/io/io_common.cpp src/core/*.cpp -lfmt -ltbb
//   ./a.out -max_total_time=60 -rss_limit_mb=2048
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include "../../src/io/io_common.hpp"
#include "normalkit/error.hpp"
#include "normalkit/io.hpp"

namespace {

// Captures what write_ply emits, without touching the file system.
std::string written(const nk::Mesh& mesh, nk::PlyEncoding encoding) {
  std::FILE* memory = std::tmpfile();
  if (!memory) return {};
  {
    nk::io::Writer out(memory);
    nk::io::write_ply(out, mesh, {.ply_encoding = encoding});
  }
  std::string bytes(static_cast<std::size_t>(std::ftell(memory)), '\0');
  std::rewind(memory);
  const std::size_t got = std::fread(bytes.data(), 1, bytes.size(), memory);
  std::fclose(memory);
  bytes.resize(got);
  return bytes;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

bool same_columns(const std::vector<nk::Property>& a, const std::vector<nk::Property>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t p = 0; p < a.size(); ++p)
    if (a[p].name != b[p].name || !same_bits(a[p].values, b[p].values) || a[p].list_offsets != b[p].list_offsets)
      return false;
  return true;
}

bool same_mesh(const nk::Mesh& a, const nk::Mesh& b) {
  if (!(a.positions == b.positions && a.indices == b.indices && a.face_offsets == b.face_offsets &&
        a.normals == b.normals && a.texcoords == b.texcoords && a.comments == b.comments &&
        same_columns(a.vertex_properties, b.vertex_properties) && same_columns(a.face_properties, b.face_properties) &&
        a.extra_elements.size() == b.extra_elements.size()))
    return false;
  for (std::size_t e = 0; e < a.extra_elements.size(); ++e)
    if (a.extra_elements[e].count != b.extra_elements[e].count ||
        !same_columns(a.extra_elements[e].properties, b.extra_elements[e].properties))
      return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::optional<nk::Mesh> sequential;
  try {
    sequential = nk::read_ply(bytes, "fuzz.ply");
  } catch (const nk::Error&) {
  }
  if (const std::optional<nk::Mesh> parallel = nk::io::read_ply_in_chunks(bytes, "fuzz.ply", 3))
    if (!sequential || !same_mesh(*parallel, *sequential)) __builtin_trap();
  if (!sequential) return 0;
  const nk::Mesh& mesh = *sequential;
  // What was read must write and read back.
  for (const nk::PlyEncoding encoding :
       {nk::PlyEncoding::Ascii, nk::PlyEncoding::BinaryLittleEndian, nk::PlyEncoding::BinaryBigEndian}) {
    try {
      const nk::Mesh again = nk::read_ply(written(mesh, encoding), "again.ply");
      if (again.positions != mesh.positions || again.indices != mesh.indices) __builtin_trap();
    } catch (const nk::Error&) {
      // A mesh a reader accepts but the writer cannot store (a value list too long for its
      // declared count type, say) is reported, not a crash.
    }
  }
  return 0;
}

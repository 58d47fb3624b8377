// libFuzzer target for the PLY reader: any input must give a mesh or an nk::Error, never a
// crash, a leak, an unbounded allocation or a hang. A mesh that reads is written back in all
// three encodings and read again, so the writer and the fast binary paths are fuzzed too.
//   clang++-14 -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -Iinclude \
//     tests/fuzz/fuzz_ply.cpp src/io/ply.cpp src/io/io_common.cpp src/core/*.cpp -lfmt -ltbb
//   ./a.out -max_total_time=60 -rss_limit_mb=2048
#include <cstddef>
#include <cstdint>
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

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  nk::Mesh mesh;
  try {
    mesh = nk::read_ply(bytes, "fuzz.ply");
  } catch (const nk::Error&) {
    return 0;
  }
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

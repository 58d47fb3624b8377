// libFuzzer target for the glTF reader and writer: any input must give a mesh or an nk::Error,
// never a crash, a leak, an unbounded allocation or a hang. Inputs are read from memory with no
// base directory, so no external file is ever opened. A mesh that reads is written as .glb
// (through write_mesh into a temporary folder) and read back: positions, indices and the
// primitive of each face must survive.
//   CXX=clang++-14 cmake -S . -B build-fuzz -DNK_BUILD_FUZZ=ON -DNK_BUILD_TESTS=OFF && cmake --build build-fuzz
//   --target nk_fuzz_gltf build-fuzz/nk_fuzz_gltf -max_total_time=60 -rss_limit_mb=2048 CORPUS
// tinygltf itself is Debian's shared library and not instrumented: crashes inside it are found,
// coverage of it is not.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <unistd.h>

#include "normalkit/error.hpp"
#include "normalkit/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  static const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("nk-fuzz-gltf-" + std::to_string(::getpid()) + ".glb");
  try {
    const nk::Mesh mesh = nk::read_gltf(bytes, "fuzz.glb");
    if (mesh.vertex_count() == 0 || mesh.face_count() == 0) return 0;
    try {
      nk::write_mesh(out, mesh);
    } catch (const nk::Error&) {
      return 0;  // e.g. a document whose kept data is itself invalid
    }
    const nk::Mesh back = nk::read_mesh(out);
    if (back.face_count() != mesh.face_count()) __builtin_trap();
    for (std::size_t c = 0; c < mesh.indices.size(); ++c)
      if (!(back.positions[back.indices[c]] == mesh.positions[mesh.indices[c]])) __builtin_trap();
    if (back.face_properties.at(0).values != mesh.face_properties.at(0).values) __builtin_trap();
  } catch (const nk::Error&) {
  }
  return 0;
}

// libFuzzer target for the STL reader: any input must give a mesh or an nk::Error, never a
// crash, a leak, an unbounded allocation or a hang. Both the welded read (the default) and the
// raw soup are exercised, and the tolerance weld on a quarter of the inputs. Every input is also
// read by the parallel ascii reader in 3 pieces, which must decline or give the sequential
// reader's soup.
//   clang++-14 -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -Iinclude \
//     tests/fuzz/fuzz_stl.cpp src/io/stl.cpp src/io/io_common.cpp src/core/*.cpp -lfmt -ltbb
//   ./a.out -max_total_time=60 -rss_limit_mb=2048
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "../../src/io/io_common.hpp"
#include "normalkit/error.hpp"
#include "normalkit/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::optional<nk::Mesh> sequential_soup;
  try {
    const nk::Mesh welded = nk::read_stl(bytes, "fuzz.stl");
    sequential_soup = nk::read_stl(bytes, "fuzz.stl", {.weld_stl = false});
    const nk::Mesh& soup = *sequential_soup;
    // Welding never changes where a corner is.
    if (welded.indices.size() != soup.indices.size()) __builtin_trap();
    for (std::size_t corner = 0; corner < soup.indices.size(); ++corner)
      if (!(welded.positions[welded.indices[corner]] == soup.positions[corner])) __builtin_trap();
    if (size % 4 == 0) nk::read_stl(bytes, "fuzz.stl", {.weld_stl = true, .stl_weld_tolerance = 1e-3});
  } catch (const nk::Error&) {
  }
  try {
    const std::optional<nk::Mesh> parallel = nk::io::read_stl_in_chunks(bytes, "fuzz.stl", 3, {.weld_stl = false});
    if (parallel && (!sequential_soup || parallel->positions != sequential_soup->positions ||
                     parallel->comments != sequential_soup->comments))
      __builtin_trap();
  } catch (const nk::Error&) {
    if (sequential_soup) __builtin_trap();  // it may only throw what the sequential reader throws
  }
  return 0;
}

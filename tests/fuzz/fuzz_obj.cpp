// libFuzzer target for the OBJ reader: any input must either give a mesh or an nk::Error —
// never a crash, a sanitizer report, a hang or an unbounded allocation.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "normalkit/error.hpp"
#include "normalkit/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    nk::read_obj(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.obj");
  } catch (const nk::Error&) {
  }
  return 0;
}

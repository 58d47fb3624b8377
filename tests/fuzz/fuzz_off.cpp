// libFuzzer target for the OFF reader: any input must either give a mesh or an nk::Error —
// never a crash, a sanitizer report, a hang or an unbounded allocation. Differential too: the
// parallel reader (data lines in 3 chunks, which fuzz-sized inputs would not otherwise take)
// must give exactly the sequential reader's mesh, or decline.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string_view>

#include "../../src/io/io_common.hpp"
#include "normalkit/error.hpp"
#include "normalkit/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::optional<nk::Mesh> sequential;
  try {
    sequential = nk::read_off(bytes, "fuzz.off");
  } catch (const nk::Error&) {
  }
  const std::optional<nk::Mesh> parallel = nk::io::read_off_in_chunks(bytes, "fuzz.off", 3);
  if (!parallel) return 0;
  const nk::Mesh& a = *parallel;
  if (!sequential) std::abort();  // a mesh from a file the sequential reader rejects
  const nk::Mesh& b = *sequential;
  if (!(a.positions == b.positions && a.indices == b.indices && a.face_offsets == b.face_offsets &&
        a.normals == b.normals && a.texcoords == b.texcoords && a.comments == b.comments &&
        a.vertex_properties.size() == b.vertex_properties.size() &&
        a.face_properties.size() == b.face_properties.size()))
    std::abort();
  return 0;
}

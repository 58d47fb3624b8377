// libFuzzer target for the OBJ reader: any input must either give a mesh or an nk::Error —
// never a crash, a sanitizer report, a hang or an unbounded allocation. Differential too: the
// parallel reader (read in 3 chunks, which fuzz-sized inputs would not otherwise take) must give
// exactly the sequential reader's mesh, or decline.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string_view>

#include "../../src/io/io_common.hpp"
#include "normalkit/error.hpp"
#include "normalkit/io.hpp"

namespace {

bool same(const nk::Mesh& a, const nk::Mesh& b) {
  return a.positions == b.positions && a.indices == b.indices && a.face_offsets == b.face_offsets &&
         a.texcoords == b.texcoords && a.texcoord_indices == b.texcoord_indices && a.normals == b.normals &&
         a.normal_indices == b.normal_indices && a.face_groups == b.face_groups && a.group_names == b.group_names &&
         a.group_is_object == b.group_is_object && a.face_materials == b.face_materials &&
         a.material_names == b.material_names && a.material_libraries == b.material_libraries &&
         a.face_smoothing_groups == b.face_smoothing_groups && a.comments == b.comments &&
         a.obj_extra_statements == b.obj_extra_statements;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::optional<nk::Mesh> sequential;
  try {
    sequential = nk::read_obj(bytes, "fuzz.obj");
  } catch (const nk::Error&) {
  }
  const std::optional<nk::Mesh> parallel = nk::io::read_obj_in_chunks(bytes, "fuzz.obj", 3);
  if (parallel && !(sequential && same(*parallel, *sequential)))
    std::abort();  // a mesh the sequential reader does not give
  return 0;
}

// The glTF document behind a Mesh read from .glb/.gltf, and the accessor plumbing shared by the
// glTF reader (gltf_read.cpp) and writer (gltf_write.cpp). Internal to src/io: this is the only
// header that includes tiny_gltf.h, so nothing outside src/io depends on tinygltf.
//
// References are to the glTF 2.0 specification (Khronos, registry.khronos.org/glTF/specs/2.0),
// by section: 3.6 buffers/bufferViews/accessors, 3.7 geometry, 4.4 GLB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "normalkit/mesh.hpp"

namespace nk {

struct GltfSource {
  // The document as parsed, buffers included (kept accessors, such as animation samplers and
  // skins, and images stored in bufferViews are copied from them when writing).
  tinygltf::Model model;
  // The triangle primitives (modes TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) in the order they
  // were read; face property "gltf_primitive" holds an index into this list.
  struct Primitive {
    int mesh = 0;
    int primitive = 0;
  };
  std::vector<Primitive> primitives;
};

namespace gltf {

inline constexpr const char* primitive_property = "gltf_primitive";

// "UNSIGNED_SHORT", "VEC3", ... as the spec spells them (3.6.2.2); "5130" for unknown codes.
std::string component_type_name(int component_type);
std::string type_name(int type);
// Bytes of one component, or 0 for a code glTF does not define (DOUBLE and INT are not glTF 2.0).
std::size_t component_size(int component_type);
// Components of an element type (SCALAR 1 ... MAT4 16), or 0 for an unknown type.
std::size_t component_count(int type);
ScalarType scalar_type_of(int component_type);

// Per-component suffixes of vertex-property names: VEC2..VEC4 ".x" ".y" ".z" ".w", SCALAR none,
// matrices ".0" ... (column-major order, as stored).
std::string component_suffix(int type, std::size_t component);

// The bytes [offset, offset + size) of bufferView `view`, checked against its buffer.
// nk::Error "NAME: what: ..." otherwise.
struct ViewBytes {
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t stride = 0;  // byteStride, 0 when not given
};
ViewBytes view_bytes(const tinygltf::Model& model, int view, const std::string& name, const std::string& what);

// Every component of accessor `index` as T, element after element, with sparse substitution
// (3.6.2.3) applied; normalized integers stay raw. T is double (exact for every glTF component
// type), float (exact for FLOAT, which POSITION must be) or std::uint32_t (exact for the unsigned
// types of indices): the callers check the component type first. Tightly packed FLOAT or
// UNSIGNED_INT components read as float or std::uint32_t are copied as they are. Checks the
// accessor against its bufferView and buffer before anything is read or allocated, and caps the
// elements of accessors without a bufferView at `zero_element_limit` (their count is the only
// thing that would drive an allocation). `what` names the accessor's role in messages ("mesh 0
// primitive 1: POSITION").
template <typename T>
std::vector<T> read_accessor(const tinygltf::Model& model, int index, const std::string& name, const std::string& what,
                             std::size_t zero_element_limit);

}  // namespace gltf
}  // namespace nk

// Reading glTF accessors safely: every offset, stride and count is checked against the bytes
// that exist before anything is read or allocated (glTF 2.0, 3.6.2 "Accessors").
#include <cstring>
#include <limits>
#include <type_traits>

#include "gltf_source.hpp"
#include "io_common.hpp"

namespace nk::gltf {

std::string component_type_name(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    default: return std::to_string(component_type);
  }
}

std::string type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return std::to_string(type);
  }
}

std::size_t component_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

std::size_t component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4:
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

ScalarType scalar_type_of(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return ScalarType::Int8;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return ScalarType::UInt8;
    case TINYGLTF_COMPONENT_TYPE_SHORT: return ScalarType::Int16;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return ScalarType::UInt16;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return ScalarType::UInt32;
    default: return ScalarType::Float32;
  }
}

std::string component_suffix(int type, std::size_t component) {
  if (type == TINYGLTF_TYPE_SCALAR) return "";
  if (type == TINYGLTF_TYPE_VEC2 || type == TINYGLTF_TYPE_VEC3 || type == TINYGLTF_TYPE_VEC4)
    return std::string{'.', "xyzw"[component]};
  std::string suffix = ".";
  suffix += std::to_string(component);
  return suffix;
}

ViewBytes view_bytes(const tinygltf::Model& model, int view, const std::string& name, const std::string& what) {
  if (view < 0 || std::size_t(view) >= model.bufferViews.size())
    io::fail(name, fmt::format("{}: bufferView {} does not exist (the document has {})", what, view,
                               model.bufferViews.size()));
  const tinygltf::BufferView& v = model.bufferViews[std::size_t(view)];
  if (v.buffer < 0 || std::size_t(v.buffer) >= model.buffers.size())
    io::fail(name, fmt::format("{}: bufferView {} refers to buffer {}, but the document has {} buffers", what, view,
                               v.buffer, model.buffers.size()));
  const std::vector<unsigned char>& buffer = model.buffers[std::size_t(v.buffer)].data;
  if (v.byteOffset > buffer.size() || v.byteLength > buffer.size() - v.byteOffset)
    io::fail(name, fmt::format("{}: bufferView {} covers bytes {}..{} of buffer {}, which has {} bytes", what, view,
                               v.byteOffset, std::uint64_t(v.byteOffset) + v.byteLength, v.buffer, buffer.size()));
  // byteStride: 4..252 when given (3.6.2.4 "Data Alignment"); tinygltf reads a missing one as 0.
  return {buffer.data() + v.byteOffset, v.byteLength, v.byteStride};
}

namespace {

double load_component(const unsigned char* from, int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      std::int8_t v;
      std::memcpy(&v, from, 1);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *from;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      std::int16_t v;
      std::memcpy(&v, from, 2);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, from, 2);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      std::uint32_t v;
      std::memcpy(&v, from, 4);
      return v;
    }
    default: {
      float v;
      std::memcpy(&v, from, 4);
      return v;
    }
  }
}

// The bytes of `count` elements of `element_size` bytes at `offset` in a view, `stride` apart
// (0: tightly packed), checked to lie inside the view. Returns the stride to use.
std::size_t check_elements(const ViewBytes& view, std::uint64_t offset, std::uint64_t count, std::size_t element_size,
                           const std::string& name, const std::string& what, int view_index) {
  const std::size_t stride = view.stride != 0 ? view.stride : element_size;
  if (view.stride != 0 && view.stride < element_size)
    io::fail(name, fmt::format("{}: bufferView {} has byteStride {}, less than the {} bytes of one element", what,
                               view_index, view.stride, element_size));
  if (count == 0) return stride;
  // Last element ends at offset + stride * (count - 1) + element_size (3.6.2.4); in 64 bits
  // with count < 2^32 and stride <= 2^32 nothing overflows.
  const bool absurd = count > std::numeric_limits<std::uint32_t>::max() || offset > view.size;
  const std::uint64_t end =
      absurd ? std::numeric_limits<std::uint64_t>::max() : offset + std::uint64_t(stride) * (count - 1) + element_size;
  if (end > view.size)
    io::fail(
        name,
        fmt::format("{}: {} elements of {} bytes, {} bytes apart from byte {}, need {} bytes, but bufferView {} has {}",
                    what, count, element_size, stride, offset, end, view_index, view.size));
  return stride;
}

template <typename T>
void apply_sparse(const tinygltf::Model& model, const tinygltf::Accessor& accessor, std::size_t components,
                  std::vector<T>& values, const std::string& name, const std::string& what) {
  const auto& sparse = accessor.sparse;
  if (sparse.count < 1) io::fail(name, fmt::format("{}: sparse count {} is not positive", what, sparse.count));
  if (std::size_t(sparse.count) > accessor.count)
    io::fail(name, fmt::format("{}: sparse count {} is more than the accessor's {} elements", what, sparse.count,
                               accessor.count));
  const int index_type = sparse.indices.componentType;
  if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    io::fail(
        name,
        fmt::format(
            "{}: sparse indices have component type {}; they must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
            what, component_type_name(index_type)));
  if (sparse.indices.byteOffset < 0 || sparse.values.byteOffset < 0)
    io::fail(name, fmt::format("{}: sparse byteOffset is negative", what));
  const std::size_t count = std::size_t(sparse.count), index_size = component_size(index_type);
  const std::size_t value_size = component_size(accessor.componentType) * components;
  // Sparse indices and values are tightly packed (3.6.2.3): the views' byteStride does not apply.
  ViewBytes indices = view_bytes(model, sparse.indices.bufferView, name, what + " sparse indices");
  ViewBytes sparse_values = view_bytes(model, sparse.values.bufferView, name, what + " sparse values");
  indices.stride = 0;
  sparse_values.stride = 0;
  check_elements(indices, std::size_t(sparse.indices.byteOffset), count, index_size, name, what + " sparse indices",
                 sparse.indices.bufferView);
  check_elements(sparse_values, std::size_t(sparse.values.byteOffset), count, value_size, name, what + " sparse values",
                 sparse.values.bufferView);
  const unsigned char* index_bytes = indices.data + sparse.indices.byteOffset;
  const unsigned char* value_bytes = sparse_values.data + sparse.values.byteOffset;
  const std::size_t size = component_size(accessor.componentType);
  for (std::size_t k = 0; k < count; ++k) {
    const double target = load_component(index_bytes + k * index_size, index_type);
    if (target >= double(accessor.count))
      io::fail(name, fmt::format("{}: sparse index {} is {}, but the accessor has {} elements", what, k, target,
                                 accessor.count));
    for (std::size_t c = 0; c < components; ++c)
      values[std::size_t(target) * components + c] =
          T(load_component(value_bytes + k * value_size + c * size, accessor.componentType));
  }
}

// Whether a component of this type is stored as a T bit for bit (UNSIGNED_INT as std::uint32_t,
// FLOAT as float), so that tightly packed elements can be copied as they are.
template <typename T>
bool stored_as(int component_type) {
  if constexpr (std::is_same_v<T, std::uint32_t>) return component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  if constexpr (std::is_same_v<T, float>) return component_type == TINYGLTF_COMPONENT_TYPE_FLOAT;
  return false;
}

}  // namespace

template <typename T>
std::vector<T> read_accessor(const tinygltf::Model& model, int index, const std::string& name, const std::string& role,
                             std::size_t zero_element_limit) {
  if (index < 0 || std::size_t(index) >= model.accessors.size())
    io::fail(name,
             fmt::format("{}: accessor {} does not exist (the document has {})", role, index, model.accessors.size()));
  const tinygltf::Accessor& accessor = model.accessors[std::size_t(index)];
  const std::string what = fmt::format("{} accessor {}", role, index);
  const std::size_t size = component_size(accessor.componentType), components = component_count(accessor.type);
  if (size == 0)
    io::fail(name, fmt::format("{}: component type {} is not a glTF component type", what,
                               component_type_name(accessor.componentType)));
  if (components == 0) io::fail(name, fmt::format("{}: type {} is not a glTF accessor type", what, accessor.type));
  const std::size_t element_size = size * components;
  std::vector<T> values;
  if (accessor.bufferView >= 0) {
    const ViewBytes view = view_bytes(model, accessor.bufferView, name, what);
    const std::size_t stride =
        check_elements(view, accessor.byteOffset, accessor.count, element_size, name, what, accessor.bufferView);
    values.resize(accessor.count * components);
    const unsigned char* base = view.data + accessor.byteOffset;
    if (stride == element_size && stored_as<T>(accessor.componentType)) {
      if (!values.empty()) std::memcpy(values.data(), base, values.size() * sizeof(T));  // tightly packed
    } else {
      for (std::size_t e = 0; e < accessor.count; ++e)
        for (std::size_t c = 0; c < components; ++c)
          values[e * components + c] = T(load_component(base + e * stride + c * size, accessor.componentType));
    }
  } else {
    // No bufferView: all zeros (3.6.2.1), usually with a sparse substitution. Only the count
    // says how many, so it is capped by the input's size.
    if (accessor.count > zero_element_limit)
      io::fail(name,
               fmt::format(
                   "{}: {} elements without a bufferView are more than normalkit accepts for this input ({}: one per "
                   "byte of the file and its buffers)",
                   what, accessor.count, zero_element_limit));
    values.assign(accessor.count * components, T(0));
  }
  if (accessor.sparse.isSparse) apply_sparse(model, accessor, components, values, name, what);
  return values;
}

template std::vector<double> read_accessor<double>(const tinygltf::Model&, int, const std::string&, const std::string&,
                                                   std::size_t);
template std::vector<float> read_accessor<float>(const tinygltf::Model&, int, const std::string&, const std::string&,
                                                 std::size_t);
template std::vector<std::uint32_t> read_accessor<std::uint32_t>(const tinygltf::Model&, int, const std::string&,
                                                                 const std::string&, std::size_t);

}  // namespace nk::gltf

// PLY, the polygon file format of Greg Turk (Stanford, 1994): reading and writing.
//
// A PLY file is a text header followed by a body. The header names the encoding (ascii,
// binary_little_endian, binary_big_endian), then declares elements in order ("element vertex 8"),
// each with its properties: a scalar ("property float x") or a list ("property list uchar int
// vertex_indices": a count of the first type, then that many items of the second). Scalar types
// have two spellings, classic (char uchar short ushort int uint float double) and sized (int8
// uint8 int16 uint16 int32 uint32 float32 float64). Comments ("comment ...") and "obj_info ..."
// lines may appear anywhere in the header, which ends with "end_header". The body holds every
// element's instances in declaration order: whitespace-separated numbers in ascii, packed values
// of the declared types in binary.
//
// What goes where in nk::Mesh (docs/io-ply-stl.md has the full table):
//   element vertex: x y z -> positions; nx ny nz -> normals; s t, u v, texture_u texture_v or
//     texture_s texture_t -> texcoords; every other property -> vertex_properties.
//   element face: the first list named vertex_indices or vertex_index -> indices (and
//     face_offsets when some face is not a triangle); every other property -> face_properties.
//   any other element -> extra_elements, verbatim.
//   comments, obj_info and the encoding are kept, and so are the declarations themselves
//   (ply_vertex_layout, ply_face_layout, ply_element_order), so write_ply can store the mesh back
//   with the same names, types and order.
//
// Header counts come from the file and are not trusted: before anything is allocated the reader
// checks that the rest of the file can hold the declared elements at their smallest size.
//
// Binary speed: a vertex element of scalars only is read column by column at a fixed stride
// (x y z float32 in native order by memcpy), and a face element holding only an index list is
// first read on the guess that every face is a triangle (one memcpy per face); the general
// per-value reader takes over whenever a guess fails, and it is also the one that reports
// errors with their exact place.
//
// Ascii speed: a body of 16 MB and more is cut at line ends and read on all threads, on the
// guess that each line holds one instance (read_ascii_body_in_pieces, below); the sequential
// token reader takes over when the guess fails, and for every error.
#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <tbb/parallel_for.h>

#include "io_common.hpp"

namespace nk {
namespace {

// --- scalar types -------------------------------------------------------------------------

struct TypeSpelling {
  std::string_view classic, sized;
  ScalarType type;
};
constexpr TypeSpelling type_spellings[] = {
    {"char", "int8", ScalarType::Int8},        {"uchar", "uint8", ScalarType::UInt8},
    {"short", "int16", ScalarType::Int16},     {"ushort", "uint16", ScalarType::UInt16},
    {"int", "int32", ScalarType::Int32},       {"uint", "uint32", ScalarType::UInt32},
    {"float", "float32", ScalarType::Float32}, {"double", "float64", ScalarType::Float64},
};

std::optional<ScalarType> parse_type(std::string_view word) {
  for (const TypeSpelling& spelling : type_spellings)
    if (word == spelling.classic || word == spelling.sized) return spelling.type;
  return std::nullopt;
}

// Written with the classic spelling, which every PLY reader knows.
std::string_view type_name(ScalarType type) {
  for (const TypeSpelling& spelling : type_spellings)
    if (spelling.type == type) return spelling.classic;
  return "?";
}

std::size_t size_of(ScalarType type) {
  switch (type) {
    case ScalarType::Int8:
    case ScalarType::UInt8: return 1;
    case ScalarType::Int16:
    case ScalarType::UInt16: return 2;
    case ScalarType::Int32:
    case ScalarType::UInt32:
    case ScalarType::Float32: return 4;
    case ScalarType::Float64: return 8;
  }
  return 0;
}

bool is_integer(ScalarType type) { return type != ScalarType::Float32 && type != ScalarType::Float64; }

double lowest_of(ScalarType type) {
  switch (type) {
    case ScalarType::Int8: return -128;
    case ScalarType::Int16: return -32768;
    case ScalarType::Int32: return -2147483648.0;
    default: return 0;
  }
}
double highest_of(ScalarType type) {
  switch (type) {
    case ScalarType::Int8: return 127;
    case ScalarType::UInt8: return 255;
    case ScalarType::Int16: return 32767;
    case ScalarType::UInt16: return 65535;
    case ScalarType::Int32: return 2147483647.0;
    case ScalarType::UInt32: return 4294967295.0;
    default: return std::numeric_limits<double>::max();
  }
}

// An integer type's value must be integral and in range; float32 and float64 take anything.
bool fits(double value, ScalarType type) {
  if (!is_integer(type)) return true;
  return value == std::floor(value) && value >= lowest_of(type) && value <= highest_of(type);
}

// --- binary values ------------------------------------------------------------------------

template <typename Unsigned>
Unsigned byte_swapped(Unsigned bits) {
  if constexpr (sizeof(Unsigned) == 2) return __builtin_bswap16(bits);
  if constexpr (sizeof(Unsigned) == 4) return __builtin_bswap32(bits);
  if constexpr (sizeof(Unsigned) == 8) return __builtin_bswap64(bits);
  return bits;
}

template <std::size_t size>
struct UnsignedOfSize;
template <>
struct UnsignedOfSize<1> {
  using Type = std::uint8_t;
};
template <>
struct UnsignedOfSize<2> {
  using Type = std::uint16_t;
};
template <>
struct UnsignedOfSize<4> {
  using Type = std::uint32_t;
};
template <>
struct UnsignedOfSize<8> {
  using Type = std::uint64_t;
};

template <typename T>
T load(const char* from, bool swap) {
  using Bits = typename UnsignedOfSize<sizeof(T)>::Type;
  Bits bits;
  std::memcpy(&bits, from, sizeof bits);
  if (swap) bits = byte_swapped(bits);
  return std::bit_cast<T>(bits);
}

template <typename T>
void store(char* to, T value, bool swap) {
  using Bits = typename UnsignedOfSize<sizeof(T)>::Type;
  Bits bits = std::bit_cast<Bits>(value);
  if (swap) bits = byte_swapped(bits);
  std::memcpy(to, &bits, sizeof bits);
}

// Every PLY scalar type converts to double exactly.
double load_as_double(const char* from, ScalarType type, bool swap) {
  switch (type) {
    case ScalarType::Int8: return load<std::int8_t>(from, swap);
    case ScalarType::UInt8: return load<std::uint8_t>(from, swap);
    case ScalarType::Int16: return load<std::int16_t>(from, swap);
    case ScalarType::UInt16: return load<std::uint16_t>(from, swap);
    case ScalarType::Int32: return load<std::int32_t>(from, swap);
    case ScalarType::UInt32: return load<std::uint32_t>(from, swap);
    case ScalarType::Float32: return load<float>(from, swap);
    case ScalarType::Float64: return load<double>(from, swap);
  }
  return 0;
}

// `value` must fit `type` (checked by the writer's validation pass).
void store_from_double(char* to, double value, ScalarType type, bool swap) {
  switch (type) {
    case ScalarType::Int8: store(to, static_cast<std::int8_t>(value), swap); return;
    case ScalarType::UInt8: store(to, static_cast<std::uint8_t>(value), swap); return;
    case ScalarType::Int16: store(to, static_cast<std::int16_t>(value), swap); return;
    case ScalarType::UInt16: store(to, static_cast<std::uint16_t>(value), swap); return;
    case ScalarType::Int32: store(to, static_cast<std::int32_t>(value), swap); return;
    case ScalarType::UInt32: store(to, static_cast<std::uint32_t>(value), swap); return;
    case ScalarType::Float32: store(to, static_cast<float>(value), swap); return;
    case ScalarType::Float64: store(to, value, swap); return;
  }
}

enum class Encoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

std::string_view encoding_name(Encoding encoding) {
  switch (encoding) {
    case Encoding::Ascii: return "ascii";
    case Encoding::BinaryLittleEndian: return "binary_little_endian";
    case Encoding::BinaryBigEndian: return "binary_big_endian";
  }
  return "?";
}

bool needs_swap(Encoding encoding) {
  return (encoding == Encoding::BinaryLittleEndian) != (std::endian::native == std::endian::little);
}

// Text from a file, made safe to quote in an error message.
std::string quoted(std::string_view text) {
  constexpr std::size_t longest = 40;
  std::string result = "'";
  for (std::size_t i = 0; i < std::min(text.size(), longest); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    result += (c >= 32 && c < 127) ? static_cast<char>(c) : '?';
  }
  if (text.size() > longest) result += "...";
  return result + "'";
}

// --- header -------------------------------------------------------------------------------

struct PropertyDeclaration {
  std::string name;
  ScalarType type = ScalarType::Float32;
  bool is_list = false;
  ScalarType count_type = ScalarType::UInt8;
  std::size_t line = 0;
};

struct ElementDeclaration {
  std::string name;
  std::uint64_t count = 0;
  std::size_t line = 0;
  std::vector<PropertyDeclaration> properties;

  // Bytes an instance takes at least: in binary, lists may be empty; in ascii, every property
  // is at least one character and a separator.
  std::uint64_t smallest_binary_size() const {
    std::uint64_t size = 0;
    for (const PropertyDeclaration& property : properties)
      size += property.is_list ? size_of(property.count_type) : size_of(property.type);
    return size;
  }
  std::uint64_t smallest_ascii_size() const { return 2 * properties.size(); }
  const PropertyDeclaration* find(std::string_view property_name) const {
    for (const PropertyDeclaration& property : properties)
      if (property.name == property_name) return &property;
    return nullptr;
  }
};

struct Header {
  Encoding encoding = Encoding::Ascii;
  std::vector<ElementDeclaration> elements;
  std::vector<std::string> comments, obj_info;
  std::size_t body_offset = 0;  // first byte after end_header's line
  std::size_t body_line = 0;    // line number of that byte (ascii error messages)
  std::size_t end_line = 0;     // line number of end_header
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t begin = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > begin) words.push_back(line.substr(begin, i - begin));
  }
  return words;
}

// The text of a "comment ..." or "obj_info ..." line after the keyword and one separator,
// otherwise verbatim.
std::string text_after_keyword(std::string_view line, std::string_view keyword) {
  std::string_view rest = line.substr(line.find(keyword) + keyword.size());
  if (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  return std::string(rest);
}

class HeaderReader {
 public:
  HeaderReader(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  Header read() {
    std::string_view line;
    if (!next_line(line)) io::fail_at_line(name_, 1, "empty file (a PLY file starts with 'ply')");
    if (split_words(line) != std::vector<std::string_view>{"ply"})
      io::fail_at_line(name_, 1, "not a PLY file: the first line is " + quoted(line) + ", expected 'ply'");
    bool have_format = false;
    while (next_line(line)) {
      const std::vector<std::string_view> words = split_words(line);
      if (words.empty()) continue;
      const std::string_view keyword = words[0];
      if (keyword == "format") {
        read_format(words, have_format);
      } else if (keyword == "comment") {
        header_.comments.push_back(text_after_keyword(line, "comment"));
      } else if (keyword == "obj_info") {
        header_.obj_info.push_back(text_after_keyword(line, "obj_info"));
      } else if (keyword == "element") {
        read_element(words);
      } else if (keyword == "property") {
        read_property(words);
      } else if (keyword == "end_header") {
        if (words.size() != 1) fail("unexpected words after end_header");
        if (!have_format) fail("no format line before end_header");
        header_.end_line = line_;
        header_.body_offset = position_;
        header_.body_line = line_ + 1;
        return std::move(header_);
      } else {
        // Some exporters (Blender 2.4x) write a bare line of text into the header. It is kept
        // as a comment, which is what it was meant to be.
        header_.comments.emplace_back(line);
      }
    }
    fail("the header has no end_header line");
  }

 private:
  bool next_line(std::string_view& line) {
    if (position_ >= bytes_.size()) return false;
    const std::size_t end = bytes_.find('\n', position_);
    const std::size_t stop = end == std::string_view::npos ? bytes_.size() : end;
    line = bytes_.substr(position_, stop - position_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    position_ = end == std::string_view::npos ? bytes_.size() : end + 1;
    ++line_;
    return true;
  }

  [[noreturn]] void fail(const std::string& what) const { io::fail_at_line(name_, line_, what); }

  void read_format(const std::vector<std::string_view>& words, bool& have_format) {
    if (have_format) fail("second format line");
    if (words.size() != 3) fail("expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
    if (words[1] == "ascii")
      header_.encoding = Encoding::Ascii;
    else if (words[1] == "binary_little_endian")
      header_.encoding = Encoding::BinaryLittleEndian;
    else if (words[1] == "binary_big_endian")
      header_.encoding = Encoding::BinaryBigEndian;
    else
      fail("unknown format " + quoted(words[1]) + " (expected ascii, binary_little_endian or binary_big_endian)");
    if (words[2] != "1.0" && words[2] != "1") fail("unsupported PLY version " + quoted(words[2]) + " (expected 1.0)");
    if (!header_.elements.empty()) fail("the format line must come before the first element");
    have_format = true;
  }

  void read_element(const std::vector<std::string_view>& words) {
    if (words.size() != 3) fail("expected 'element <name> <count>'");
    ElementDeclaration element;
    element.name = std::string(words[1]);
    element.line = line_;
    const std::string_view count = words[2];
    const auto [end, error] = std::from_chars(count.data(), count.data() + count.size(), element.count);
    if (error != std::errc() || end != count.data() + count.size())
      fail("element count " + quoted(count) + " is not a non-negative integer");
    for (const ElementDeclaration& other : header_.elements)
      if (other.name == element.name && (element.name == "vertex" || element.name == "face"))
        fail("second element '" + element.name + "'");
    header_.elements.push_back(std::move(element));
  }

  ScalarType type_of(std::string_view word) const {
    const std::optional<ScalarType> type = parse_type(word);
    if (!type) fail("unknown property type " + quoted(word));
    return *type;
  }

  void read_property(const std::vector<std::string_view>& words) {
    if (header_.elements.empty()) fail("property before any element");
    PropertyDeclaration property;
    property.line = line_;
    if (words.size() >= 2 && words[1] == "list") {
      if (words.size() != 5) fail("expected 'property list <count type> <item type> <name>'");
      property.is_list = true;
      property.count_type = type_of(words[2]);
      if (!is_integer(property.count_type)) fail("list count type " + quoted(words[2]) + " is not an integer type");
      property.type = type_of(words[3]);
      property.name = std::string(words[4]);
    } else {
      if (words.size() != 3) fail("expected 'property <type> <name>'");
      property.type = type_of(words[1]);
      property.name = std::string(words[2]);
    }
    ElementDeclaration& element = header_.elements.back();
    if (element.find(property.name))
      fail("element '" + element.name + "' declares property '" + property.name + "' twice");
    element.properties.push_back(std::move(property));
  }

  std::string_view bytes_;
  const std::string& name_;
  std::size_t position_ = 0;
  std::size_t line_ = 0;
  Header header_;
};

// --- where each property goes -------------------------------------------------------------

enum class Target : std::uint8_t {
  PositionX,
  PositionY,
  PositionZ,
  NormalX,
  NormalY,
  NormalZ,
  TexcoordU,
  TexcoordV,
  Indices,
  Column
};

// The texture coordinate names PLY writers use, in order of preference.
constexpr std::pair<std::string_view, std::string_view> texcoord_names[] = {
    {"s", "t"}, {"u", "v"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}};

bool is_index_list_name(std::string_view name) { return name == "vertex_indices" || name == "vertex_index"; }

template <typename Declaration>
bool is_scalar_named(const std::vector<Declaration>& properties, std::string_view name) {
  for (const Declaration& property : properties)
    if (property.name == name) return !property.is_list;
  return false;
}

// The texcoord pair an element's properties hold, if any: both names present as scalars.
template <typename Declaration>
std::optional<std::pair<std::string_view, std::string_view>> texcoord_pair(const std::vector<Declaration>& properties) {
  for (const auto& pair : texcoord_names)
    if (is_scalar_named(properties, pair.first) && is_scalar_named(properties, pair.second)) return pair;
  return std::nullopt;
}

template <typename Declaration>
bool has_normals(const std::vector<Declaration>& properties) {
  return is_scalar_named(properties, "nx") && is_scalar_named(properties, "ny") && is_scalar_named(properties, "nz");
}

// Per property of an element: its target, and for Column its index among the element's columns.
struct Route {
  Target target = Target::Column;
  std::size_t column = 0;
};

std::vector<Route> vertex_routes(const ElementDeclaration& element) {
  const bool normals = has_normals(element.properties);
  const auto texcoords = texcoord_pair(element.properties);
  std::vector<Route> routes;
  std::size_t columns = 0;
  for (const PropertyDeclaration& property : element.properties) {
    const std::string_view name = property.name;
    Route route;
    if (!property.is_list && name == "x")
      route.target = Target::PositionX;
    else if (!property.is_list && name == "y")
      route.target = Target::PositionY;
    else if (!property.is_list && name == "z")
      route.target = Target::PositionZ;
    else if (normals && name == "nx")
      route.target = Target::NormalX;
    else if (normals && name == "ny")
      route.target = Target::NormalY;
    else if (normals && name == "nz")
      route.target = Target::NormalZ;
    else if (texcoords && name == texcoords->first)
      route.target = Target::TexcoordU;
    else if (texcoords && name == texcoords->second)
      route.target = Target::TexcoordV;
    else
      route.column = columns++;
    routes.push_back(route);
  }
  return routes;
}

std::vector<Route> face_routes(const ElementDeclaration& element) {
  std::vector<Route> routes;
  std::size_t columns = 0;
  bool have_indices = false;
  for (const PropertyDeclaration& property : element.properties) {
    Route route;
    if (!have_indices && property.is_list && is_index_list_name(property.name)) {
      route.target = Target::Indices;
      have_indices = true;
    } else {
      route.column = columns++;
    }
    routes.push_back(route);
  }
  return routes;
}

std::vector<Route> column_routes(const ElementDeclaration& element) {
  std::vector<Route> routes(element.properties.size());
  for (std::size_t i = 0; i < routes.size(); ++i) routes[i].column = i;
  return routes;
}

Property empty_property(const PropertyDeclaration& declaration) {
  Property property;
  property.name = declaration.name;
  property.type = declaration.type;
  property.is_list = declaration.is_list;
  property.list_count_type = declaration.count_type;
  return property;
}

// --- checks before the body ---------------------------------------------------------------

std::uint64_t saturating_multiply(std::uint64_t a, std::uint64_t b) {
  std::uint64_t product = 0;
  return __builtin_mul_overflow(a, b, &product) ? std::numeric_limits<std::uint64_t>::max() : product;
}

void check_header(const Header& header, std::size_t file_size, const std::string& name) {
  const ElementDeclaration* vertex = nullptr;
  for (const ElementDeclaration& element : header.elements) {
    if (element.name == "vertex") vertex = &element;
    if (element.name == "face") {
      for (const PropertyDeclaration& property : element.properties)
        if (property.is_list && is_index_list_name(property.name) && !is_integer(property.type))
          io::fail_at_line(name, property.line,
                           "face property '" + property.name + "' must be a list of an integer type");
      const bool has_index_list = std::any_of(
          element.properties.begin(), element.properties.end(),
          [](const PropertyDeclaration& property) { return property.is_list && is_index_list_name(property.name); });
      if (!has_index_list) io::fail_at_line(name, element.line, "element 'face' has no vertex_indices list");
      if (element.count > std::numeric_limits<std::uint32_t>::max())
        io::fail_at_line(name, element.line, "more faces than 32-bit indices can number");
    }
  }
  if (!vertex) io::fail_at_line(name, header.end_line, "the header declares no 'vertex' element");
  for (const char* axis : {"x", "y", "z"}) {
    const PropertyDeclaration* property = vertex->find(axis);
    if (!property) io::fail_at_line(name, vertex->line, fmt::format("element 'vertex' has no property '{}'", axis));
    if (property->is_list)
      io::fail_at_line(name, property->line, fmt::format("vertex property '{}' must not be a list", axis));
  }
  if (vertex->count > std::numeric_limits<std::uint32_t>::max())
    io::fail_at_line(name, vertex->line, "more vertices than 32-bit indices can number");

  // Counts are untrusted: the declared elements must fit in what follows the header, at their
  // smallest possible size, before anything is allocated for them. (An ascii body of k values
  // needs at least 2k - 1 bytes.)
  const std::uint64_t body_size = file_size - header.body_offset;
  const bool ascii = header.encoding == Encoding::Ascii;
  std::uint64_t needed = 0;
  for (const ElementDeclaration& element : header.elements) {
    const std::uint64_t smallest = ascii ? element.smallest_ascii_size() : element.smallest_binary_size();
    const std::uint64_t this_element = saturating_multiply(element.count, smallest);
    needed = std::min(std::numeric_limits<std::uint64_t>::max() / 2, needed) +
             std::min(std::numeric_limits<std::uint64_t>::max() / 2, this_element);
    if ((ascii ? needed - std::min<std::uint64_t>(needed, 1) : needed) > body_size)
      io::fail_at_line(
          name, element.line,
          fmt::format("element '{}' declares {} entries, but the {} bytes after the header cannot hold them",
                      element.name, element.count, body_size));
  }
}

// --- the body: sources of values ----------------------------------------------------------

// Which instance is being read, for error messages ("vertex 5 of 8").
struct Place {
  const ElementDeclaration* element = nullptr;
  std::uint64_t index = 0;
  std::string describe() const { return fmt::format("{} {}", element->name, index); }
};

// One ascii value: the word read as a scalar of `type` (a leading '+' allowed), as both ascii
// readers (AsciiSource, LineSource) read it. Ok; Unfit: an integer outside the type's range;
// OutOfRange: beyond what from_chars can represent; NotANumber: anything else.
enum class WordValue { Ok, Unfit, OutOfRange, NotANumber };

WordValue read_word(std::string_view word, ScalarType type, double& value) {
  const char* begin = word.data();
  const char* end = word.data() + word.size();
  if (begin != end && *begin == '+') ++begin;
  value = 0;
  std::from_chars_result result{};
  if (type == ScalarType::Float32) {
    float single = 0;
    result = std::from_chars(begin, end, single);
    value = single;
  } else if (type == ScalarType::Float64) {
    result = std::from_chars(begin, end, value);
  } else {
    // Plain digits (indices, list counts, colours: most words of a mesh) are read here, to the
    // value from_chars gives them, in a fifth of its time.
    if (end - begin > 0 && end - begin <= 18 && std::all_of(begin, end, [](char c) { return c >= '0' && c <= '9'; })) {
      std::int64_t integer = 0;
      for (const char* c = begin; c != end; ++c) integer = 10 * integer + (*c - '0');
      value = static_cast<double>(integer);
      return fits(value, type) ? WordValue::Ok : WordValue::Unfit;
    }
    std::int64_t integer = 0;
    result = std::from_chars(begin, end, integer);
    value = static_cast<double>(integer);
    if (result.ec == std::errc() && result.ptr == end && !fits(value, type)) return WordValue::Unfit;
  }
  if (result.ec == std::errc::result_out_of_range) return WordValue::OutOfRange;
  if (result.ec != std::errc() || result.ptr != end) return WordValue::NotANumber;
  return WordValue::Ok;
}

// ASCII body: whitespace-separated tokens; line breaks are not significant, only counted.
class AsciiSource {
 public:
  AsciiSource(std::string_view bytes, std::size_t offset, std::size_t line, const std::string& name)
      : bytes_(bytes), position_(offset), line_(line), name_(name) {}

  Place place;

  [[noreturn]] void fail(const std::string& what) const { io::fail_at_line(name_, token_line_, what); }

  // The next value of a scalar of `type`, checked against its range.
  double scalar(ScalarType type, const PropertyDeclaration& property) {
    const std::string_view word = token();
    double value = 0;
    switch (read_word(word, type, value)) {
      case WordValue::Ok: break;
      case WordValue::Unfit:
        fail(fmt::format("{}, property '{}': {} is out of range for {}", place.describe(), property.name, word,
                         type_name(type)));
      case WordValue::OutOfRange:
        fail(fmt::format("{}, property '{}': {} is out of range for {}", place.describe(), property.name, quoted(word),
                         type_name(type)));
      case WordValue::NotANumber:
        fail(fmt::format("{}, property '{}': {} is not {}", place.describe(), property.name, quoted(word),
                         is_integer(type) ? "an integer" : "a number"));
    }
    return value;
  }

  std::uint64_t list_count(const PropertyDeclaration& property) {
    const double count = scalar(property.count_type, property);
    return checked_count(count, property);
  }

  std::uint64_t checked_count(double count, const PropertyDeclaration& property) const {
    if (count < 0) fail(fmt::format("{}: list '{}' has a negative count {}", place.describe(), property.name, count));
    // Each item takes at least two bytes (a digit and a separator).
    if (count > double(bytes_.size() - position_) / 2 + 1)
      fail(fmt::format("{}: list '{}' has count {}, more than the rest of the file can hold", place.describe(),
                       property.name, count));
    return static_cast<std::uint64_t>(count);
  }

  // After the last element only whitespace may follow.
  void expect_end() {
    skip_space();
    if (position_ < bytes_.size()) {
      token_line_ = line_;
      std::size_t end = position_;
      while (end < bytes_.size() && !is_space(bytes_[end])) ++end;
      fail("unexpected data after the last element: " + quoted(bytes_.substr(position_, end - position_)));
    }
  }

 private:
  void skip_space() {
    while (position_ < bytes_.size() && is_space(bytes_[position_])) {
      if (bytes_[position_] == '\n') ++line_;
      ++position_;
    }
  }

  std::string_view token() {
    skip_space();
    token_line_ = line_;
    if (position_ >= bytes_.size())
      fail(fmt::format("file ends inside {} of {}", place.describe(), place.element->count));
    const std::size_t begin = position_;
    while (position_ < bytes_.size() && !is_space(bytes_[position_])) ++position_;
    return bytes_.substr(begin, position_ - begin);
  }

  std::string_view bytes_;
  std::size_t position_;
  std::size_t line_;
  std::size_t token_line_ = 0;
  const std::string& name_;
};

// Binary body: packed values of the declared types, byte-swapped when the file's order is not
// the machine's.
class BinarySource {
 public:
  BinarySource(std::string_view bytes, std::size_t offset, bool swap, const std::string& name)
      : bytes_(bytes), position_(offset), swap_(swap), name_(name) {}

  Place place;

  [[noreturn]] void fail(const std::string& what) const { io::fail_at_byte(name_, value_position_, what); }

  double scalar(ScalarType type, const PropertyDeclaration&) {
    const std::size_t size = size_of(type);
    value_position_ = position_;
    if (bytes_.size() - position_ < size)
      fail(fmt::format("file ends inside {} of {}", place.describe(), place.element->count));
    const double value = load_as_double(bytes_.data() + position_, type, swap_);
    position_ += size;
    return value;
  }

  std::uint64_t list_count(const PropertyDeclaration& property) {
    const double count = scalar(property.count_type, property);
    if (count < 0) fail(fmt::format("{}: list '{}' has a negative count {}", place.describe(), property.name, count));
    if (count * double(size_of(property.type)) > double(bytes_.size() - position_))
      fail(fmt::format("{}: list '{}' has count {}, more than the rest of the file can hold", place.describe(),
                       property.name, count));
    return static_cast<std::uint64_t>(count);
  }

  // Trailing bytes: a line break or other whitespace some writers append is accepted; anything
  // else means the header does not describe the file.
  void expect_end() {
    const std::string_view rest = bytes_.substr(position_);
    if (std::all_of(rest.begin(), rest.end(), is_space)) return;
    value_position_ = position_;
    fail(fmt::format("{} bytes of unexpected data after the last element", rest.size()));
  }

  std::size_t position() const { return position_; }
  void skip_to(std::size_t position) { position_ = position; }
  bool swap() const { return swap_; }
  std::string_view bytes() const { return bytes_; }

 private:
  std::string_view bytes_;
  std::size_t position_;
  std::size_t value_position_ = 0;
  bool swap_;
  const std::string& name_;
};

// --- the body: filling the mesh -----------------------------------------------------------

// The destination of one element: its routes and the arrays they fill.
struct ElementFill {
  enum class Kind { Vertex, Face, Extra } kind = Kind::Extra;
  const ElementDeclaration* declaration = nullptr;
  std::vector<Route> routes;
  std::vector<Property> columns;
};

void require_finite(float value, const char* what, std::uint64_t vertex, const auto& source) {
  if (!std::isfinite(value)) source.fail(fmt::format("vertex {}: {} is not finite ({})", vertex, what, value));
}

// Where an element's values go: the per-vertex arrays of the mesh (sized beforehand, written by
// instance), and the arrays that grow -- the mesh's own, or one piece's (read_ply_in_chunks).
struct ElementSink {
  Mesh& mesh;
  std::vector<std::uint32_t>& indices;
  std::vector<std::uint32_t>& face_offsets;  // one entry per face: the end of its corners in indices
  std::vector<Property>& columns;            // fill.columns's layout
};

// The float of the per-vertex arrays that a route other than Indices and Column fills for vertex i.
float* vertex_float(Mesh& mesh, Target target, std::uint64_t i) {
  switch (target) {
    case Target::PositionX: return &mesh.positions[i].x;
    case Target::PositionY: return &mesh.positions[i].y;
    case Target::PositionZ: return &mesh.positions[i].z;
    case Target::NormalX: return &mesh.normals[i].x;
    case Target::NormalY: return &mesh.normals[i].y;
    case Target::NormalZ: return &mesh.normals[i].z;
    case Target::TexcoordU: return &mesh.texcoords[i].x;
    case Target::TexcoordV: return &mesh.texcoords[i].y;
    case Target::Indices:
    case Target::Column: break;
  }
  std::abort();  // not a per-vertex route
}

// Reads instance i of one element, value by value: the general path (ascii, lists, mixed
// types) and the one that reports errors.
template <typename Source>
void read_instance(Source& source, const ElementFill& fill, std::uint64_t i, std::uint32_t vertex_count,
                   ElementSink& sink) {
  const ElementDeclaration& element = *fill.declaration;
  Mesh& mesh = sink.mesh;
  source.place.index = i;
  for (std::size_t p = 0; p < element.properties.size(); ++p) {
    const PropertyDeclaration& property = element.properties[p];
    const Route& route = fill.routes[p];
    if (route.target == Target::Indices) {
      const std::uint64_t count = source.list_count(property);
      if (count < 3) source.fail(fmt::format("face {} has {} corners; a face needs at least 3", i, count));
      if (sink.indices.size() + count > std::numeric_limits<std::uint32_t>::max())
        source.fail("more corners than 32-bit offsets can number");
      for (std::uint64_t k = 0; k < count; ++k) {
        const double index = source.scalar(property.type, property);
        if (index < 0 || index >= vertex_count)
          source.fail(fmt::format("index {} of face {} is {}, but there are {} vertices", k, i, index, vertex_count));
        sink.indices.push_back(static_cast<std::uint32_t>(index));
      }
      sink.face_offsets.push_back(static_cast<std::uint32_t>(sink.indices.size()));
      continue;
    }
    if (route.target == Target::Column) {
      Property& column = sink.columns[route.column];
      if (!property.is_list) {
        column.values.push_back(source.scalar(property.type, property));
        continue;
      }
      const std::uint64_t count = source.list_count(property);
      if (column.values.size() + count > std::numeric_limits<std::uint32_t>::max())
        source.fail(fmt::format("list property '{}' holds more values than 32-bit offsets can number", property.name));
      for (std::uint64_t k = 0; k < count; ++k) column.values.push_back(source.scalar(property.type, property));
      column.list_offsets.push_back(static_cast<std::uint32_t>(column.values.size()));
      continue;
    }
    // What is left is a per-vertex float, named as its property ("x", "nx", "u", ...).
    const auto value = static_cast<float>(source.scalar(property.type, property));
    require_finite(value, property.name.c_str(), i, source);
    *vertex_float(mesh, route.target, i) = value;
  }
}

// Reads every instance of one element into the mesh (face_offsets starts with its 0).
template <typename Source>
void read_element_values(Source& source, ElementFill& fill, Mesh& mesh, std::uint32_t vertex_count,
                         std::vector<std::uint32_t>& face_offsets) {
  const ElementDeclaration& element = *fill.declaration;
  source.place = {&element, 0};
  if (element.properties.empty()) return;  // nothing to read, however many are declared
  if (fill.kind == ElementFill::Kind::Face) mesh.indices.reserve(3 * element.count);
  ElementSink sink{mesh, mesh.indices, face_offsets, fill.columns};
  for (std::uint64_t i = 0; i < element.count; ++i) read_instance(source, fill, i, vertex_count, sink);
}

// Fast path for a binary element of scalars only: a fixed stride, read column by column.
template <typename T>
void copy_column(const char* base, std::size_t stride, std::size_t count, bool swap, auto&& put) {
  for (std::size_t i = 0; i < count; ++i) put(i, load<T>(base + i * stride, swap));
}

template <typename Put>
void copy_column_of_type(ScalarType type, const char* base, std::size_t stride, std::size_t count, bool swap,
                         Put&& put) {
  switch (type) {
    case ScalarType::Int8: copy_column<std::int8_t>(base, stride, count, swap, put); return;
    case ScalarType::UInt8: copy_column<std::uint8_t>(base, stride, count, swap, put); return;
    case ScalarType::Int16: copy_column<std::int16_t>(base, stride, count, swap, put); return;
    case ScalarType::UInt16: copy_column<std::uint16_t>(base, stride, count, swap, put); return;
    case ScalarType::Int32: copy_column<std::int32_t>(base, stride, count, swap, put); return;
    case ScalarType::UInt32: copy_column<std::uint32_t>(base, stride, count, swap, put); return;
    case ScalarType::Float32: copy_column<float>(base, stride, count, swap, put); return;
    case ScalarType::Float64: copy_column<double>(base, stride, count, swap, put); return;
  }
}

bool all_scalars(const ElementDeclaration& element) {
  return std::none_of(element.properties.begin(), element.properties.end(),
                      [](const PropertyDeclaration& property) { return property.is_list; });
}

// Returns false (reading nothing) when a value is not finite or the file is too short, so that
// the general path reports it.
bool read_fixed_element(BinarySource& source, ElementFill& fill, Mesh& mesh) {
  const ElementDeclaration& element = *fill.declaration;
  const std::size_t count = element.count;
  const std::size_t stride = element.smallest_binary_size();
  // The header check counted earlier lists at their smallest; they may have taken more.
  if (saturating_multiply(count, stride) > source.bytes().size() - source.position()) return false;
  const char* base = source.bytes().data() + source.position();
  const bool swap = source.swap();
  std::vector<std::size_t> offsets;
  for (std::size_t offset = 0; const PropertyDeclaration& property : element.properties) {
    offsets.push_back(offset);
    offset += size_of(property.type);
  }
  for (Property& column : fill.columns) column.values.resize(count);

  // x y z as consecutive native float32: straight copies into Vec3.
  std::size_t xyz_done = 0;
  if (fill.kind == ElementFill::Kind::Vertex && !swap) {
    for (std::size_t p = 0; p + 2 < element.properties.size(); ++p) {
      if (fill.routes[p].target == Target::PositionX && fill.routes[p + 1].target == Target::PositionY &&
          fill.routes[p + 2].target == Target::PositionZ && element.properties[p].type == ScalarType::Float32 &&
          element.properties[p + 1].type == ScalarType::Float32 &&
          element.properties[p + 2].type == ScalarType::Float32) {
        if (stride == sizeof(Vec3)) {
          if (count > 0) std::memcpy(mesh.positions.data(), base, count * sizeof(Vec3));
        } else {
          for (std::size_t i = 0; i < count; ++i)
            std::memcpy(&mesh.positions[i], base + i * stride + offsets[p], sizeof(Vec3));
        }
        xyz_done = p + 1;
      }
    }
  }

  bool finite = true;
  for (std::size_t p = 0; p < element.properties.size(); ++p) {
    const Route route = fill.routes[p];
    const char* column_base = base + offsets[p];
    const ScalarType type = element.properties[p].type;
    if (xyz_done && p + 1 >= xyz_done && p + 1 < xyz_done + 3) continue;
    // Every float target is one component of one per-vertex array.
    auto copy_into = [&](auto& array, auto component) {
      copy_column_of_type(type, column_base, stride, count, swap,
                          [&](std::size_t i, auto value) { array[i].*component = static_cast<float>(value); });
    };
    switch (route.target) {
      case Target::PositionX: copy_into(mesh.positions, &Vec3::x); break;
      case Target::PositionY: copy_into(mesh.positions, &Vec3::y); break;
      case Target::PositionZ: copy_into(mesh.positions, &Vec3::z); break;
      case Target::NormalX: copy_into(mesh.normals, &Vec3::x); break;
      case Target::NormalY: copy_into(mesh.normals, &Vec3::y); break;
      case Target::NormalZ: copy_into(mesh.normals, &Vec3::z); break;
      case Target::TexcoordU: copy_into(mesh.texcoords, &Vec2::x); break;
      case Target::TexcoordV: copy_into(mesh.texcoords, &Vec2::y); break;
      case Target::Column: {
        std::vector<double>& values = fill.columns[route.column].values;
        copy_column_of_type(type, column_base, stride, count, swap,
                            [&](std::size_t i, auto value) { values[i] = static_cast<double>(value); });
        break;
      }
      case Target::Indices: break;
    }
  }
  if (fill.kind == ElementFill::Kind::Vertex) {
    auto all_finite = [](const auto& array) {
      return std::all_of(array.begin(), array.end(), [](const auto& v) {
        if constexpr (requires { v.z; })
          return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
        else
          return std::isfinite(v.x) && std::isfinite(v.y);
      });
    };
    finite = all_finite(mesh.positions) && all_finite(mesh.normals) && all_finite(mesh.texcoords);
  }
  if (!finite) {
    for (Property& column : fill.columns) column.values.clear();
    return false;
  }
  source.skip_to(source.position() + count * stride);
  return true;
}

// Fast path for a binary face element holding only an index list of 4-byte integers, on the
// guess that every face is a triangle. Returns false, having read nothing, when the guess fails
// (a face that is not a triangle, an index out of range, a short file).
bool read_triangles(BinarySource& source, const ElementFill& fill, Mesh& mesh, std::uint32_t vertex_count) {
  const ElementDeclaration& element = *fill.declaration;
  if (element.properties.size() != 1 || fill.routes[0].target != Target::Indices) return false;
  const PropertyDeclaration& list = element.properties[0];
  if (size_of(list.type) != 4) return false;
  const std::size_t count_size = size_of(list.count_type);
  const std::size_t stride = count_size + 12;
  const std::size_t count = element.count;
  if (saturating_multiply(count, stride) > source.bytes().size() - source.position()) return false;
  const char* base = source.bytes().data() + source.position();
  const bool swap = source.swap();
  mesh.indices.resize(3 * count);
  std::uint32_t* indices = mesh.indices.data();
  std::uint32_t largest = 0;
  for (std::size_t f = 0; f < count; ++f) {
    const char* record = base + f * stride;
    if (load_as_double(record, list.count_type, swap) != 3) {
      mesh.indices.clear();
      return false;
    }
    std::memcpy(indices + 3 * f, record + count_size, 12);
    if (swap)
      for (int k = 0; k < 3; ++k) indices[3 * f + k] = byte_swapped(indices[3 * f + k]);
    largest = std::max({largest, indices[3 * f], indices[3 * f + 1], indices[3 * f + 2]});
  }
  // Negative int32 indices read as unsigned are above any vertex count.
  if (count > 0 && largest >= vertex_count) {
    mesh.indices.clear();
    return false;
  }
  source.skip_to(source.position() + count * stride);
  return true;
}

ElementFill make_fill(const ElementDeclaration& element, Mesh& mesh) {
  ElementFill fill;
  fill.declaration = &element;
  if (element.name == "vertex") {
    fill.kind = ElementFill::Kind::Vertex;
    fill.routes = vertex_routes(element);
    mesh.positions.resize(element.count);
    if (has_normals(element.properties)) mesh.normals.resize(element.count);
    if (texcoord_pair(element.properties)) mesh.texcoords.resize(element.count);
  } else if (element.name == "face") {
    fill.kind = ElementFill::Kind::Face;
    fill.routes = face_routes(element);
  } else {
    fill.routes = column_routes(element);
  }
  for (std::size_t p = 0; p < element.properties.size(); ++p) {
    if (fill.routes[p].target != Target::Column) continue;
    Property property = empty_property(element.properties[p]);
    if (property.is_list) {
      property.list_offsets.reserve(element.count + 1);
      property.list_offsets.push_back(0);
    } else {
      property.values.reserve(element.count);
    }
    fill.columns.push_back(std::move(property));
  }
  return fill;
}

// Hands a finished element's columns to the mesh.
void finish_element(ElementFill& fill, Mesh& mesh, std::vector<std::uint32_t>& face_offsets) {
  const ElementDeclaration& element = *fill.declaration;
  switch (fill.kind) {
    case ElementFill::Kind::Vertex: mesh.vertex_properties = std::move(fill.columns); break;
    case ElementFill::Kind::Face: {
      mesh.face_properties = std::move(fill.columns);
      // Offsets are kept only when some face is not a triangle.
      bool triangles = face_offsets.size() == element.count + 1;
      for (std::size_t f = 0; triangles && f + 1 < face_offsets.size(); ++f)
        triangles = face_offsets[f + 1] - face_offsets[f] == 3;
      if (triangles || face_offsets.size() == 1) face_offsets.clear();
      mesh.face_offsets = std::move(face_offsets);
      break;
    }
    case ElementFill::Kind::Extra:
      mesh.extra_elements.push_back({element.name, static_cast<std::size_t>(element.count), std::move(fill.columns)});
      break;
  }
}

template <typename Source>
void read_body(Source& source, const Header& header, Mesh& mesh) {
  std::uint32_t vertex_count = 0;
  for (const ElementDeclaration& element : header.elements)
    if (element.name == "vertex") vertex_count = static_cast<std::uint32_t>(element.count);
  for (const ElementDeclaration& element : header.elements) {
    ElementFill fill = make_fill(element, mesh);
    std::vector<std::uint32_t> face_offsets;
    bool done = false;
    if constexpr (std::is_same_v<Source, BinarySource>) {
      if (fill.kind == ElementFill::Kind::Face)
        done = read_triangles(source, fill, mesh, vertex_count);
      else if (all_scalars(element))
        done = read_fixed_element(source, fill, mesh);
    }
    if (fill.kind == ElementFill::Kind::Face && !done) {
      face_offsets.reserve(element.count + 1);
      face_offsets.push_back(0);
    }
    if (!done) read_element_values(source, fill, mesh, vertex_count, face_offsets);
    finish_element(fill, mesh, face_offsets);
  }
  source.expect_end();
}

// --- the body in parallel (ascii) ---------------------------------------------------------
//
// An ascii body is a token stream in which line breaks mean nothing, but writers put one
// instance on each line. On that guess, line l of the body (from 0) holds instance l of the
// elements in order (elements without properties take no line), so the body can be cut into
// pieces at line ends and the pieces read at once, each knowing its first line from the line
// counts of those before it. Every line must then hold exactly one instance's values and the
// lines after the last instance none: that is the same token stream, so the same mesh. Anything
// else -- a blank line or a comment inside the body, an instance split over lines, any error --
// declines, and read_ply reads the body sequentially, which also names the line of an error.

// What the parallel read throws to decline.
struct Declined {};

// One piece of an ascii body: tokens are taken from the current line only.
class LineSource {
 public:
  explicit LineSource(std::string_view piece) : bytes_(piece) {}

  Place place;

  [[noreturn]] void fail(const std::string&) const { throw Declined{}; }

  // Starts the next line; false at the end of the piece.
  bool begin_line() {
    if (position_ >= bytes_.size()) return false;
    const void* newline = std::memchr(bytes_.data() + position_, '\n', bytes_.size() - position_);
    line_end_ = newline ? std::size_t(static_cast<const char*>(newline) - bytes_.data()) : bytes_.size();
    return true;
  }

  // Ends the current line, on which only whitespace may be left.
  void end_line() {
    skip_space();
    if (position_ < line_end_) fail({});
    position_ = line_end_ + 1;
  }

  void skip_lines(std::size_t count) {
    for (std::size_t k = 0; k < count; ++k) {
      if (!begin_line()) fail({});
      position_ = line_end_ + 1;
    }
  }

  double scalar(ScalarType type, const PropertyDeclaration&) {
    double value = 0;
    if (read_word(token(), type, value) != WordValue::Ok) fail({});
    return value;
  }

  std::uint64_t list_count(const PropertyDeclaration& property) {
    const double count = scalar(property.count_type, property);
    // Each item takes at least two bytes of the line (a digit and a separator).
    if (count < 0 || count > double(line_end_ - position_) / 2 + 1) fail({});
    return static_cast<std::uint64_t>(count);
  }

 private:
  void skip_space() {
    while (position_ < line_end_ && is_space(bytes_[position_])) ++position_;
  }

  std::string_view token() {
    skip_space();
    if (position_ >= line_end_) fail({});
    const std::size_t begin = position_;
    while (position_ < line_end_ && !is_space(bytes_[position_])) ++position_;
    return bytes_.substr(begin, position_ - begin);
  }

  std::string_view bytes_;
  std::size_t position_ = 0;
  std::size_t line_end_ = 0;
};

// The lines of a piece: its line ends, and a last line without one.
std::size_t line_count(std::string_view piece) {
  return std::size_t(std::count(piece.begin(), piece.end(), '\n')) + (!piece.empty() && piece.back() != '\n');
}

// The body cut into pieces at line ends, and the body line each piece starts with
// (first_line[p]; first_line.back() is the body's line count).
struct BodyPieces {
  std::vector<std::string_view> pieces;
  std::vector<std::size_t> first_line;

  // The pieces holding some of the lines [first, end) (none when the range is empty).
  std::pair<std::size_t, std::size_t> covering(std::size_t first, std::size_t end) const {
    if (first >= end) return {0, 0};
    const auto begin = std::upper_bound(first_line.begin(), first_line.end() - 1, first) - first_line.begin() - 1;
    const auto stop = std::lower_bound(first_line.begin(), first_line.end() - 1, end) - first_line.begin();
    return {std::size_t(begin), std::size_t(stop)};
  }
};

BodyPieces cut_body(std::string_view body, std::size_t chunks) {
  BodyPieces cut;
  cut.pieces = io::cut_at_lines(body, chunks);
  std::vector<std::size_t> lines(cut.pieces.size());
  tbb::parallel_for(std::size_t(0), cut.pieces.size(), [&](std::size_t p) { lines[p] = line_count(cut.pieces[p]); });
  cut.first_line.assign(cut.pieces.size() + 1, 0);
  for (std::size_t p = 0; p < cut.pieces.size(); ++p) cut.first_line[p + 1] = cut.first_line[p] + lines[p];
  return cut;
}

// What one piece read of an element: what grows, as in ElementSink, relative to the piece.
struct PiecePart {
  std::vector<std::uint32_t> indices, face_offsets;
  std::vector<Property> columns;
};

// Appends the parts, in order, to the element's arrays; false when the corners or list values
// outgrow 32-bit offsets (the sequential reader reports it).
bool append_parts(std::vector<PiecePart>& parts, ElementFill& fill, Mesh& mesh,
                  std::vector<std::uint32_t>& face_offsets) {
  constexpr std::size_t most = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::size_t> corner_base(parts.size() + 1, mesh.indices.size()), face_base(parts.size() + 1, 0);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    corner_base[k + 1] = corner_base[k] + parts[k].indices.size();
    face_base[k + 1] = face_base[k] + parts[k].face_offsets.size();
  }
  if (corner_base.back() > most) return false;
  if (fill.kind == ElementFill::Kind::Face) {
    mesh.indices.resize(corner_base.back());
    face_offsets.resize(1 + face_base.back());
    tbb::parallel_for(std::size_t(0), parts.size(), [&](std::size_t k) {
      std::copy(parts[k].indices.begin(), parts[k].indices.end(), mesh.indices.begin() + corner_base[k]);
      for (std::size_t j = 0; j < parts[k].face_offsets.size(); ++j)
        face_offsets[1 + face_base[k] + j] = std::uint32_t(corner_base[k] + parts[k].face_offsets[j]);
    });
  }
  for (std::size_t c = 0; c < fill.columns.size(); ++c) {
    Property& column = fill.columns[c];
    for (PiecePart& part : parts) {
      const std::size_t base = column.values.size();
      if (base + part.columns[c].values.size() > most) return false;
      column.values.insert(column.values.end(), part.columns[c].values.begin(), part.columns[c].values.end());
      for (const std::uint32_t offset : part.columns[c].list_offsets)
        column.list_offsets.push_back(std::uint32_t(base + offset));
    }
  }
  return true;
}

// Calls read(k, source, line) for each body line in [first, end), piece by piece in parallel
// (k: the piece's place among those covering the lines), source at the start of the line; the
// line must then be over (LineSource::end_line). read returns false to stop its piece.
template <typename Read>
void for_body_lines(const BodyPieces& cut, std::size_t first, std::size_t end, const Read& read) {
  const std::pair<std::size_t, std::size_t> pieces = cut.covering(first, end);
  const std::size_t p0 = pieces.first;
  tbb::parallel_for(p0, pieces.second, [&](std::size_t p) {
    const std::size_t from = std::max(first, cut.first_line[p]), to = std::min(end, cut.first_line[p + 1]);
    LineSource source(cut.pieces[p]);
    source.skip_lines(from - cut.first_line[p]);
    for (std::size_t line = from; line < to; ++line) {
      if (!source.begin_line()) source.fail({});
      if (!read(p - p0, source, line)) return;
      source.end_line();
    }
  });
}

// A face element of only its index list, read on the guess that every face is a triangle:
// straight into mesh.indices, three per line, without the pieces' own arrays (on the 5.2 M
// sphere those took a fifth of the read, in growing and copying them). False, keeping nothing,
// when a face is not a triangle; throws Declined on an error.
bool read_triangle_lines(const BodyPieces& cut, std::size_t first, const ElementFill& fill, Mesh& mesh,
                         std::uint32_t vertex_count) {
  const PropertyDeclaration& list = fill.declaration->properties[0];
  mesh.indices.resize(3 * fill.declaration->count);
  std::atomic<bool> triangles{true};
  for_body_lines(cut, first, first + fill.declaration->count, [&](std::size_t, LineSource& source, std::size_t line) {
    if (!triangles.load(std::memory_order_relaxed) || source.list_count(list) != 3) {
      triangles = false;
      return false;
    }
    for (std::size_t k = 0; k < 3; ++k) {
      const double index = source.scalar(list.type, list);
      if (!(index >= 0 && index < vertex_count)) source.fail({});
      mesh.indices[3 * (line - first) + k] = static_cast<std::uint32_t>(index);
    }
    return true;
  });
  if (!triangles) mesh.indices.clear();
  return triangles;
}

// Reads instances [0, count) of one element from body lines [first, first + count), piece by
// piece in parallel (throws Declined).
bool read_element_lines(const BodyPieces& cut, std::size_t first, ElementFill& fill, Mesh& mesh,
                        std::uint32_t vertex_count, std::vector<std::uint32_t>& face_offsets) {
  const std::size_t end = first + fill.declaration->count;
  const std::pair<std::size_t, std::size_t> pieces = cut.covering(first, end);
  std::vector<PiecePart> parts(pieces.second - pieces.first);
  for (PiecePart& part : parts)
    for (const Property& column : fill.columns)
      part.columns.push_back({column.name, column.type, column.is_list, column.list_count_type, {}, {}});
  for_body_lines(cut, first, end, [&](std::size_t k, LineSource& source, std::size_t line) {
    PiecePart& part = parts[k];
    ElementSink sink{mesh, part.indices, part.face_offsets, part.columns};
    source.place.element = fill.declaration;
    read_instance(source, fill, line - first, vertex_count, sink);
    return true;
  });
  return append_parts(parts, fill, mesh, face_offsets);
}

// The whole ascii body read in pieces; false (the mesh then unusable) when declined.
bool read_ascii_body_in_pieces(std::string_view bytes, const Header& header, Mesh& mesh, std::size_t chunks) {
  const BodyPieces cut = cut_body(bytes.substr(header.body_offset), chunks);
  const std::size_t lines = cut.first_line.back();
  std::uint32_t vertex_count = 0;
  for (const ElementDeclaration& element : header.elements)
    if (element.name == "vertex") vertex_count = static_cast<std::uint32_t>(element.count);
  try {
    std::size_t line = 0;  // the first line of the next element
    for (const ElementDeclaration& element : header.elements) {
      ElementFill fill = make_fill(element, mesh);
      std::vector<std::uint32_t> face_offsets;
      if (fill.kind == ElementFill::Kind::Face) face_offsets.push_back(0);
      if (!element.properties.empty() && element.count > 0) {
        if (element.count > lines - line) return false;
        // (face_offsets left at {0}: finish_element keeps no offsets for triangles)
        const bool only_triangles = fill.kind == ElementFill::Kind::Face && element.properties.size() == 1 &&
                                    fill.routes[0].target == Target::Indices &&
                                    element.count <= std::numeric_limits<std::uint32_t>::max() / 3 &&
                                    read_triangle_lines(cut, line, fill, mesh, vertex_count);
        if (!only_triangles && !read_element_lines(cut, line, fill, mesh, vertex_count, face_offsets)) return false;
        line += element.count;
      }
      finish_element(fill, mesh, face_offsets);
    }
    // The lines after the last instance: blank (end_line declines any other).
    for_body_lines(cut, line, lines, [](std::size_t, LineSource&, std::size_t) { return true; });
  } catch (const Declined&) {
    return false;
  }
  return true;
}

std::vector<Property> layout_of(const ElementDeclaration& element) {
  std::vector<Property> layout;
  for (const PropertyDeclaration& property : element.properties) layout.push_back(empty_property(property));
  return layout;
}

// The mesh as the header describes it, before the body is read.
Mesh mesh_of_header(const Header& header) {
  Mesh mesh;
  mesh.comments = header.comments;
  mesh.obj_info = header.obj_info;
  mesh.source_encoding = std::string(encoding_name(header.encoding));
  for (const ElementDeclaration& element : header.elements) {
    mesh.ply_element_order.push_back(element.name);
    if (element.name == "vertex") mesh.ply_vertex_layout = layout_of(element);
    if (element.name == "face") mesh.ply_face_layout = layout_of(element);
  }
  return mesh;
}

}  // namespace

Mesh read_ply(std::string_view bytes, const std::string& name) {
  const Header header = HeaderReader(bytes, name).read();
  check_header(header, bytes.size(), name);
  if (header.encoding == Encoding::Ascii) {
    if (const std::size_t chunks = io::parallel_chunks_for(bytes.size() - header.body_offset)) {
      Mesh mesh = mesh_of_header(header);
      if (read_ascii_body_in_pieces(bytes, header, mesh, chunks)) return mesh;
    }
    Mesh mesh = mesh_of_header(header);
    AsciiSource source(bytes, header.body_offset, header.body_line, name);
    read_body(source, header, mesh);
    return mesh;
  }
  Mesh mesh = mesh_of_header(header);
  BinarySource source(bytes, header.body_offset, needs_swap(header.encoding), name);
  read_body(source, header, mesh);
  return mesh;
}

namespace io {

std::optional<Mesh> read_ply_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks) {
  try {
    const Header header = HeaderReader(bytes, name).read();
    check_header(header, bytes.size(), name);
    if (header.encoding != Encoding::Ascii) return std::nullopt;
    Mesh mesh = mesh_of_header(header);
    if (!read_ascii_body_in_pieces(bytes, header, mesh, std::max<std::size_t>(1, chunks))) return std::nullopt;
    return mesh;
  } catch (const Error&) {
    return std::nullopt;  // a header error: the sequential reader reports it
  }
}

}  // namespace io

// ==========================================================================================
// Writing
//
// Columns are written in the order the mesh was read with (ply_vertex_layout, ply_face_layout,
// ply_element_order), each with its recorded type, as far as the mesh still holds them:
//   - x y z keep their type when it was float or double (else float);
//   - nx ny nz are written when the mesh has per-vertex normals, with their recorded type, or
//     as float right after z when the file had none;
//   - texcoords keep their names and type, or go after the normals as "s t" float;
//   - the index list keeps its name and types, widened when a face has more corners than the
//     count type holds or an index does not fit the item type;
//   - vertex and face properties keep their place; new ones follow in the mesh's order;
//   - extra elements keep their place among the elements.
// A mesh with no recorded layout gets x y z [nx ny nz] [s t] properties..., then
// "list uchar int vertex_indices" and the face properties.
// ==========================================================================================
namespace {

enum class Source : std::uint8_t {
  PositionX,
  PositionY,
  PositionZ,
  NormalX,
  NormalY,
  NormalZ,
  TexcoordU,
  TexcoordV,
  Indices,
  Values
};

struct OutputColumn {
  std::string name;
  ScalarType type = ScalarType::Float32;
  bool is_list = false;
  ScalarType count_type = ScalarType::UInt8;
  Source source = Source::Values;
  const Property* property = nullptr;  // Source::Values
};

[[noreturn]] void write_error(const std::string& what) { throw Error("write_ply: " + what); }

ScalarType float_type_or_default(const Property* layout) {
  return layout && (layout->type == ScalarType::Float64) ? ScalarType::Float64 : ScalarType::Float32;
}

const Property* find_layout(const std::vector<Property>& layout, std::string_view name) {
  for (const Property& property : layout)
    if (property.name == name) return &property;
  return nullptr;
}

// Column order for element vertex (see the rule above).
std::vector<OutputColumn> vertex_columns(const Mesh& mesh) {
  const std::vector<Property>& layout = mesh.ply_vertex_layout;
  const bool normals = mesh.has_per_vertex_normals();
  const bool texcoords = !mesh.texcoords.empty();
  const auto layout_texcoords = texcoord_pair(layout);
  const std::pair<std::string_view, std::string_view> texcoord_names_out =
      layout_texcoords ? *layout_texcoords : std::pair<std::string_view, std::string_view>{"s", "t"};

  std::vector<OutputColumn> columns;
  std::vector<bool> property_used(mesh.vertex_properties.size(), false);
  auto take_property = [&](std::string_view name) -> const Property* {
    for (std::size_t i = 0; i < mesh.vertex_properties.size(); ++i)
      if (!property_used[i] && mesh.vertex_properties[i].name == name) {
        property_used[i] = true;
        return &mesh.vertex_properties[i];
      }
    return nullptr;
  };
  auto scalar = [](std::string_view name, ScalarType type, Source source) {
    OutputColumn column;
    column.name = std::string(name);
    column.type = type;
    column.source = source;
    return column;
  };
  auto add_normals = [&] {
    columns.push_back(scalar("nx", float_type_or_default(find_layout(layout, "nx")), Source::NormalX));
    columns.push_back(scalar("ny", float_type_or_default(find_layout(layout, "ny")), Source::NormalY));
    columns.push_back(scalar("nz", float_type_or_default(find_layout(layout, "nz")), Source::NormalZ));
  };
  auto add_texcoords = [&] {
    columns.push_back(scalar(texcoord_names_out.first,
                             float_type_or_default(find_layout(layout, texcoord_names_out.first)), Source::TexcoordU));
    columns.push_back(scalar(texcoord_names_out.second,
                             float_type_or_default(find_layout(layout, texcoord_names_out.second)), Source::TexcoordV));
  };

  const bool layout_has_xyz = find_layout(layout, "x") && find_layout(layout, "y") && find_layout(layout, "z");
  const bool layout_has_normals = has_normals(layout);
  bool normals_done = !normals, texcoords_done = !texcoords;
  if (layout_has_xyz) {
    for (const Property& declared : layout) {
      const std::string_view name = declared.name;
      if (!declared.is_list && (name == "x" || name == "y" || name == "z")) {
        columns.push_back(scalar(name, float_type_or_default(&declared),
                                 name == "x"   ? Source::PositionX
                                 : name == "y" ? Source::PositionY
                                               : Source::PositionZ));
        // Normals new to this mesh go right after z, texcoords after them.
        if (name == "z" && !layout_has_normals && !normals_done) {
          add_normals();
          normals_done = true;
        }
        if (name == "z" && !layout_texcoords && !texcoords_done && normals_done) {
          add_texcoords();
          texcoords_done = true;
        }
      } else if (layout_has_normals && (name == "nx" || name == "ny" || name == "nz")) {
        if (normals)
          columns.push_back(scalar(name, float_type_or_default(&declared),
                                   name == "nx"   ? Source::NormalX
                                   : name == "ny" ? Source::NormalY
                                                  : Source::NormalZ));
        if (name == "nz") {
          normals_done = true;
          if (!layout_texcoords && !texcoords_done) {
            add_texcoords();
            texcoords_done = true;
          }
        }
      } else if (layout_texcoords && (name == layout_texcoords->first || name == layout_texcoords->second)) {
        if (texcoords)
          columns.push_back(scalar(name, float_type_or_default(&declared),
                                   name == layout_texcoords->first ? Source::TexcoordU : Source::TexcoordV));
        texcoords_done = texcoords_done || name == layout_texcoords->second;
      } else if (const Property* property = take_property(name)) {
        OutputColumn column = scalar(name, property->type, Source::Values);
        column.is_list = property->is_list;
        column.count_type = property->list_count_type;
        column.property = property;
        columns.push_back(column);
      }
    }
  } else {
    columns.push_back(scalar("x", ScalarType::Float32, Source::PositionX));
    columns.push_back(scalar("y", ScalarType::Float32, Source::PositionY));
    columns.push_back(scalar("z", ScalarType::Float32, Source::PositionZ));
  }
  if (!normals_done) add_normals();
  if (!texcoords_done) add_texcoords();
  for (std::size_t i = 0; i < mesh.vertex_properties.size(); ++i) {
    if (property_used[i]) continue;
    const Property& property = mesh.vertex_properties[i];
    OutputColumn column = scalar(property.name, property.type, Source::Values);
    column.is_list = property.is_list;
    column.count_type = property.list_count_type;
    column.property = &property;
    columns.push_back(column);
  }
  return columns;
}

// The smallest of `preferred` and the wider unsigned types that holds `largest`.
ScalarType widened(ScalarType preferred, double largest) {
  if (fits(largest, preferred)) return preferred;
  for (const ScalarType wider : {ScalarType::UInt16, ScalarType::Int32, ScalarType::UInt32})
    if (size_of(wider) >= size_of(preferred) && fits(largest, wider)) return wider;
  return ScalarType::UInt32;
}

std::vector<OutputColumn> face_columns(const Mesh& mesh, std::size_t largest_face, std::uint32_t largest_index) {
  const std::vector<Property>& layout = mesh.ply_face_layout;
  std::vector<OutputColumn> columns;
  std::vector<bool> property_used(mesh.face_properties.size(), false);
  auto index_column = [&](const Property* declared) {
    OutputColumn column;
    column.name = declared ? declared->name : "vertex_indices";
    column.is_list = true;
    const ScalarType count_type = declared ? declared->list_count_type : ScalarType::UInt8;
    const ScalarType item_type = declared && is_integer(declared->type) ? declared->type : ScalarType::Int32;
    column.count_type = widened(count_type, double(largest_face));
    column.type = widened(item_type, double(largest_index));
    column.source = Source::Indices;
    return column;
  };
  auto property_column = [&](std::size_t i) {
    const Property& property = mesh.face_properties[i];
    property_used[i] = true;
    OutputColumn column;
    column.name = property.name;
    column.type = property.type;
    column.is_list = property.is_list;
    column.count_type = property.list_count_type;
    column.property = &property;
    return column;
  };
  bool indices_done = false;
  for (const Property& declared : layout) {
    if (!indices_done && declared.is_list && is_index_list_name(declared.name)) {
      columns.push_back(index_column(&declared));
      indices_done = true;
      continue;
    }
    for (std::size_t i = 0; i < mesh.face_properties.size(); ++i)
      if (!property_used[i] && mesh.face_properties[i].name == declared.name) {
        columns.push_back(property_column(i));
        break;
      }
  }
  if (!indices_done) columns.insert(columns.begin(), index_column(nullptr));
  for (std::size_t i = 0; i < mesh.face_properties.size(); ++i)
    if (!property_used[i]) columns.push_back(property_column(i));
  return columns;
}

std::vector<OutputColumn> extra_columns(const ExtraElement& element) {
  std::vector<OutputColumn> columns;
  for (const Property& property : element.properties) {
    OutputColumn column;
    column.name = property.name;
    column.type = property.type;
    column.is_list = property.is_list;
    column.count_type = property.list_count_type;
    column.property = &property;
    columns.push_back(column);
  }
  return columns;
}

// --- validation before anything is written -------------------------------------------------

void require_name(std::string_view what, const std::string& name) {
  if (name.empty() || std::any_of(name.begin(), name.end(), [](char c) { return is_space(c) || c < 32 || c > 126; }))
    write_error(fmt::format("{} name '{}' is not a single printable word", what, name));
}

void require_values(const Property& property, std::size_t count, std::string_view element) {
  require_name("property", property.name);
  if (!property.is_list) {
    if (property.values.size() != count)
      write_error(fmt::format("{} property '{}' has {} values, but element {} has {}", element, property.name,
                              property.values.size(), element, count));
  } else {
    const std::vector<std::uint32_t>& offsets = property.list_offsets;
    if (offsets.size() != count + 1 || offsets.front() != 0 || offsets.back() != property.values.size() ||
        !std::is_sorted(offsets.begin(), offsets.end()))
      write_error(fmt::format("{} list property '{}' does not hold one list per {}", element, property.name, element));
    if (!is_integer(property.list_count_type))
      write_error(fmt::format("{} list property '{}' has a non-integer count type", element, property.name));
    for (std::size_t i = 0; i < count; ++i)
      if (!fits(double(offsets[i + 1] - offsets[i]), property.list_count_type))
        write_error(fmt::format("list {} of {} property '{}' has {} items, more than its count type {} holds", i,
                                element, property.name, offsets[i + 1] - offsets[i],
                                type_name(property.list_count_type)));
  }
  for (std::size_t i = 0; i < property.values.size(); ++i)
    if (!fits(property.values[i], property.type))
      write_error(fmt::format("{} property '{}': value {} does not fit {}", element, property.name, property.values[i],
                              type_name(property.type)));
}

void validate_for_ply(const Mesh& mesh) {
  const std::size_t vertex_count = mesh.positions.size();
  if (vertex_count > std::numeric_limits<std::uint32_t>::max()) write_error("too many vertices");
  for (std::size_t v = 0; v < vertex_count; ++v) {
    const Vec3& p = mesh.positions[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      write_error(fmt::format("position of vertex {} is not finite ({}, {}, {})", v, p.x, p.y, p.z));
  }
  if (!mesh.normal_indices.empty())
    write_error(
        "the mesh has per-corner normals (normal_indices), but PLY stores one normal per vertex: "
        "split vertices first (nk::split_vertices) so that each vertex has one normal");
  if (!mesh.normals.empty() && mesh.normals.size() != vertex_count)
    write_error(fmt::format("the mesh has {} normals for {} vertices", mesh.normals.size(), vertex_count));
  if (!mesh.texcoord_indices.empty())
    write_error(
        "the mesh has per-corner texcoords (texcoord_indices), but PLY stores one texcoord per vertex: "
        "split vertices first (nk::split_vertices) so that each vertex has one texcoord");
  if (!mesh.texcoords.empty() && mesh.texcoords.size() != vertex_count)
    write_error(fmt::format("the mesh has {} texcoords for {} vertices", mesh.texcoords.size(), vertex_count));
  const std::size_t face_count = mesh.face_count();
  if (!mesh.face_offsets.empty()) {
    if (mesh.face_offsets.front() != 0 || mesh.face_offsets.back() != mesh.indices.size())
      write_error("face_offsets must start at 0 and end at the number of indices");
    for (std::size_t f = 0; f < face_count; ++f)
      if (mesh.face_offsets[f + 1] < mesh.face_offsets[f] + 3)
        write_error(fmt::format("face {} has {} corners; a face needs at least 3", f,
                                std::int64_t(mesh.face_offsets[f + 1]) - std::int64_t(mesh.face_offsets[f])));
  } else if (mesh.indices.size() % 3 != 0) {
    write_error("without face_offsets the number of indices must be a multiple of 3");
  }
  for (std::size_t corner = 0; corner < mesh.indices.size(); ++corner)
    if (mesh.indices[corner] >= vertex_count)
      write_error(fmt::format("index of corner {} is {}, but there are {} vertices", corner, mesh.indices[corner],
                              vertex_count));
  for (const Property& property : mesh.vertex_properties) require_values(property, vertex_count, "vertex");
  for (const Property& property : mesh.face_properties) require_values(property, face_count, "face");
  for (const ExtraElement& element : mesh.extra_elements) {
    require_name("element", element.name);
    if (element.name == "vertex" || element.name == "face")
      write_error(fmt::format("an extra element is named '{}'", element.name));
    for (const Property& property : element.properties) require_values(property, element.count, element.name);
  }
}

void require_unique_names(const std::vector<OutputColumn>& columns, std::string_view element) {
  for (std::size_t i = 0; i < columns.size(); ++i)
    for (std::size_t j = i + 1; j < columns.size(); ++j)
      if (columns[i].name == columns[j].name)
        write_error(fmt::format("element {} would have two properties named '{}'", element, columns[i].name));
}

// --- emitting ----------------------------------------------------------------------------

struct OutputElement {
  std::string name;
  std::size_t count = 0;
  std::vector<OutputColumn> columns;
};

Encoding output_encoding(const Mesh& mesh, const WriteOptions& options) {
  switch (options.ply_encoding) {
    case PlyEncoding::Ascii: return Encoding::Ascii;
    case PlyEncoding::BinaryLittleEndian: return Encoding::BinaryLittleEndian;
    case PlyEncoding::BinaryBigEndian: return Encoding::BinaryBigEndian;
    case PlyEncoding::SameAsInput: break;
  }
  if (mesh.source_encoding == "ascii") return Encoding::Ascii;
  if (mesh.source_encoding == "binary_big_endian") return Encoding::BinaryBigEndian;
  return Encoding::BinaryLittleEndian;
}

// Header text lines cannot hold line breaks: a multi-line comment becomes several comments.
void write_text_lines(io::Writer& out, std::string_view keyword, const std::vector<std::string>& lines) {
  for (const std::string& text : lines) {
    std::size_t begin = 0;
    while (true) {
      const std::size_t end = text.find('\n', begin);
      std::string_view line =
          std::string_view(text).substr(begin, end == std::string::npos ? std::string::npos : end - begin);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      out.print("{}{}{}\n", keyword, line.empty() ? "" : " ", line);
      if (end == std::string::npos) break;
      begin = end + 1;
    }
  }
}

void write_header(io::Writer& out, const Mesh& mesh, Encoding encoding, const std::vector<OutputElement>& elements) {
  out.print("ply\nformat {} 1.0\n", encoding_name(encoding));
  write_text_lines(out, "comment", mesh.comments);
  write_text_lines(out, "obj_info", mesh.obj_info);
  for (const OutputElement& element : elements) {
    out.print("element {} {}\n", element.name, element.count);
    for (const OutputColumn& column : element.columns) {
      if (column.is_list)
        out.print("property list {} {} {}\n", type_name(column.count_type), type_name(column.type), column.name);
      else
        out.print("property {} {}\n", type_name(column.type), column.name);
    }
  }
  out.write("end_header\n");
}

double scalar_value(const Mesh& mesh, const OutputColumn& column, std::size_t i) {
  switch (column.source) {
    case Source::PositionX: return mesh.positions[i].x;
    case Source::PositionY: return mesh.positions[i].y;
    case Source::PositionZ: return mesh.positions[i].z;
    case Source::NormalX: return mesh.normals[i].x;
    case Source::NormalY: return mesh.normals[i].y;
    case Source::NormalZ: return mesh.normals[i].z;
    case Source::TexcoordU: return mesh.texcoords[i].x;
    case Source::TexcoordV: return mesh.texcoords[i].y;
    case Source::Values: return column.property->values[i];
    case Source::Indices: break;
  }
  return 0;
}

// The list of element i of a list column, as [begin, end) into indices or property values.
std::pair<std::size_t, std::size_t> list_range(const Mesh& mesh, const OutputColumn& column, std::size_t i) {
  if (column.source == Source::Indices) {
    const MeshView view = mesh.view();
    return {view.face_begin(i), view.face_end(i)};
  }
  return {column.property->list_offsets[i], column.property->list_offsets[i + 1]};
}

double list_item(const Mesh& mesh, const OutputColumn& column, std::size_t k) {
  return column.source == Source::Indices ? double(mesh.indices[k]) : column.property->values[k];
}

void write_ascii_value(io::Writer& out, double value, ScalarType type) {
  if (type == ScalarType::Float32)
    out.number(static_cast<float>(value));
  else if (type == ScalarType::Float64)
    out.print("{}", value);
  else
    out.integer(static_cast<std::int64_t>(value));
}

void write_ascii_element(io::Writer& file, const Mesh& mesh, const OutputElement& element) {
  io::write_items(file, element.count, [&](io::Writer& out, std::size_t i) {
    bool first = true;
    auto separate = [&] {
      if (!first) out.put(' ');
      first = false;
    };
    for (const OutputColumn& column : element.columns) {
      if (!column.is_list) {
        separate();
        write_ascii_value(out, scalar_value(mesh, column, i), column.type);
        continue;
      }
      const auto [begin, end] = list_range(mesh, column, i);
      separate();
      out.integer(std::int64_t(end - begin));
      for (std::size_t k = begin; k < end; ++k) {
        out.put(' ');
        write_ascii_value(out, list_item(mesh, column, k), column.type);
      }
    }
    out.put('\n');
  });
}

// Bytes a binary element body collects before handing them to the Writer.
constexpr std::size_t flush_size = 1 << 16;

// Where a column of the mesh's own float arrays starts and how many floats apart its rows are;
// base is null for any other column.
struct FloatSource {
  const float* base = nullptr;
  std::size_t stride = 0;
};

FloatSource float_source(const Mesh& mesh, const OutputColumn& column) {
  if (column.is_list || column.type != ScalarType::Float32) return {};
  switch (column.source) {
    case Source::PositionX: return {&mesh.positions[0].x, 3};
    case Source::PositionY: return {&mesh.positions[0].y, 3};
    case Source::PositionZ: return {&mesh.positions[0].z, 3};
    case Source::NormalX: return {&mesh.normals[0].x, 3};
    case Source::NormalY: return {&mesh.normals[0].y, 3};
    case Source::NormalZ: return {&mesh.normals[0].z, 3};
    case Source::TexcoordU: return {&mesh.texcoords[0].x, 2};
    case Source::TexcoordV: return {&mesh.texcoords[0].y, 2};
    case Source::Values:
    case Source::Indices: break;
  }
  return {};
}

// write_binary_element for the two elements nearly every file has, in the machine's byte order:
// vertex rows of float columns from the mesh's own arrays (x y z nx ny nz s t), copied float
// by float, and faces whose only column is the index list with a one-byte count and 4-byte
// items, copied face by face. The bytes are the general path's: a float goes through double
// and back unchanged (a NaN keeps its payload here), and face_columns makes the items int only
// while every index is below 2^31, so an index's bytes are the same as uint or as int. Value by
// value through double, the general path took 0.25 s for the 5.2 M sphere's 131 MB, ~60% of
// `normalkit normals` on it. False, having written nothing, for any other element.
bool write_binary_direct(io::Writer& out, const Mesh& mesh, const OutputElement& element, bool swap) {
  if (swap || element.count == 0 || element.columns.empty()) return false;
  std::vector<char> buffer;
  const OutputColumn& first = element.columns.front();
  if (element.columns.size() == 1 && first.is_list && first.source == Source::Indices &&
      first.count_type == ScalarType::UInt8 && (first.type == ScalarType::Int32 || first.type == ScalarType::UInt32)) {
    const MeshView view = mesh.view();
    buffer.reserve(flush_size + 1 + std::size_t(4) * 255);
    for (std::size_t f = 0; f < element.count; ++f) {
      const std::size_t begin = view.face_begin(f), size = view.face_size(f);
      buffer.push_back(char(std::uint8_t(size)));
      const auto* items = reinterpret_cast<const char*>(mesh.indices.data() + begin);
      buffer.insert(buffer.end(), items, items + 4 * size);
      if (buffer.size() >= flush_size) {
        out.write_bytes(buffer.data(), buffer.size());
        buffer.clear();
      }
    }
    out.write_bytes(buffer.data(), buffer.size());
    return true;
  }
  std::vector<FloatSource> sources;
  for (const OutputColumn& column : element.columns) {
    const FloatSource source = float_source(mesh, column);
    if (!source.base) return false;
    sources.push_back(source);
  }
  const std::size_t row_bytes = 4 * sources.size(), rows = flush_size / row_bytes + 1;
  buffer.resize(rows * row_bytes);
  for (std::size_t i0 = 0; i0 < element.count; i0 += rows) {
    const std::size_t end = std::min(element.count, i0 + rows);
    char* to = buffer.data();
    for (std::size_t i = i0; i < end; ++i)
      for (const FloatSource& source : sources) {
        std::memcpy(to, source.base + source.stride * i, 4);
        to += 4;
      }
    out.write_bytes(buffer.data(), std::size_t(to - buffer.data()));
  }
  return true;
}

void write_binary_element(io::Writer& out, const Mesh& mesh, const OutputElement& element, bool swap) {
  if (write_binary_direct(out, mesh, element, swap)) return;
  std::string buffer;
  char bytes[8];
  auto put = [&](double value, ScalarType type) {
    store_from_double(bytes, value, type, swap);
    buffer.append(bytes, size_of(type));
  };
  for (std::size_t i = 0; i < element.count; ++i) {
    for (const OutputColumn& column : element.columns) {
      if (!column.is_list) {
        put(scalar_value(mesh, column, i), column.type);
        continue;
      }
      const auto [begin, end] = list_range(mesh, column, i);
      put(double(end - begin), column.count_type);
      for (std::size_t k = begin; k < end; ++k) put(list_item(mesh, column, k), column.type);
    }
    if (buffer.size() >= flush_size) {
      out.write(buffer);
      buffer.clear();
    }
  }
  out.write(buffer);
}

}  // namespace

namespace io {

void write_ply(Writer& out, const Mesh& mesh, const WriteOptions& options) {
  validate_for_ply(mesh);
  const MeshView view = mesh.view();
  std::size_t largest_face = 0;
  std::uint32_t largest_index = 0;
  for (std::size_t f = 0; f < view.face_count(); ++f) largest_face = std::max(largest_face, view.face_size(f));
  for (const std::uint32_t index : mesh.indices) largest_index = std::max(largest_index, index);

  const std::vector<OutputColumn> vertex = vertex_columns(mesh);
  const std::vector<OutputColumn> face = face_columns(mesh, largest_face, largest_index);
  require_unique_names(vertex, "vertex");
  require_unique_names(face, "face");

  // Elements in the recorded order; vertex first and face second when not recorded.
  std::vector<OutputElement> elements;
  bool vertex_done = false, face_done = false;
  std::vector<bool> extra_done(mesh.extra_elements.size(), false);
  const bool write_faces =
      view.face_count() > 0 || std::count(mesh.ply_element_order.begin(), mesh.ply_element_order.end(), "face") > 0;
  for (const std::string& name : mesh.ply_element_order) {
    if (name == "vertex" && !vertex_done) {
      elements.push_back({"vertex", mesh.positions.size(), vertex});
      vertex_done = true;
    } else if (name == "face" && !face_done) {
      elements.push_back({"face", view.face_count(), face});
      face_done = true;
    } else {
      for (std::size_t e = 0; e < mesh.extra_elements.size(); ++e)
        if (!extra_done[e] && mesh.extra_elements[e].name == name) {
          elements.push_back({name, mesh.extra_elements[e].count, extra_columns(mesh.extra_elements[e])});
          extra_done[e] = true;
          break;
        }
    }
  }
  if (!vertex_done) elements.insert(elements.begin(), OutputElement{"vertex", mesh.positions.size(), vertex});
  if (!face_done && write_faces) {
    const auto after_vertex =
        std::find_if(elements.begin(), elements.end(), [](const OutputElement& e) { return e.name == "vertex"; });
    elements.insert(after_vertex + 1, OutputElement{"face", view.face_count(), face});
  }
  for (std::size_t e = 0; e < mesh.extra_elements.size(); ++e)
    if (!extra_done[e])
      elements.push_back(OutputElement{mesh.extra_elements[e].name, mesh.extra_elements[e].count,
                                       extra_columns(mesh.extra_elements[e])});

  const Encoding encoding = output_encoding(mesh, options);
  write_header(out, mesh, encoding, elements);
  for (const OutputElement& element : elements) {
    if (encoding == Encoding::Ascii)
      write_ascii_element(out, mesh, element);
    else
      write_binary_element(out, mesh, element, needs_swap(encoding));
  }
}

}  // namespace io
}  // namespace nk

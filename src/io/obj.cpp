// OBJ (Wavefront object file): reader and writer.
//
// The format is the Wavefront "Object Files (.obj)" appendix B1 of the Advanced Visualizer
// manual, version 3.0 (mirrored at paulbourke.net/dataformats/obj). A file is a list of
// statements, one per line; a backslash at the end of a line continues the statement on the
// next one. Vertex data (v, vt, vn) are numbered from 1 in order of appearance, each kind on
// its own; a negative reference counts back from the latest one defined (-1 = the last).
//
// We parse OBJ ourselves instead of through tinyobjloader because the reader must name the
// line of every error (an out-of-range face index included), keep comments, mtllib names,
// groups, objects, materials and smoothing groups for a lossless round trip, and read
// multi-million-triangle files fast. docs/io-obj-off.md has the measurements; the tests use
// tinyobjloader as an independent oracle on real files.
//
// What goes where in nk::Mesh:
//   v x y z [w]  |  v x y z r g b   positions; colours -> vertex_properties red green blue
//   vt u [v [w]]                    texcoords (u, v)
//   vn x y z                        normals
//   f v | v/t | v//n | v/t/n ...    indices, texcoord_indices, normal_indices, face_offsets
//   g NAME, o NAME                  face_groups, group_names, group_is_object
//   usemtl NAME, mtllib FILES       face_materials, material_names, material_libraries
//   s N | s off | s on              face_smoothing_groups (0 = off; on = group 1)
//   # before the first statement    comments
//   l, p, vp, curves, anything else obj_extra_statements, verbatim
#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <unordered_map>
#include <vector>

#include <fast_float/fast_float.h>
#include <tbb/parallel_for.h>

#include "io_common.hpp"

namespace nk {
namespace {

// Marks a corner whose face gave no texture coordinate or normal (replaced before returning).
constexpr std::uint32_t missing = std::numeric_limits<std::uint32_t>::max();
// Vertex data counts must stay below `missing` so every index fits in uint32.
constexpr std::size_t max_elements = missing - 1;

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

// Text from a file quoted for an error message: at most 40 bytes, unprintable bytes as '?'.
std::string quoted(std::string_view text) {
  std::string out = "'";
  for (char c : text.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  if (text.size() > 40) out += "...";
  return out + "'";
}

// ---------------------------------------------------------------------------------------------
// Statements: physical lines joined at trailing backslashes, CR of CRLF removed.

struct Statement {
  std::string_view text;
  std::size_t line = 0;  // number of its first physical line
};

class StatementReader {
 public:
  explicit StatementReader(std::string_view bytes) : bytes_(bytes) {
    if (bytes_.substr(0, 3) == "\xEF\xBB\xBF") bytes_.remove_prefix(3);  // UTF-8 byte order mark
  }

  bool next(Statement& statement) {
    std::string_view line;
    if (!read_line(line)) return false;
    statement.line = line_number_;
    if (!continues(line)) {
      statement.text = line;
      return true;
    }
    joined_.clear();
    for (;;) {
      const bool more = strip_continuation(line);
      joined_.append(line);
      if (!more || !read_line(line)) break;
      joined_.push_back(' ');
    }
    statement.text = joined_;
    return true;
  }

  std::size_t line_number() const { return line_number_; }

 private:
  bool read_line(std::string_view& line) {
    if (position_ >= bytes_.size()) return false;
    const char* start = bytes_.data() + position_;
    const std::size_t left = bytes_.size() - position_;
    const void* newline = std::memchr(start, '\n', left);
    const std::size_t length = newline ? std::size_t(static_cast<const char*>(newline) - start) : left;
    position_ += length + (newline ? 1 : 0);
    line = std::string_view(start, length);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++line_number_;
    return true;
  }

  static bool continues(std::string_view line) {
    while (!line.empty() && is_blank(line.back())) line.remove_suffix(1);
    return !line.empty() && line.back() == '\\';
  }
  static bool strip_continuation(std::string_view& line) {
    if (!continues(line)) return false;
    while (is_blank(line.back())) line.remove_suffix(1);
    line.remove_suffix(1);
    return true;
  }

  std::string_view bytes_;
  std::size_t position_ = 0;
  std::size_t line_number_ = 0;
  std::string joined_;
};

// ---------------------------------------------------------------------------------------------
// Numbers. fast_float gives the correctly rounded float (std::from_chars does too, but reports
// underflow as an error); a leading '+' is accepted as C's strtof does.

// Scans one blank-separated token; empty at the end of the statement or at a '#' comment.
std::string_view next_token(std::string_view& rest) {
  std::size_t begin = 0;
  while (begin < rest.size() && is_blank(rest[begin])) ++begin;
  if (begin == rest.size() || rest[begin] == '#') {
    rest = {};
    return {};
  }
  std::size_t end = begin;
  while (end < rest.size() && !is_blank(rest[end])) ++end;
  const std::string_view token = rest.substr(begin, end - begin);
  rest.remove_prefix(end);
  return token;
}

// Reads the float that is the whole of `token`; false if it is not a number.
bool parse_float(std::string_view token, float& value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+' && end - begin > 1 && begin[1] != '-' && begin[1] != '+') ++begin;
  const auto result = fast_float::from_chars(begin, end, value);
  return result.ec == std::errc() && result.ptr == end;
}

// A vertex data reference as written, and its value. Values saturate far above any valid index,
// so an absurd one is reported as out of range instead of wrapping.
struct Reference {
  std::int64_t value = 0;
  std::string_view text;
};

bool parse_integer(const char*& at, const char* end, Reference& reference) {
  constexpr std::int64_t saturation = std::int64_t(1) << 40;
  const char* p = at;
  bool negative = false;
  if (p != end && (*p == '-' || *p == '+')) negative = *p++ == '-';
  const char* digits = p;
  std::int64_t magnitude = 0;
  for (; p != end && is_digit(*p); ++p) {
    if (magnitude < saturation) magnitude = magnitude * 10 + (*p - '0');
  }
  if (p == digits) return false;
  reference.text = std::string_view(at, std::size_t(p - at));
  reference.value = negative ? -magnitude : magnitude;
  at = p;
  return true;
}

// ---------------------------------------------------------------------------------------------
// The reader.

// What a face corner named: `v`, `v/t`, `v//n` or `v/t/n`.
enum CornerForm : unsigned { position_only = 0, with_texcoord = 1, with_normal = 2 };

struct Corner {
  std::uint32_t position = 0, texcoord = missing, normal = missing;
};

// The three kinds of numbered vertex data, for resolving references and naming them in errors.
struct VertexDataKind {
  const char* what;    // "vertex"
  const char* plural;  // "vertices"
};
constexpr VertexDataKind position_kind{"vertex", "vertices"};
constexpr VertexDataKind texcoord_kind{"texture coordinate", "texture coordinates"};
constexpr VertexDataKind normal_kind{"normal", "normals"};

// What both readers share: parsing numbers, corners and references, and failing at a line.
class ObjSyntax {
 protected:
  explicit ObjSyntax(const std::string& name) : name_(name) {}

  [[noreturn]] void fail(const std::string& what) const { io::fail_at_line(name_, line_, what); }

  // Reads up to `capacity` numbers; returns how many the statement had (possibly more). The
  // hot loop of the reader: numbers are parsed in place, without building a token list.
  template <std::size_t capacity>
  std::size_t read_numbers(std::string_view rest, float (&values)[capacity]) const {
    const char* at = rest.data();
    const char* const end = at + rest.size();
    std::size_t count = 0;
    for (;; ++count) {
      while (at != end && is_blank(*at)) ++at;
      if (at == end || *at == '#') return count;
      const char* const token = at;
      while (at != end && !is_blank(*at)) ++at;
      if (count >= capacity) continue;  // counted for the message, not parsed
      const std::string_view text(token, std::size_t(at - token));
      if (!parse_float(text, values[count])) fail(fmt::format("{} is not a number", quoted(text)));
      if (!std::isfinite(values[count])) fail(fmt::format("{} is not a finite number", quoted(text)));
    }
  }

  // A reference as written (1-based, or negative = relative) to a 0-based index, checked
  // against the `defined` elements before this line. Forward references are not allowed: every
  // exporter writes vertex data before the faces using it, and it keeps each error on its line.
  // `element` and `number` name the face (or l / p element) in the message, numbered from 0;
  // the message quotes the reference as the file wrote it.
  std::uint32_t resolve(const Reference& reference, std::size_t defined, const VertexDataKind& kind,
                        const char* element, std::size_t number, std::size_t corner) const {
    const std::int64_t count = std::int64_t(defined);
    const std::int64_t written = reference.value;
    if (written > 0 && written <= count) [[likely]]
      return std::uint32_t(written - 1);
    if (written < 0 && -written <= count) return std::uint32_t(count + written);
    fail_reference(reference, defined, kind, element, number, corner);
  }

  [[noreturn]] [[gnu::cold]] [[gnu::noinline]] void fail_reference(const Reference& reference, std::size_t defined,
                                                                   const VertexDataKind& kind, const char* element,
                                                                   std::size_t number, std::size_t corner) const {
    if (reference.value == 0)
      fail(fmt::format("{} {}, corner {}: {} index 0 is invalid: OBJ indices start at 1 (negative ones count back)",
                       element, number, corner, kind.what));
    fail(fmt::format("{} {}, corner {}: {} index {} is out of range: {} {} defined before this line", element, number,
                     corner, kind.what, reference.text, defined,
                     defined == 1 ? std::string(kind.what) + " is" : std::string(kind.plural) + " are"));
  }

  // Parses "v", "v/t", "v//n" or "v/t/n" at the start of `token`.
  unsigned parse_corner(std::string_view token, Reference (&written)[3]) const {
    const char* at = token.data();
    const char* end = at + token.size();
    unsigned form = position_only;
    bool ok = parse_integer(at, end, written[0]);
    if (ok && at != end && *at == '/') {
      ++at;
      if (at != end && *at == '/') {
        ++at;
        form = with_normal;
        ok = parse_integer(at, end, written[2]);
      } else {
        form = with_texcoord;
        ok = parse_integer(at, end, written[1]);
        if (ok && at != end && *at == '/') {
          ++at;
          form |= with_normal;
          ok = parse_integer(at, end, written[2]);
        }
      }
    }
    if (!ok || at != end) fail(fmt::format("{} is not a face corner (expected v, v/t, v//n or v/t/n)", quoted(token)));
    return form;
  }

  const std::string& name_;
  std::size_t line_ = 0;
};

class ObjReader : ObjSyntax {
 public:
  ObjReader(std::string_view bytes, const std::string& name) : ObjSyntax(name), bytes_(bytes), statements_(bytes) {}

  Mesh read() {
    reserve_for_file();
    Statement statement;
    while (statements_.next(statement)) {
      line_ = statement.line;
      read_statement(statement.text);
    }
    finish();
    return std::move(mesh_);
  }

  // The end of a parallel read (read_obj_in_chunks): `arrays` holds the vertex data, faces
  // and corner streams the chunks parsed; `statements` are the others (g, o, usemtl, s,
  // mtllib, leading comments) in file order, each with the number of faces before it. They
  // are replayed here, in order, by the same code as in read().
  Mesh assemble(Mesh arrays, const std::vector<std::pair<std::size_t, std::string_view>>& statements) {
    const std::size_t faces = arrays.face_count();
    mesh_ = std::move(arrays);
    for (const auto& [faces_before, text] : statements) {
      while (face_count_ < faces_before) add_face_attributes();
      read_statement(text);
    }
    while (face_count_ < faces) add_face_attributes();
    finish();
    return std::move(mesh_);
  }

 private:
  void read_statement(std::string_view text) {
    std::string_view rest = text;
    std::size_t begin = 0;
    while (begin < rest.size() && is_blank(rest[begin])) ++begin;
    rest.remove_prefix(begin);
    if (rest.empty()) return;
    if (rest.front() == '#') {
      if (!seen_statement_) keep_comment(rest.substr(1));
      return;
    }
    seen_statement_ = true;
    std::size_t end = 0;
    while (end < rest.size() && !is_blank(rest[end])) ++end;
    const std::string_view keyword = rest.substr(0, end);
    rest.remove_prefix(end);

    if (keyword == "v") return read_position(rest);  // the most common statement first
    if (keyword == "vt") return read_texcoord(rest);
    if (keyword == "vn") return read_normal(rest);
    if (keyword == "f" || keyword == "fo") return read_face(rest);  // fo: the spec's older spelling
    if (keyword == "g") return use_group(trim(rest), 0);
    if (keyword == "o") return use_group(trim(rest), 1);
    if (keyword == "usemtl") return use_material(trim(rest));
    if (keyword == "mtllib") return add_material_library(trim(rest));
    if (keyword == "s") return read_smoothing_group(rest);
    if (keyword == "l" || keyword == "p") return keep_point_or_line(keyword, rest);
    keep_other_statement(keyword, trim(text));
  }

  // One '#' comment before the first statement. One space after '#' is the usual separator,
  // not part of the text; write_obj puts it back.
  void keep_comment(std::string_view text) {
    if (!text.empty() && text.front() == ' ') text.remove_prefix(1);
    mesh_.comments.emplace_back(text);
  }

  // Reserves the arrays from a quick count of the lines starting "v ", "vt", "vn" and "f ", so
  // they do not grow by copying: growth copies every element about once more and briefly holds
  // the old and new block, up to twice the final size. The pass costs a few percent.
  void reserve_for_file() {
    std::size_t positions = 0, texcoords = 0, normals = 0, faces = 0;
    for (std::size_t at = 0; at + 1 < bytes_.size();) {
      if (bytes_[at] == 'v') {
        const char next = bytes_[at + 1];
        positions += is_blank(next);
        texcoords += next == 't';
        normals += next == 'n';
      } else if (bytes_[at] == 'f') {
        faces += is_blank(bytes_[at + 1]);
      }
      const void* newline = std::memchr(bytes_.data() + at, '\n', bytes_.size() - at);
      if (!newline) break;
      at = std::size_t(static_cast<const char*>(newline) - bytes_.data()) + 1;
    }
    // A valid statement takes at least "v 0 0 0\n", "vt 0\n", "vn 0 0 0\n", "f 1 2 3\n": lines
    // that merely start so cannot make the reservation outgrow what valid data would need.
    const std::size_t size = bytes_.size();
    mesh_.positions.reserve(std::min(positions, size / 8));
    mesh_.texcoords.reserve(std::min(texcoords, size / 5));
    mesh_.normals.reserve(std::min(normals, size / 9));
    mesh_.indices.reserve(3 * std::min(faces, size / 8));
  }

  void check_capacity(std::size_t count, const VertexDataKind& kind) const {
    if (count >= max_elements) fail(fmt::format("too many {} (normalkit indexes with 32 bits)", kind.plural));
  }

  void read_position(std::string_view rest) {
    float values[7];
    const std::size_t count = read_numbers(rest, values);
    // x y z w: w weighs rational free-form geometry and means nothing for polygons, so it is
    // checked and dropped. x y z r g b: the vertex colour extension most tools write.
    if (count != 3 && count != 4 && count != 6)
      fail(fmt::format("v needs x y z, optionally followed by w or by a colour r g b; found {} numbers", count));
    check_capacity(mesh_.positions.size(), position_kind);
    if (count == 6) {
      start_colours();
      red_.push_back(values[3]);
      green_.push_back(values[4]);
      blue_.push_back(values[5]);
    } else if (has_colours_) {
      red_.push_back(1.0);  // white: the colour of a vertex that names none
      green_.push_back(1.0);
      blue_.push_back(1.0);
    }
    mesh_.positions.push_back({values[0], values[1], values[2]});
  }

  void start_colours() {
    if (has_colours_) return;
    has_colours_ = true;
    red_.assign(mesh_.positions.size(), 1.0);
    green_.assign(mesh_.positions.size(), 1.0);
    blue_.assign(mesh_.positions.size(), 1.0);
  }

  void read_texcoord(std::string_view rest) {
    float values[3] = {0, 0, 0};
    const std::size_t count = read_numbers(rest, values);
    if (count < 1 || count > 3) fail(fmt::format("vt needs u [v [w]] (1 to 3 numbers); found {}", count));
    check_capacity(mesh_.texcoords.size(), texcoord_kind);
    mesh_.texcoords.push_back({values[0], values[1]});  // w is for 3D textures; normalkit keeps u v
  }

  void read_normal(std::string_view rest) {
    float values[3];
    const std::size_t count = read_numbers(rest, values);
    if (count != 3) fail(fmt::format("vn needs x y z; found {} numbers", count));
    check_capacity(mesh_.normals.size(), normal_kind);
    mesh_.normals.push_back({values[0], values[1], values[2]});
  }

  void read_face(std::string_view rest) {
    corners_.clear();
    unsigned face_form = position_only;
    std::string_view first_token;
    for (std::string_view token = next_token(rest); !token.empty(); token = next_token(rest)) {
      Reference written[3];
      const unsigned form = parse_corner(token, written);
      if (corners_.empty()) {
        face_form = form;
        first_token = token;
      } else if (form != face_form) {
        fail(fmt::format("face {} mixes corner forms: corner 0 is {} but corner {} is {}", face_count_,
                         quoted(first_token), corners_.size(), quoted(token)));
      }
      const std::size_t corner = corners_.size();
      Corner resolved;
      resolved.position = resolve(written[0], mesh_.positions.size(), position_kind, "face", face_count_, corner);
      if (form & with_texcoord)
        resolved.texcoord = resolve(written[1], mesh_.texcoords.size(), texcoord_kind, "face", face_count_, corner);
      if (form & with_normal)
        resolved.normal = resolve(written[2], mesh_.normals.size(), normal_kind, "face", face_count_, corner);
      corners_.push_back(resolved);
    }
    if (corners_.size() < 3)
      fail(fmt::format("face {} has {} corners; a face needs at least 3", face_count_, corners_.size()));
    if (mesh_.indices.size() + corners_.size() >= max_elements)
      fail("too many face corners (normalkit indexes with 32 bits)");
    add_face(face_form);
  }

  void add_face(unsigned form) {
    const std::size_t first_corner = mesh_.indices.size();
    for (const Corner& corner : corners_) mesh_.indices.push_back(corner.position);
    add_corner_stream(mesh_.texcoord_indices, missing_texcoords_, (form & with_texcoord) != 0, first_corner,
                      &Corner::texcoord);
    add_corner_stream(mesh_.normal_indices, missing_normals_, (form & with_normal) != 0, first_corner, &Corner::normal);

    // face_offsets stays empty while every face is a triangle.
    if (corners_.size() != 3 && mesh_.face_offsets.empty()) {
      for (std::size_t face = 0; face <= face_count_; ++face) mesh_.face_offsets.push_back(std::uint32_t(3 * face));
    }
    if (!mesh_.face_offsets.empty()) mesh_.face_offsets.push_back(std::uint32_t(mesh_.indices.size()));

    add_face_attributes();
  }

  // The group, material and smoothing group of the next face: the ones in force.
  void add_face_attributes() {
    add_face_value(mesh_.face_groups, current_group());
    add_face_value(mesh_.face_materials, current_material());
    if (has_smoothing_groups_) mesh_.face_smoothing_groups.push_back(smoothing_group_);
    ++face_count_;
  }

  // A per-corner index stream starts when the first face that has it appears; earlier corners
  // and later faces without it are marked missing until finish().
  void add_corner_stream(std::vector<std::uint32_t>& stream, std::size_t& missing_count, bool face_has_it,
                         std::size_t first_corner, std::uint32_t Corner::*member) {
    if (face_has_it) {
      if (stream.empty() && first_corner > 0) {
        stream.assign(first_corner, missing);
        missing_count += first_corner;
      }
      for (const Corner& corner : corners_) stream.push_back(corner.*member);
    } else if (!stream.empty()) {
      stream.insert(stream.end(), corners_.size(), missing);
      missing_count += corners_.size();
    }
  }

  // Per-face group and material ids start when the first face has one (-1 = none before).
  void add_face_value(std::vector<std::int32_t>& values, std::int32_t value) {
    const bool started = !values.empty() || value >= 0;
    if (values.empty() && value >= 0) values.assign(face_count_, -1);
    if (started) values.push_back(value);
  }

  // Names are registered when a face first uses them, so group_names and material_names hold
  // only names that faces refer to, as the writer will write them back.
  void use_group(std::string_view group_name, std::uint8_t is_object) {
    group_name_.assign(group_name);
    group_is_object_ = is_object;
    group_ = group_name.empty() ? -1 : unresolved;
  }
  std::int32_t current_group() {
    if (group_ != unresolved) return group_;
    std::string key = char('0' + group_is_object_) + group_name_;
    const auto [found, added] = group_ids_.try_emplace(std::move(key), std::int32_t(mesh_.group_names.size()));
    if (added) {
      mesh_.group_names.push_back(group_name_);
      mesh_.group_is_object.push_back(group_is_object_);
    }
    return group_ = found->second;
  }

  void use_material(std::string_view material_name) {
    material_name_.assign(material_name);
    material_ = material_name.empty() ? -1 : unresolved;
  }
  std::int32_t current_material() {
    if (material_ != unresolved) return material_;
    const auto [found, added] = material_ids_.try_emplace(material_name_, std::int32_t(mesh_.material_names.size()));
    if (added) mesh_.material_names.push_back(material_name_);
    return material_ = found->second;
  }

  // One entry per mtllib statement, as written: the spec allows several file names separated
  // by spaces, and real files also use names containing spaces; keeping the text serves both.
  void add_material_library(std::string_view files) {
    if (files.empty()) fail("mtllib needs a file name");
    mesh_.material_libraries.emplace_back(files);
  }

  // `off` and `on` in any case: exporters write `s on` (and `s Off`), and Blender's importer
  // takes anything but off and 0 as smooth. `on` is group 1, so it writes back as `s 1`.
  void read_smoothing_group(std::string_view rest) {
    const std::string_view token = next_token(rest);
    const auto is = [&](std::string_view word) {
      return std::equal(token.begin(), token.end(), word.begin(), word.end(),
                        [](char a, char b) { return (a >= 'A' && a <= 'Z' ? char(a - 'A' + 'a') : a) == b; });
    };
    std::uint32_t group = 0;
    if (is("on")) {
      group = 1;
    } else if (!is("off")) {
      const char* end = token.data() + token.size();
      const auto result = std::from_chars(token.data(), end, group);
      if (token.empty() || result.ec != std::errc() || result.ptr != end)
        fail(fmt::format("s needs a smoothing group number, 'off' or 'on'; found {}", quoted(token)));
    }
    if (!next_token(rest).empty()) fail("s takes one smoothing group");
    if (!has_smoothing_groups_) {
      has_smoothing_groups_ = true;
      mesh_.face_smoothing_groups.assign(face_count_, 0);
    }
    smoothing_group_ = group;
  }

  // l (polyline: v or v/t) and p (points: v) are kept for write-back with their references
  // checked and made absolute, so they stay right when written after all vertex data.
  void keep_point_or_line(std::string_view keyword, std::string_view rest) {
    std::string kept(keyword);
    const bool line = keyword == "l";
    const char* element = line ? "line element" : "point element";
    const std::size_t number = line ? line_elements_++ : point_elements_++;
    std::size_t corner = 0;
    for (std::string_view token = next_token(rest); !token.empty(); token = next_token(rest), ++corner) {
      const char* at = token.data();
      const char* end = at + token.size();
      Reference position, texcoord;
      bool ok = parse_integer(at, end, position);
      const bool has_texcoord = ok && line && at != end && *at == '/';
      if (has_texcoord) ok = parse_integer(++at, end, texcoord);
      if (!ok || at != end) fail(fmt::format("{} is not a vertex reference of {}", quoted(token), keyword));
      kept += fmt::format(" {}", resolve(position, mesh_.positions.size(), position_kind, element, number, corner) + 1);
      if (has_texcoord)
        kept +=
            fmt::format("/{}", resolve(texcoord, mesh_.texcoords.size(), texcoord_kind, element, number, corner) + 1);
    }
    if (corner == 0) fail(fmt::format("{} needs at least one vertex", keyword));
    mesh_.obj_extra_statements.push_back(std::move(kept));
  }

  // Statements normalkit has no model for (vp, curves and surfaces, render attributes, tool
  // extensions) are kept verbatim. A keyword must look like one, so binary junk is an error.
  void keep_other_statement(std::string_view keyword, std::string_view text) {
    const bool word = std::all_of(keyword.begin(), keyword.end(), [](char c) {
      return is_digit(c) || c == '_' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
    });
    if (!word) fail(fmt::format("{} is not an OBJ statement", quoted(keyword)));
    mesh_.obj_extra_statements.emplace_back(text);
  }

  void finish() {
    if (mesh_.positions.empty()) {
      if (std::all_of(bytes_.begin(), bytes_.end(), [](char c) { return is_blank(c) || c == '\n'; })) {
        line_ = 1;
        fail("the file is empty");
      }
      line_ = statements_.line_number();
      fail("the file holds no vertices (no 'v' statement)");
    }
    fill_missing(mesh_.texcoord_indices, missing_texcoords_, mesh_.texcoords, Vec2{0, 0});
    fill_missing(mesh_.normal_indices, missing_normals_, mesh_.normals, Vec3{0, 0, 0});
    collapse_to_per_vertex(mesh_.texcoord_indices, mesh_.texcoords.size());
    collapse_to_per_vertex(mesh_.normal_indices, mesh_.normals.size());
    if (std::none_of(mesh_.group_is_object.begin(), mesh_.group_is_object.end(), [](std::uint8_t o) { return o; }))
      mesh_.group_is_object.clear();
    if (has_colours_) {
      mesh_.vertex_properties.push_back({"red", ScalarType::Float32, false, ScalarType::UInt8, std::move(red_), {}});
      mesh_.vertex_properties.push_back(
          {"green", ScalarType::Float32, false, ScalarType::UInt8, std::move(green_), {}});
      mesh_.vertex_properties.push_back({"blue", ScalarType::Float32, false, ScalarType::UInt8, std::move(blue_), {}});
    }
  }

  // Faces without vt (vn) in a mesh whose other faces have them point at one appended filler:
  // texcoord (0, 0), normal (0, 0, 0), a zero normal meaning "none given". nk::Mesh has no
  // sentinel index, and an index that points nowhere would crash the code that follows it.
  template <typename Value>
  void fill_missing(std::vector<std::uint32_t>& stream, std::size_t missing_count, std::vector<Value>& values,
                    Value filler) {
    if (missing_count == 0) return;
    const auto filler_index = std::uint32_t(values.size());
    values.push_back(filler);
    std::replace(stream.begin(), stream.end(), missing, filler_index);
  }

  // `f 1//1 2//2 3//3` with as many vn as v is per-vertex data: say so with an empty index
  // stream, as PLY and OFF meshes do, so has_per_vertex_normals() holds and a write-read round
  // trip of an unreferenced per-vertex stream comes back the same.
  void collapse_to_per_vertex(std::vector<std::uint32_t>& stream, std::size_t value_count) const {
    if (!stream.empty() && value_count == mesh_.positions.size() && stream == mesh_.indices) stream.clear();
  }

  static constexpr std::int32_t unresolved = -2;

  std::string_view bytes_;
  StatementReader statements_;
  Mesh mesh_;
  bool seen_statement_ = false;

  std::size_t face_count_ = 0;
  std::size_t line_elements_ = 0, point_elements_ = 0;
  std::vector<Corner> corners_;
  std::size_t missing_texcoords_ = 0, missing_normals_ = 0;

  bool has_colours_ = false;
  std::vector<double> red_, green_, blue_;

  std::string group_name_;
  std::uint8_t group_is_object_ = 0;
  std::int32_t group_ = -1;
  std::unordered_map<std::string, std::int32_t> group_ids_;
  std::string material_name_;
  std::int32_t material_ = -1;
  std::unordered_map<std::string, std::int32_t> material_ids_;
  bool has_smoothing_groups_ = false;
  std::uint32_t smoothing_group_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Parallel reading of large files.
//
// The file is cut at line ends into chunks. A first parallel pass counts each chunk's v, vt,
// vn and f statements and face corners; their prefix sums say where each chunk's data goes, and
// how many of each kind are defined before it (what its face references resolve against). A
// second parallel pass parses every chunk straight into the mesh's arrays; statements that set
// state (g, o, usemtl, s, mtllib, leading comments) are collected with the number of faces
// before them and replayed in order by ObjReader::assemble. This path takes the files
// exporters write: no line continuations, one corner form for every face, no vertex colours,
// no l, p or other statements. On anything else, and on any error, the file is read again by
// the sequential reader, which gives the same mesh or the error message with its line.

// A statement's keyword, classified; `rest` is what follows it.
enum class ObjStatement { blank, comment, position, texcoord, normal, face, state, other };

ObjStatement classify(std::string_view line, std::string_view& rest) {
  std::size_t begin = 0;
  while (begin < line.size() && is_blank(line[begin])) ++begin;
  if (begin == line.size()) return ObjStatement::blank;
  if (line[begin] == '#') return ObjStatement::comment;
  std::size_t end = begin;
  while (end < line.size() && !is_blank(line[end])) ++end;
  const std::string_view keyword = line.substr(begin, end - begin);
  rest = line.substr(end);
  // By length first: this runs once per line, and a string compare per keyword showed up.
  if (keyword.size() == 1) {
    switch (keyword[0]) {
      case 'v': return ObjStatement::position;
      case 'f': return ObjStatement::face;
      case 'g':
      case 'o':
      case 's': return ObjStatement::state;
      default: return ObjStatement::other;
    }
  }
  if (keyword.size() == 2 && keyword[0] == 'v') {
    if (keyword[1] == 't') return ObjStatement::texcoord;
    if (keyword[1] == 'n') return ObjStatement::normal;
  }
  if (keyword == "usemtl" || keyword == "mtllib") return ObjStatement::state;
  return ObjStatement::other;
}

struct ObjChunk {
  std::string_view bytes;
  // Counted by the first pass; `before` is the sum over earlier chunks.
  struct Counts {
    std::size_t positions = 0, texcoords = 0, normals = 0, faces = 0, corners = 0;
  } counts, before;
  unsigned forms = 0;     // bit 1 << form for the first corner of each face
  bool supported = true;  // only statements the parallel path handles
  bool any_statement = false;
  std::vector<std::pair<std::size_t, std::string_view>> statements;  // for ObjReader::assemble
};

void count_chunk(ObjChunk& chunk) {
  io::for_each_line(chunk.bytes, [&](std::string_view line) {
    // A backslash continues any line, comments included (StatementReader).
    std::string_view trailing = line;
    while (!trailing.empty() && is_blank(trailing.back())) trailing.remove_suffix(1);
    if (!trailing.empty() && trailing.back() == '\\') chunk.supported = false;
    std::string_view rest;
    const ObjStatement kind = classify(line, rest);
    if (kind == ObjStatement::blank || kind == ObjStatement::comment) return;
    chunk.any_statement = true;
    if (kind == ObjStatement::other) chunk.supported = false;
    chunk.counts.positions += kind == ObjStatement::position;
    chunk.counts.texcoords += kind == ObjStatement::texcoord;
    chunk.counts.normals += kind == ObjStatement::normal;
    if (kind != ObjStatement::face) return;
    ++chunk.counts.faces;
    const std::string_view first = next_token(rest);
    if (first.empty()) return;  // an error the second pass reports
    const std::size_t slash = first.find('/');
    unsigned form = position_only;
    if (slash != std::string_view::npos) {
      if (first.substr(slash + 1, 1) == "/")
        form = with_normal;
      else
        form = first.find('/', slash + 1) == std::string_view::npos ? with_texcoord : with_texcoord | with_normal;
    }
    chunk.forms |= 1u << form;
    // Corners: the first, then every start of a blank-separated token before a comment.
    std::size_t corners = 1;
    bool blank = false;
    for (const char c : rest) {
      if (c == '#') break;
      const bool is_blank_now = is_blank(c);
      corners += blank && !is_blank_now;
      blank = is_blank_now;
    }
    chunk.counts.corners += corners;
  });
}

// The second pass over one chunk, into the mesh's arrays at the chunk's offsets. Throws
// nk::Error (with a line number that means nothing: the caller reads again sequentially).
class ObjChunkParser : ObjSyntax {
 public:
  ObjChunkParser(const std::string& name, Mesh& mesh, unsigned form) : ObjSyntax(name), mesh_(mesh), form_(form) {}

  void parse(ObjChunk& chunk) {
    ObjChunk::Counts at = chunk.before;
    // Where the chunk's data ends: never written past, whatever the text says.
    end_ = {chunk.before.positions + chunk.counts.positions, chunk.before.texcoords + chunk.counts.texcoords,
            chunk.before.normals + chunk.counts.normals, chunk.before.faces + chunk.counts.faces,
            chunk.before.corners + chunk.counts.corners};
    const bool first_chunk = at.positions + at.texcoords + at.normals + at.faces == 0;
    bool seen_statement = !first_chunk;
    io::for_each_line(chunk.bytes, [&](std::string_view line) {
      std::string_view rest;
      switch (classify(line, rest)) {
        case ObjStatement::blank: return;
        case ObjStatement::comment:
          if (!seen_statement) chunk.statements.emplace_back(at.faces, line);
          return;
        case ObjStatement::position: {
          float values[4];
          const std::size_t count = read_numbers(rest, values);
          if (count != 3 && count != 4) fail("not for the parallel path");  // colours, or an error
          if (at.positions == end_.positions) fail("the passes disagree");
          mesh_.positions[at.positions++] = {values[0], values[1], values[2]};
          break;
        }
        case ObjStatement::texcoord: {
          float values[3] = {0, 0, 0};
          const std::size_t count = read_numbers(rest, values);
          if (count < 1 || count > 3) fail("vt needs u [v [w]]");
          if (at.texcoords == end_.texcoords) fail("the passes disagree");
          mesh_.texcoords[at.texcoords++] = {values[0], values[1]};
          break;
        }
        case ObjStatement::normal: {
          float values[3];
          if (read_numbers(rest, values) != 3) fail("vn needs x y z");
          if (at.normals == end_.normals) fail("the passes disagree");
          mesh_.normals[at.normals++] = {values[0], values[1], values[2]};
          break;
        }
        case ObjStatement::face: read_face(rest, at); break;
        case ObjStatement::state: chunk.statements.emplace_back(at.faces, line); break;
        case ObjStatement::other: fail("not for the parallel path");
      }
      seen_statement = true;
    });
    // Both passes classify and count alike; these checks are the guard that they did.
    if (at.positions != end_.positions || at.texcoords != end_.texcoords || at.normals != end_.normals ||
        at.faces != end_.faces || at.corners != end_.corners)
      fail("the passes disagree");
  }

 private:
  void read_face(std::string_view rest, ObjChunk::Counts& at) {
    const std::size_t first = at.corners;
    for (std::string_view token = next_token(rest); !token.empty(); token = next_token(rest)) {
      Reference written[3];
      if (parse_corner(token, written) != form_) fail("mixed corner forms");
      if (at.corners == end_.corners || at.faces == end_.faces) fail("the passes disagree");
      const std::size_t corner = at.corners - first;
      mesh_.indices[at.corners] = resolve(written[0], at.positions, position_kind, "face", at.faces, corner);
      if (form_ & with_texcoord)
        mesh_.texcoord_indices[at.corners] = resolve(written[1], at.texcoords, texcoord_kind, "face", at.faces, corner);
      if (form_ & with_normal)
        mesh_.normal_indices[at.corners] = resolve(written[2], at.normals, normal_kind, "face", at.faces, corner);
      ++at.corners;
    }
    if (at.corners - first < 3) fail("a face needs at least 3 corners");
    if (!mesh_.face_offsets.empty()) mesh_.face_offsets[at.faces + 1] = std::uint32_t(at.corners);
    ++at.faces;
  }

  Mesh& mesh_;
  unsigned form_;
  ObjChunk::Counts end_;
};

std::optional<Mesh> read_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunk_count) {
  if (bytes.substr(0, 3) == "\xEF\xBB\xBF") bytes.remove_prefix(3);  // UTF-8 byte order mark
  std::vector<ObjChunk> chunks;
  for (const std::string_view piece : io::cut_at_lines(bytes, chunk_count)) chunks.emplace_back().bytes = piece;
  tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t k) { count_chunk(chunks[k]); });
  ObjChunk::Counts total;
  unsigned forms = 0;
  for (ObjChunk& chunk : chunks) {
    if (!chunk.supported) return std::nullopt;
    chunk.before = total;
    total.positions += chunk.counts.positions, total.texcoords += chunk.counts.texcoords;
    total.normals += chunk.counts.normals, total.faces += chunk.counts.faces, total.corners += chunk.counts.corners;
    forms |= chunk.forms;
  }
  // One form for all faces (std::has_single_bit), data to index, a first chunk with statements
  // (else leading comments could continue into the next), and counts that fit 32 bits.
  if ((forms & (forms - 1)) != 0 || total.positions == 0 || chunks.empty() || !chunks.front().any_statement ||
      std::max({total.positions, total.texcoords, total.normals, total.corners}) >= max_elements)
    return std::nullopt;
  const unsigned form = forms == 0 ? position_only : unsigned(std::countr_zero(forms));

  Mesh mesh;
  mesh.positions.resize(total.positions);
  mesh.texcoords.resize(total.texcoords);
  mesh.normals.resize(total.normals);
  mesh.indices.resize(total.corners);
  if (form & with_texcoord) mesh.texcoord_indices.resize(total.corners);
  if (form & with_normal) mesh.normal_indices.resize(total.corners);
  if (total.corners != 3 * total.faces) mesh.face_offsets.assign(total.faces + 1, 0);
  std::atomic<bool> failed = false;
  tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t k) {
    try {
      ObjChunkParser(name, mesh, form).parse(chunks[k]);
    } catch (const Error&) {
      failed = true;
    }
  });
  if (failed) return std::nullopt;
  std::vector<std::pair<std::size_t, std::string_view>> statements;
  for (const ObjChunk& chunk : chunks)
    statements.insert(statements.end(), chunk.statements.begin(), chunk.statements.end());
  try {
    return ObjReader(bytes, name).assemble(std::move(mesh), statements);
  } catch (const Error&) {
    return std::nullopt;  // the sequential reader names the line
  }
}

// ---------------------------------------------------------------------------------------------
// The writer: header comments, mtllib, v (with colour), vt, vn, then the faces with g / usemtl / s
// written where they change, then the statements kept verbatim. Floats are the shortest text
// that reads back as the same float, so read_obj(write_obj(mesh)) == mesh.

[[noreturn]] void fail_write(const std::filesystem::path& path, const std::string& what) {
  io::fail(path.string(), "cannot write OBJ: " + what);
}

void write_index(io::Writer& out, std::uint32_t zero_based) {
  char text[16];
  const auto result = std::to_chars(text, text + sizeof text, std::uint64_t(zero_based) + 1);
  out.write(std::string_view(text, std::size_t(result.ptr - text)));
}

// A comment or name written on one line: line breaks inside would start new statements, and a
// trailing backslash would swallow the next line.
std::string one_line(std::string_view text) {
  std::string line(text);
  std::replace(line.begin(), line.end(), '\n', ' ');
  std::replace(line.begin(), line.end(), '\r', ' ');
  if (!line.empty() && line.back() == '\\') line += ' ';
  return line;
}

const Property* find_property(const std::vector<Property>& properties, std::string_view name, std::size_t count) {
  for (const Property& property : properties)
    if (property.name == name && !property.is_list && property.values.size() == count) return &property;
  return nullptr;
}

// OBJ colours are 0..1; integer colours (PLY, OFF) are scaled from their type's full range.
float colour_component(const Property& property, std::size_t vertex) {
  const double value = property.values[vertex];
  if (property.type == ScalarType::UInt8) return float(value / 255.0);
  if (property.type == ScalarType::UInt16) return float(value / 65535.0);
  return float(value);
}

// How faces refer to one attribute stream: through their own indices, by vertex index, or not.
struct AttributeReferences {
  const std::vector<std::uint32_t>* indices = nullptr;  // null: not referenced
};

AttributeReferences references(const std::vector<std::uint32_t>& attribute_indices, std::size_t value_count,
                               const Mesh& mesh) {
  if (!attribute_indices.empty()) return {&attribute_indices};
  if (value_count != 0 && value_count == mesh.positions.size()) return {&mesh.indices};
  return {};
}

void check_writable(const Mesh& mesh, const std::filesystem::path& path) {
  const std::size_t corners = mesh.indices.size();
  const std::size_t faces = mesh.face_count();
  if (mesh.face_offsets.empty() ? corners % 3 != 0
                                : mesh.face_offsets.front() != 0 || mesh.face_offsets.back() != corners ||
                                      !std::is_sorted(mesh.face_offsets.begin(), mesh.face_offsets.end()))
    fail_write(path, "face_offsets do not match indices");
  for (std::uint32_t index : mesh.indices)
    if (index >= mesh.positions.size()) fail_write(path, fmt::format("vertex index {} is out of range", index));
  const auto check_stream = [&](const std::vector<std::uint32_t>& stream, std::size_t count, const char* what) {
    if (stream.empty()) return;
    if (stream.size() != corners) fail_write(path, fmt::format("{} indices are not one per corner", what));
    for (std::uint32_t index : stream)
      if (index >= count) fail_write(path, fmt::format("{} index {} is out of range", what, index));
  };
  check_stream(mesh.texcoord_indices, mesh.texcoords.size(), "texture coordinate");
  check_stream(mesh.normal_indices, mesh.normals.size(), "normal");
  const auto check_faces = [&](const auto& values, std::size_t names, const char* what) {
    if (values.empty()) return;
    if (values.size() != faces) fail_write(path, fmt::format("{} are not one per face", what));
    for (const auto value : values)
      if (value < -1 || (value >= 0 && std::size_t(value) >= names))
        fail_write(path, fmt::format("{} {} has no name", what, value));
  };
  check_faces(mesh.face_groups, mesh.group_names.size(), "face groups");
  check_faces(mesh.face_materials, mesh.material_names.size(), "face materials");
  if (!mesh.face_smoothing_groups.empty() && mesh.face_smoothing_groups.size() != faces)
    fail_write(path, "face smoothing groups are not one per face");
}

void write_positions(io::Writer& file, const Mesh& mesh) {
  const std::size_t count = mesh.positions.size();
  const Property* red = find_property(mesh.vertex_properties, "red", count);
  const Property* green = find_property(mesh.vertex_properties, "green", count);
  const Property* blue = find_property(mesh.vertex_properties, "blue", count);
  const bool colours = red && green && blue;
  io::write_items(file, count, [&](io::Writer& out, std::size_t vertex) {
    const Vec3& p = mesh.positions[vertex];
    out.write("v ");
    out.vector(p);
    if (colours) {
      out.write(" ");
      out.number(colour_component(*red, vertex));
      out.write(" ");
      out.number(colour_component(*green, vertex));
      out.write(" ");
      out.number(colour_component(*blue, vertex));
    }
    out.write("\n");
  });
}

void write_texcoords_and_normals(io::Writer& file, const Mesh& mesh) {
  io::write_items(file, mesh.texcoords.size(), [&](io::Writer& out, std::size_t i) {
    const Vec2& t = mesh.texcoords[i];
    out.write("vt ");
    out.number(t.x);
    out.write(" ");
    out.number(t.y);
    out.write("\n");
  });
  io::write_items(file, mesh.normals.size(), [&](io::Writer& out, std::size_t i) {
    const Vec3& n = mesh.normals[i];
    out.write("vn ");
    out.vector(n);
    out.write("\n");
  });
}

// g, usemtl and s before face `face` when they differ from the previous face (or, for s, at the
// first face, so the file says it has smoothing groups).
void write_face_organisation(io::Writer& out, const Mesh& mesh, std::size_t face) {
  const auto changed = [&](const auto& values) {
    return !values.empty() && (face == 0 ? values[0] != -1 : values[face] != values[face - 1]);
  };
  if (changed(mesh.face_groups)) {
    const std::int32_t group = mesh.face_groups[face];
    const bool object = group >= 0 && std::size_t(group) < mesh.group_is_object.size() && mesh.group_is_object[group];
    out.write(object ? "o" : "g");
    if (group >= 0) out.print(" {}", one_line(mesh.group_names[group]));
    out.write("\n");
  }
  if (changed(mesh.face_materials)) {
    const std::int32_t material = mesh.face_materials[face];
    out.write("usemtl");
    if (material >= 0) out.print(" {}", one_line(mesh.material_names[material]));
    out.write("\n");
  }
  const auto& smoothing = mesh.face_smoothing_groups;
  if (!smoothing.empty() && (face == 0 || smoothing[face] != smoothing[face - 1])) {
    if (smoothing[face] == 0)
      out.write("s off\n");
    else
      out.print("s {}\n", smoothing[face]);
  }
}

void write_faces(io::Writer& file, const Mesh& mesh) {
  const AttributeReferences texcoords = references(mesh.texcoord_indices, mesh.texcoords.size(), mesh);
  const AttributeReferences normals = references(mesh.normal_indices, mesh.normals.size(), mesh);
  const MeshView view = mesh.view();
  io::write_items(file, view.face_count(), [&](io::Writer& out, std::size_t face) {
    write_face_organisation(out, mesh, face);
    out.write("f");
    for (std::size_t corner = view.face_begin(face); corner < view.face_end(face); ++corner) {
      out.write(" ");
      write_index(out, mesh.indices[corner]);
      if (texcoords.indices || normals.indices) out.write("/");
      if (texcoords.indices) write_index(out, (*texcoords.indices)[corner]);
      if (normals.indices) {
        out.write("/");
        write_index(out, (*normals.indices)[corner]);
      }
    }
    out.write("\n");
  });
}

}  // namespace

Mesh read_obj(std::string_view bytes, const std::string& name) {
  if (const std::size_t chunks = io::parallel_chunks_for(bytes.size()))
    if (std::optional<Mesh> mesh = io::read_obj_in_chunks(bytes, name, chunks)) return std::move(*mesh);
  return ObjReader(bytes, name).read();
}

namespace io {

std::optional<Mesh> read_obj_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks) {
  return read_in_chunks(bytes, name, std::max<std::size_t>(1, chunks));
}

}  // namespace io

namespace io {

void write_obj(Writer& out, const Mesh& mesh, const std::filesystem::path& path) {
  check_writable(mesh, path);
  for (const std::string& comment : mesh.comments) out.print("#{}{}\n", comment.empty() ? "" : " ", one_line(comment));
  for (const std::string& library : mesh.material_libraries) out.print("mtllib {}\n", one_line(library));
  write_positions(out, mesh);
  write_texcoords_and_normals(out, mesh);
  write_faces(out, mesh);
  for (const std::string& statement : mesh.obj_extra_statements) out.print("{}\n", one_line(statement));
}

}  // namespace io
}  // namespace nk

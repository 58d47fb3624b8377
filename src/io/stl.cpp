// STL, the stereolithography format (3D Systems, 1987): reading and writing.
//
// STL stores a triangle soup: every triangle carries its own three corner positions and a facet
// normal, with no shared vertices. Two encodings exist:
//   binary: an 80-byte header (free text, by convention not starting with "solid", although
//     many exporters ignore that), a little-endian uint32 triangle count, then 50 bytes per
//     triangle: normal, three vertices (twelve float32) and a 16-bit "attribute byte count"
//     that some tools use for colour;
//   ascii: "solid NAME", then per triangle "facet normal nx ny nz / outer loop / vertex x y z
//     (three times) / endloop / endfacet", then "endsolid NAME".
//
// Detection: a file whose size is exactly 84 + 50 * (its triangle count) is binary, even when it
// starts with "solid" (SolidWorks and others write such headers). Otherwise a file starting with
// "solid" followed by text is ascii; anything else is a binary file of the wrong size, reported
// with both sizes.
//
// What survives a read (docs/io-ply-stl.md):
//   - positions: welded into shared vertices when ReadOptions::weld_stl (the default), with
//     ReadOptions::stl_weld_tolerance (a binary file in place, nk::weld_position_records over its
//     records; ascii through a soup, nk::weld_vertices); three vertices per triangle otherwise;
//   - facet normals are NOT kept: files in the wild often hold zero, stale or flipped ones, and
//     every consumer recomputes them (write_stl does, from the positions);
//   - the attribute word: face property "attribute" (uint16) when any triangle has a nonzero one;
//   - the binary header text (trailing NULs and spaces removed) or the ascii solid name: in
//     comments, and written back by write_stl.
#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <tbb/parallel_for.h>

#include "io_common.hpp"
#include "normalkit/weld.hpp"

namespace nk {
namespace {

constexpr std::size_t header_size = 80;
constexpr std::size_t count_size = 4;
constexpr std::size_t record_size = 50;
constexpr std::size_t first_record = header_size + count_size;

std::uint32_t load_u32_le(const char* from) {
  std::uint32_t value;
  std::memcpy(&value, from, 4);
  if constexpr (std::endian::native == std::endian::big) value = __builtin_bswap32(value);
  return value;
}
std::uint16_t load_u16_le(const char* from) {
  std::uint16_t value;
  std::memcpy(&value, from, 2);
  if constexpr (std::endian::native == std::endian::big) value = __builtin_bswap16(value);
  return value;
}
// Only the big-endian branch of load_corners calls it (clang notes it as unused elsewhere).
[[maybe_unused]] float load_float_le(const char* from) { return std::bit_cast<float>(load_u32_le(from)); }

void store_u32_le(char* to, std::uint32_t value) {
  if constexpr (std::endian::native == std::endian::big) value = __builtin_bswap32(value);
  std::memcpy(to, &value, 4);
}
void store_u16_le(char* to, std::uint16_t value) {
  if constexpr (std::endian::native == std::endian::big) value = __builtin_bswap16(value);
  std::memcpy(to, &value, 2);
}
void store_float_le(char* to, float value) { store_u32_le(to, std::bit_cast<std::uint32_t>(value)); }

// ' ' and '\t' '\n' '\v' '\f' '\r' (9 to 13): two compares instead of six.
bool is_space(char c) { return c == ' ' || static_cast<unsigned char>(c - '\t') < 5; }

// ASCII letters only, as the keywords are: std::tolower, a library call per character, was a
// seventh of an ascii read.
char ascii_lower(char c) { return c >= 'A' && c <= 'Z' ? char(c - 'A' + 'a') : c; }

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) { return ascii_lower(x) == ascii_lower(y); });
}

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

std::string_view trimmed(std::string_view text) {
  while (!text.empty() && (is_space(text.front()) || text.front() == '\0')) text.remove_prefix(1);
  while (!text.empty() && (is_space(text.back()) || text.back() == '\0')) text.remove_suffix(1);
  return text;
}

// --- which encoding -----------------------------------------------------------------------

bool starts_with_solid(std::string_view bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && is_space(bytes[i])) ++i;
  const std::string_view word = bytes.substr(i, 5);
  return equals_ignoring_case(word, "solid") && (i + 5 == bytes.size() || is_space(bytes[i + 5]));
}

// Text has no control bytes other than whitespace; a binary file's floats almost always do.
bool looks_like_text(std::string_view bytes) {
  const std::string_view start = bytes.substr(0, 1024);
  return std::none_of(start.begin(), start.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return byte < 32 && !is_space(c);
  });
}

enum class Encoding { Ascii, Binary };

Encoding detect_encoding(std::string_view bytes, const std::string& name) {
  if (bytes.empty()) io::fail(name, "empty file");
  if (bytes.size() >= first_record) {
    const std::uint64_t triangles = load_u32_le(bytes.data() + header_size);
    if (first_record + record_size * triangles == bytes.size()) return Encoding::Binary;
  }
  if (starts_with_solid(bytes) && looks_like_text(bytes)) return Encoding::Ascii;
  if (bytes.size() < first_record)
    io::fail(name, fmt::format("not an STL file: {} bytes are too few for a binary STL (84 at least) and the file does "
                               "not start with 'solid'",
                               bytes.size()));
  const std::uint64_t triangles = load_u32_le(bytes.data() + header_size);
  io::fail_at_byte(name, header_size,
                   fmt::format("binary STL declares {} triangles, which take {} bytes, but the file has {} bytes",
                               triangles, first_record + record_size * triangles, bytes.size()));
}

// --- binary -------------------------------------------------------------------------------

struct Soup {
  std::vector<Vec3> corners;              // three per triangle
  std::vector<std::uint16_t> attributes;  // one per triangle
  std::vector<std::string> names;         // header text or solid names
};

// The corner positions of a binary record, in file order (three float32 each from byte 12).
void load_corners(const char* record, Vec3 corners[3]) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(corners, record + 12, 36);
  } else {
    for (std::size_t k = 0; k < 9; ++k) (&corners[k / 3].x)[k % 3] = load_float_le(record + 12 + 4 * k);
  }
}

// Every corner coordinate of the records finite, or the first one that is not named by its byte.
void check_finite_records(std::string_view bytes, const std::string& name, std::size_t triangles) {
  const char* records = bytes.data() + first_record;
  for (std::size_t t = 0; t < triangles; ++t) {
    Vec3 corners[3];
    load_corners(records + t * record_size, corners);
    for (std::size_t k = 0; k < 3; ++k) {
      const Vec3& p = corners[k];
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) continue;
      const std::size_t axis = !std::isfinite(p.x) ? 0 : !std::isfinite(p.y) ? 1 : 2;
      io::fail_at_byte(name, first_record + t * record_size + 12 + 12 * k + 4 * axis,
                       fmt::format("vertex {} of triangle {} is not finite ({}, {}, {})", k, t, p.x, p.y, p.z));
    }
  }
}

std::vector<std::string> header_names(std::string_view bytes) {
  const std::string_view header = trimmed(bytes.substr(0, header_size));
  if (header.empty()) return {};
  return {std::string(header)};
}

std::vector<std::uint16_t> record_attributes(std::string_view bytes, std::size_t triangles) {
  std::vector<std::uint16_t> attributes(triangles);
  const char* records = bytes.data() + first_record;
  for (std::size_t t = 0; t < triangles; ++t) attributes[t] = load_u16_le(records + t * record_size + 48);
  return attributes;
}

Soup read_binary(std::string_view bytes, const std::string& name) {
  const std::size_t triangles = load_u32_le(bytes.data() + header_size);
  check_finite_records(bytes, name, triangles);
  Soup soup;
  soup.names = header_names(bytes);
  // reserve + insert rather than resize: no zero-filling of an array about to be overwritten.
  soup.corners.reserve(3 * triangles);
  const char* records = bytes.data() + first_record;
  for (std::size_t t = 0; t < triangles; ++t) {
    Vec3 corners[3];
    load_corners(records + t * record_size, corners);
    soup.corners.insert(soup.corners.end(), corners, corners + 3);
  }
  soup.attributes = record_attributes(bytes, triangles);
  return soup;
}

// --- ascii --------------------------------------------------------------------------------

// A number word of the ascii grammar: std::from_chars after an optional '+'. errc() when the
// whole word is the number, result_out_of_range for a value beyond float, invalid_argument for
// anything else. FacetRun::number below is the same parse, so both ascii readers give the same
// floats.
std::errc parse_float(std::string_view text, float& value) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [stop, error] = std::from_chars(begin, end, value);
  if (error != std::errc()) return error;
  return stop == end ? std::errc() : std::errc::invalid_argument;
}

class AsciiReader {
 public:
  AsciiReader(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  Soup read() {
    // One or more solids; each "solid NAME ... endsolid [NAME]".
    expect_keyword("solid");
    while (true) {
      read_solid();
      skip_space();
      if (position_ >= bytes_.size()) return std::move(soup_);
      if (!next_is_keyword("solid")) fail("unexpected data after 'endsolid': " + quoted(peek_word()));
      expect_keyword("solid");
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { io::fail_at_line(name_, line_, what); }

  void skip_space() {
    while (position_ < bytes_.size() && is_space(bytes_[position_])) {
      if (bytes_[position_] == '\n') ++line_;
      ++position_;
    }
  }
  std::string_view peek_word() const {
    std::size_t end = position_;
    while (end < bytes_.size() && !is_space(bytes_[end])) ++end;
    return bytes_.substr(position_, end - position_);
  }
  std::string_view word(std::string_view expected) {
    skip_space();
    if (position_ >= bytes_.size()) {
      if (facet_ >= 0) fail(fmt::format("file ends inside facet {} (expected '{}')", facet_, expected));
      fail(fmt::format("file ends before '{}'", expected));
    }
    const std::string_view result = peek_word();
    position_ += result.size();
    return result;
  }
  bool next_is_keyword(std::string_view keyword) {
    skip_space();
    return equals_ignoring_case(peek_word(), keyword);
  }
  void expect_keyword(std::string_view keyword) {
    const std::string_view found = word(keyword);
    if (!equals_ignoring_case(found, keyword)) fail(fmt::format("expected '{}', found {}", keyword, quoted(found)));
  }
  // The rest of the current line (a solid's name).
  std::string_view rest_of_line() {
    const std::size_t end = std::min(bytes_.find('\n', position_), bytes_.size());
    const std::string_view text = bytes_.substr(position_, end - position_);
    position_ = end;
    return trimmed(text);
  }
  float number(std::string_view what) {
    const std::string_view text = word(what);
    float value = 0;
    const std::errc error = parse_float(text, value);
    if (error == std::errc::result_out_of_range)
      fail(fmt::format("{} {} is out of range for a float", what, quoted(text)));
    if (error != std::errc()) fail(fmt::format("expected a number ({}), found {}", what, quoted(text)));
    return value;
  }

  void read_solid() {
    const std::string_view solid_name = rest_of_line();
    if (!solid_name.empty()) soup_.names.emplace_back(solid_name);
    while (true) {
      const std::string_view keyword = word("endsolid");
      if (equals_ignoring_case(keyword, "endsolid")) {
        rest_of_line();  // the repeated name, if any
        return;
      }
      if (!equals_ignoring_case(keyword, "facet"))
        fail(fmt::format("expected 'facet' or 'endsolid', found {}", quoted(keyword)));
      read_facet();
    }
  }

  void read_facet() {
    facet_ = static_cast<std::int64_t>(soup_.attributes.size());
    expect_keyword("normal");
    for (const char* axis : {"normal x", "normal y", "normal z"}) number(axis);  // not kept: see above
    expect_keyword("outer");
    expect_keyword("loop");
    int corners = 0;
    while (true) {
      const std::string_view keyword = word("endloop");
      if (equals_ignoring_case(keyword, "endloop")) break;
      if (!equals_ignoring_case(keyword, "vertex"))
        fail(fmt::format("expected 'vertex' or 'endloop', found {}", quoted(keyword)));
      if (corners == 3) fail(fmt::format("facet {} has more than 3 vertices (STL facets are triangles)", facet_));
      const std::size_t vertex_line = line_;
      Vec3 p;
      p.x = number("vertex x");
      p.y = number("vertex y");
      p.z = number("vertex z");
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        io::fail_at_line(
            name_, vertex_line,
            fmt::format("vertex {} of facet {} is not finite ({}, {}, {})", corners, facet_, p.x, p.y, p.z));
      soup_.corners.push_back(p);
      ++corners;
    }
    if (corners != 3) fail(fmt::format("facet {} has {} vertices; STL facets have 3", facet_, corners));
    expect_keyword("endfacet");
    soup_.attributes.push_back(0);
    facet_ = -1;
  }

  std::string_view bytes_;
  const std::string& name_;
  std::size_t position_ = 0;
  std::size_t line_ = 1;
  std::int64_t facet_ = -1;  // the facet being read, for messages
  Soup soup_;
};

// --- ascii, in parallel -------------------------------------------------------------------
//
// A large ascii file (io::parallel_chunks_for) is cut at line ends into pieces. Each piece after
// the first starts its run of facets at its first line whose first word is "facet": in a file
// the sequential reader accepts, every word "facet" is that keyword (the other words are
// keywords, numbers and solid names, and a name follows "solid" on the same line), so each run
// holds whole facets, and the runs together hold the body's words in order. A piece without
// such a line belongs to the run before it. The runs are read at once, without line numbers;
// between facets a run may end one solid and start the next, and the last run ends with
// "endsolid". Anything else declines and the sequential reader reads the file, with its
// messages and line numbers: an error of any kind, a non-finite vertex, a facet that is not
// three vertices. So a file read in runs gives the sequential reader's soup, value for value
// (the same from_chars), and its solid names in the same order.

// Reads one run of facets, word by word; false for anything but whole facets and the ends and
// starts of solids between them (read).
class FacetRun {
 public:
  explicit FacetRun(std::string_view text) : text_(text) {}

  // Facets, and between them "endsolid" and the rest of its line, followed by "solid NAME" (the
  // next solid; a non-empty NAME is appended to `names`) or, in the last run only, by nothing.
  bool read(std::vector<Vec3>& corners, std::vector<std::string>& names, bool last) {
    while (true) {
      const std::string_view keyword = word();
      if (keyword.empty()) return !last;  // the end of the run; the file must not end here
      if (equals_ignoring_case(keyword, "facet")) {
        if (!read_facet(corners)) return false;
        continue;
      }
      if (!equals_ignoring_case(keyword, "endsolid")) return false;
      rest_of_line();  // its name, if any
      const std::string_view next = word();
      if (next.empty()) return last;  // the file ends here, or the next run would start with a facet
      if (!equals_ignoring_case(next, "solid")) return false;
      const std::string_view name = rest_of_line();
      if (!name.empty()) names.emplace_back(name);
    }
  }

 private:
  // The rest of the current line, trimmed, as the sequential reader takes a solid's name.
  std::string_view rest_of_line() {
    const std::size_t end = std::min(text_.find('\n', position_), text_.size());
    const std::string_view text = text_.substr(position_, end - position_);
    position_ = end;
    return trimmed(text);
  }
  void skip_space() {
    while (position_ < text_.size() && is_space(text_[position_])) ++position_;
  }
  bool at_word_end(std::size_t p) const { return p == text_.size() || is_space(text_[p]); }
  std::string_view word() {
    skip_space();
    const std::size_t begin = position_;
    while (!at_word_end(position_)) ++position_;
    return text_.substr(begin, position_ - begin);
  }
  // The next word, when it is `expected` in any case.
  bool keyword(std::string_view expected) {
    skip_space();
    const std::size_t end = position_ + expected.size();
    if (end > text_.size() || !at_word_end(end) ||
        !equals_ignoring_case(text_.substr(position_, expected.size()), expected))
      return false;
    position_ = end;
    return true;
  }
  // The next word, when it is a number: parse_float's, without finding the word's end first.
  // from_chars stops at the first character that cannot continue a number, and no whitespace
  // can, so it takes the whole word exactly when it stops at the word's end.
  bool number(float& value) {
    skip_space();
    const char* begin = text_.data() + position_;
    const char* end = text_.data() + text_.size();
    if (begin != end && *begin == '+') ++begin;
    const auto [stop, error] = std::from_chars(begin, end, value);
    position_ = std::size_t(stop - text_.data());
    return error == std::errc() && at_word_end(position_);
  }

  bool read_facet(std::vector<Vec3>& corners) {
    float normal[3];  // parsed, as the sequential reader does, but not kept
    if (!keyword("normal") || !number(normal[0]) || !number(normal[1]) || !number(normal[2]) || !keyword("outer") ||
        !keyword("loop"))
      return false;
    for (int k = 0; k < 3; ++k) {
      Vec3 p;
      if (!keyword("vertex") || !number(p.x) || !number(p.y) || !number(p.z)) return false;
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
      corners.push_back(p);
    }
    return keyword("endloop") && keyword("endfacet");
  }

  std::string_view text_;
  std::size_t position_ = 0;
};

// Where the first line of `piece` (which starts at a line start) whose first word is "facet"
// begins that word, or npos.
std::size_t first_facet_line(std::string_view piece) {
  for (std::size_t line = 0; line < piece.size();) {
    std::size_t p = line;
    while (p < piece.size() && piece[p] != '\n' && is_space(piece[p])) ++p;
    if (p + 5 < piece.size() && equals_ignoring_case(piece.substr(p, 5), "facet") && is_space(piece[p + 5])) return p;
    const std::size_t newline = piece.find('\n', p);
    if (newline == std::string_view::npos) break;
    line = newline + 1;
  }
  return std::string_view::npos;
}

std::optional<Soup> read_ascii_in_chunks(std::string_view bytes, std::size_t chunks) {
  // The first line, as the sequential reader takes it: "solid", then the name.
  std::size_t start = 0;
  while (start < bytes.size() && is_space(bytes[start])) ++start;
  if (!starts_with_solid(bytes)) return std::nullopt;
  const std::size_t line_end = std::min(bytes.find('\n', start + 5), bytes.size());
  Soup soup;
  const std::string_view name = trimmed(bytes.substr(start + 5, line_end - start - 5));
  if (!name.empty()) soup.names.emplace_back(name);
  const std::string_view body = bytes.substr(line_end);

  std::vector<std::size_t> run_starts = {0};
  const std::vector<std::string_view> pieces = io::cut_at_lines(body, chunks);
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    const std::size_t facet = first_facet_line(pieces[i]);
    if (facet != std::string_view::npos) run_starts.push_back(std::size_t(pieces[i].data() - body.data()) + facet);
  }
  const std::size_t runs = run_starts.size();
  std::vector<std::vector<Vec3>> corners(runs);
  std::vector<std::vector<std::string>> names(runs);  // of the solids that start in each run
  std::atomic<bool> declined = false;
  tbb::parallel_for(std::size_t(0), runs, [&](std::size_t r) {
    const std::size_t end = r + 1 < runs ? run_starts[r + 1] : body.size();
    // ~200 bytes per facet as exporters write them; growing past the guess costs one copy.
    corners[r].reserve(3 * (end - run_starts[r]) / 200);
    const std::string_view text = body.substr(run_starts[r], end - run_starts[r]);
    if (!FacetRun(text).read(corners[r], names[r], r + 1 == runs)) declined = true;
  });
  if (declined) return std::nullopt;
  for (std::vector<std::string>& run : names) soup.names.insert(soup.names.end(), run.begin(), run.end());
  std::size_t total = 0;
  for (const std::vector<Vec3>& run : corners) total += run.size();
  soup.corners.reserve(total);
  for (std::vector<Vec3>& run : corners) {
    soup.corners.insert(soup.corners.end(), run.begin(), run.end());
    std::vector<Vec3>().swap(run);  // freed as it is copied: the peak is one run more than the soup
  }
  soup.attributes.assign(total / 3, 0);
  return soup;
}

// --- from soup to mesh --------------------------------------------------------------------

// Face property "attribute" when some triangle has a nonzero attribute word, and the names as
// comments.
void add_attributes_and_names(Mesh& mesh, const std::vector<std::uint16_t>& attributes,
                              std::vector<std::string> names) {
  if (std::any_of(attributes.begin(), attributes.end(), [](std::uint16_t a) { return a != 0; })) {
    Property attribute;
    attribute.name = "attribute";
    attribute.type = ScalarType::UInt16;
    attribute.values.assign(attributes.begin(), attributes.end());
    mesh.face_properties.push_back(std::move(attribute));
  }
  mesh.comments = std::move(names);
}

// Corners are numbered with 32-bit indices.
void check_corner_count(std::size_t corners) {
  if (corners > std::numeric_limits<std::uint32_t>::max()) throw Error("STL: too many triangles for 32-bit indices");
}

// The welded mesh: a vertex at each representative corner's position (position_of(corner)), the
// corners indexing them.
template <typename PositionOf>
void take_weld(Mesh& mesh, Weld weld, const PositionOf& position_of) {
  mesh.positions.reserve(weld.representatives.size());
  for (const std::uint32_t corner : weld.representatives) mesh.positions.push_back(position_of(corner));
  mesh.indices = std::move(weld.remap);
}

Mesh mesh_from_soup(Soup soup, const ReadOptions& options) {
  Mesh mesh;
  check_corner_count(soup.corners.size());
  if (options.weld_stl) {
    take_weld(mesh, weld_vertices(soup.corners, {.tolerance = options.stl_weld_tolerance}),
              [&](std::uint32_t corner) { return soup.corners[corner]; });
  } else {
    mesh.positions = std::move(soup.corners);
    mesh.indices.resize(mesh.positions.size());
    for (std::size_t c = 0; c < mesh.indices.size(); ++c) mesh.indices[c] = static_cast<std::uint32_t>(c);
  }
  add_attributes_and_names(mesh, soup.attributes, std::move(soup.names));
  return mesh;
}

// A binary STL welded where it lies (little-endian machines): the weld reads the corners from
// the mapped records (nk::weld_position_records), so the 36-byte-per-triangle soup of
// read_binary is never made. The same mesh as mesh_from_soup(read_binary(...)).
Mesh read_binary_welded(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  const std::size_t triangles = load_u32_le(bytes.data() + header_size);
  check_corner_count(3 * triangles);
  check_finite_records(bytes, name, triangles);
  const PositionRecords corners{reinterpret_cast<const std::byte*>(bytes.data() + first_record), triangles, record_size,
                                12, 3};
  Mesh mesh;
  take_weld(mesh, weld_position_records(corners, {.tolerance = options.stl_weld_tolerance}),
            [&](std::uint32_t corner) { return corners.position(corner); });
  add_attributes_and_names(mesh, record_attributes(bytes, triangles), header_names(bytes));
  return mesh;
}

}  // namespace

Mesh read_stl(std::string_view bytes, const std::string& name, const ReadOptions& options) {
  if (detect_encoding(bytes, name) == Encoding::Binary) {
    const bool in_place = std::endian::native == std::endian::little && options.weld_stl;
    Mesh mesh = in_place ? read_binary_welded(bytes, name, options) : mesh_from_soup(read_binary(bytes, name), options);
    mesh.source_encoding = "binary_little_endian";
    return mesh;
  }
  std::optional<Soup> soup;
  if (const std::size_t chunks = io::parallel_chunks_for(bytes.size())) soup = read_ascii_in_chunks(bytes, chunks);
  Mesh mesh = mesh_from_soup(soup ? std::move(*soup) : AsciiReader(bytes, name).read(), options);
  mesh.source_encoding = "ascii";
  return mesh;
}

namespace io {

std::optional<Mesh> read_stl_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks,
                                       const ReadOptions& options) {
  try {
    if (detect_encoding(bytes, name) != Encoding::Ascii) return std::nullopt;
  } catch (const Error&) {
    return std::nullopt;  // not an STL file: the sequential reader reports it
  }
  std::optional<Soup> soup = read_ascii_in_chunks(bytes, std::max<std::size_t>(1, chunks));
  if (!soup) return std::nullopt;
  Mesh mesh = mesh_from_soup(std::move(*soup), options);
  mesh.source_encoding = "ascii";
  return mesh;
}

}  // namespace io

// ==========================================================================================
// Writing. Faces with more than three corners are fan-triangulated from their first corner
// (c0 c1 c2, c0 c2 c3, ...), exact for convex planar polygons. Each triangle's facet normal is
// computed here from its positions: the normalised cross product of two edges, in double, and
// (0, 0, 0) for a degenerate triangle. The attribute word comes from a face property
// "attribute" when there is one (each triangle of a polygon repeats it), else 0. The header
// (binary) or solid name (ascii) is the first comment, cut to 80 bytes in binary, empty when
// there is none.
// ==========================================================================================
namespace {

[[noreturn]] void write_error(const std::string& what) { throw Error("write_stl: " + what); }

void validate_for_stl(const Mesh& mesh) {
  const std::size_t vertex_count = mesh.positions.size();
  for (std::size_t v = 0; v < vertex_count; ++v) {
    const Vec3& p = mesh.positions[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      write_error(fmt::format("position of vertex {} is not finite ({}, {}, {})", v, p.x, p.y, p.z));
  }
  const std::size_t face_count = mesh.face_count();
  if (!mesh.face_offsets.empty()) {
    if (mesh.face_offsets.front() != 0 || mesh.face_offsets.back() != mesh.indices.size())
      write_error("face_offsets must start at 0 and end at the number of indices");
    for (std::size_t f = 0; f < face_count; ++f)
      if (mesh.face_offsets[f + 1] < mesh.face_offsets[f] + 3)
        write_error(fmt::format("face {} has fewer than 3 corners", f));
  } else if (mesh.indices.size() % 3 != 0) {
    write_error("without face_offsets the number of indices must be a multiple of 3");
  }
  for (std::size_t corner = 0; corner < mesh.indices.size(); ++corner)
    if (mesh.indices[corner] >= vertex_count)
      write_error(fmt::format("index of corner {} is {}, but there are {} vertices", corner, mesh.indices[corner],
                              vertex_count));
}

// The per-face attribute words, or empty when the mesh has no usable "attribute" property.
std::vector<std::uint16_t> attributes_of(const Mesh& mesh) {
  for (const Property& property : mesh.face_properties) {
    if (property.name != "attribute" || property.is_list) continue;
    if (property.values.size() != mesh.face_count())
      write_error(fmt::format("face property 'attribute' has {} values for {} faces", property.values.size(),
                              mesh.face_count()));
    std::vector<std::uint16_t> attributes;
    attributes.reserve(property.values.size());
    for (std::size_t f = 0; f < property.values.size(); ++f) {
      const double value = property.values[f];
      if (!(value >= 0 && value <= 65535 && value == std::floor(value)))
        write_error(fmt::format("attribute of face {} is {}, which does not fit 16 bits", f, value));
      attributes.push_back(static_cast<std::uint16_t>(value));
    }
    return attributes;
  }
  return {};
}

Vec3 facet_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double e1[3] = {double(b.x) - a.x, double(b.y) - a.y, double(b.z) - a.z};
  const double e2[3] = {double(c.x) - a.x, double(c.y) - a.y, double(c.z) - a.z};
  const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(length > 0) || !std::isfinite(length)) return {0, 0, 0};
  return {float(n[0] / length), float(n[1] / length), float(n[2] / length)};
}

// Calls emit(a, b, c) for every triangle of face f's fan triangulation.
template <typename Emit>
void for_face_triangles(const Mesh& mesh, const MeshView& view, std::size_t f, Emit&& emit) {
  const std::size_t begin = view.face_begin(f), end = view.face_end(f);
  for (std::size_t k = begin + 1; k + 1 < end; ++k)
    emit(mesh.positions[mesh.indices[begin]], mesh.positions[mesh.indices[k]], mesh.positions[mesh.indices[k + 1]]);
}

// Calls emit(a, b, c, face) for every triangle of the fan triangulation, in face order.
template <typename Emit>
void for_each_triangle(const Mesh& mesh, Emit&& emit) {
  const MeshView view = mesh.view();
  for (std::size_t f = 0; f < view.face_count(); ++f)
    for_face_triangles(mesh, view, f, [&](const Vec3& a, const Vec3& b, const Vec3& c) { emit(a, b, c, f); });
}

std::string solid_name(const Mesh& mesh) {
  if (mesh.comments.empty()) return "";
  std::string name = mesh.comments.front();
  std::replace_if(
      name.begin(), name.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return name;
}

void write_binary(io::Writer& out, const Mesh& mesh, std::uint64_t triangles,
                  const std::vector<std::uint16_t>& attributes) {
  char header[first_record] = {};
  if (!mesh.comments.empty()) {
    const std::string& text = mesh.comments.front();
    // The header is a fixed 80-byte field, not a C string: no terminator is wanted.
    const std::size_t length = std::min(text.size(), header_size);
    std::memcpy(header, text.data(), length);  // NOLINT(bugprone-not-null-terminated-result)
  }
  store_u32_le(header + header_size, static_cast<std::uint32_t>(triangles));
  out.write_bytes(header, sizeof header);
  std::string buffer;
  buffer.reserve(1 << 16);
  for_each_triangle(mesh, [&](const Vec3& a, const Vec3& b, const Vec3& c, std::size_t face) {
    char record[record_size];
    const Vec3 n = facet_normal(a, b, c);
    const Vec3* vectors[4] = {&n, &a, &b, &c};
    for (std::size_t v = 0; v < 4; ++v) {
      store_float_le(record + 12 * v, vectors[v]->x);
      store_float_le(record + 12 * v + 4, vectors[v]->y);
      store_float_le(record + 12 * v + 8, vectors[v]->z);
    }
    store_u16_le(record + 48, attributes.empty() ? 0 : attributes[face]);
    buffer.append(record, record_size);
    if (buffer.size() >= (1 << 16) - record_size) {
      out.write(buffer);
      buffer.clear();
    }
  });
  out.write(buffer);
}

// Faces are formatted in parallel by io::write_items (the text is what one thread writes).
void write_ascii(io::Writer& out, const Mesh& mesh) {
  const std::string name = solid_name(mesh);
  out.print("solid{}{}\n", name.empty() ? "" : " ", name);
  const MeshView view = mesh.view();
  io::write_items(out, view.face_count(), [&](io::Writer& text, std::size_t f) {
    auto vector = [&](const Vec3& v) {
      text.vector(v);
      text.put('\n');
    };
    for_face_triangles(mesh, view, f, [&](const Vec3& a, const Vec3& b, const Vec3& c) {
      text.write("facet normal ");
      vector(facet_normal(a, b, c));
      text.write("  outer loop\n");
      for (const Vec3* corner : {&a, &b, &c}) {
        text.write("    vertex ");
        vector(*corner);
      }
      text.write("  endloop\nendfacet\n");
    });
  });
  out.print("endsolid{}{}\n", name.empty() ? "" : " ", name);
}

}  // namespace

namespace io {

void write_stl(Writer& out, const Mesh& mesh, const WriteOptions& options) {
  validate_for_stl(mesh);
  const std::vector<std::uint16_t> attributes = attributes_of(mesh);
  const MeshView view = mesh.view();
  std::uint64_t triangles = 0;
  for (std::size_t f = 0; f < view.face_count(); ++f) triangles += view.face_size(f) - 2;
  if (options.stl_ascii) {
    write_ascii(out, mesh);
    return;
  }
  if (triangles > std::numeric_limits<std::uint32_t>::max()) write_error("more triangles than a binary STL can count");
  write_binary(out, mesh, triangles, attributes);
}

}  // namespace io
}  // namespace nk

// OFF (Object File Format, from Geomview): reader and writer.
//
// The format is the one in the Geomview manual, "OFF Files" (geomview.org/docs/html/OFF.html):
//
//   [ST][C][N][4][n]OFF                     header keyword; prefixes say what each vertex holds
//   [Ndim]                                  space dimension, only after nOFF
//   NVertices NFaces NEdges                 NEdges is not used (and may be left out)
//   x y z [nx ny nz] [r g b [a]] [s t]      one vertex per line: N normal, C colour, ST texcoord
//   n i0 i1 ... i(n-1) [colour]             one face per line, 0-based vertex indices; the colour
//                                           is nothing, a colormap index, or r g b [a]
//
// '#' starts a comment anywhere. Colours are integers 0..255 (most tools) or floats 0..1
// (Geomview); a file whose colour numbers are all integers 0..255 gets UInt8 colour properties,
// any other Float32. Counts in the header are untrusted: before anything is allocated they are
// checked against what the rest of the file could hold.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include <fast_float/fast_float.h>
#include <tbb/parallel_for.h>

#include "io_common.hpp"

namespace nk {
namespace {

constexpr double no_value = std::numeric_limits<double>::quiet_NaN();

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

// Text from a file quoted for an error message: at most 40 bytes, unprintable bytes as '?'.
std::string quoted(std::string_view text) {
  std::string out = "'";
  for (char c : text.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  if (text.size() > 40) out += "...";
  return out + "'";
}

bool parse_float(std::string_view token, float& value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+' && end - begin > 1 && begin[1] != '-' && begin[1] != '+') ++begin;
  const auto result = fast_float::from_chars(begin, end, value);
  return result.ec == std::errc() && result.ptr == end;
}

// Digits only: counts and vertex indices are never signed.
bool parse_count(std::string_view token, std::uint64_t& value) {
  if (token.empty() || !std::all_of(token.begin(), token.end(), is_digit)) return false;
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc();
}

// ---------------------------------------------------------------------------------------------
// Colour columns of vertices or faces, filled as elements name colours. An element that names
// none gets opaque white (colormap index -1) once the count of elements is known.

class ColourColumns {
 public:
  void add_rgba(std::size_t element, const std::string_view* tokens, std::size_t components, const float* values) {
    put(red_, element, values[0]);
    put(green_, element, values[1]);
    put(blue_, element, values[2]);
    if (components == 4) put(alpha_, element, values[3]);
    for (std::size_t c = 0; c < components; ++c) {
      std::uint64_t integer = 0;
      if (!parse_count(tokens[c], integer) || integer > 255) integers_ = false;
    }
  }
  void add_colormap_index(std::size_t element, double index) { put(colormap_index_, element, index); }

  void finish(std::size_t count, std::vector<Property>& properties) {
    const ScalarType type = integers_ ? ScalarType::UInt8 : ScalarType::Float32;
    const double full = integers_ ? 255.0 : 1.0;
    if (!red_.empty()) {
      add(properties, "red", type, red_, count, full);
      add(properties, "green", type, green_, count, full);
      add(properties, "blue", type, blue_, count, full);
    }
    if (!alpha_.empty()) add(properties, "alpha", type, alpha_, count, full);
    if (!colormap_index_.empty()) add(properties, "color_index", ScalarType::Int32, colormap_index_, count, -1.0);
  }

 private:
  static void put(std::vector<double>& channel, std::size_t element, double value) {
    channel.resize(element, no_value);
    channel.push_back(value);
  }
  static void add(std::vector<Property>& properties, const char* name, ScalarType type, std::vector<double>& values,
                  std::size_t count, double fill) {
    values.resize(count, no_value);
    std::replace_if(
        values.begin(), values.end(), [](double v) { return std::isnan(v); }, fill);
    properties.push_back({name, type, false, ScalarType::UInt8, std::move(values), {}});
  }

  std::vector<double> red_, green_, blue_, alpha_, colormap_index_;
  bool integers_ = true;
};

// ---------------------------------------------------------------------------------------------
// The reader: lines with comments cut off, split into blank-separated tokens.

struct Layout {
  bool texcoords = false, colours = false, normals = false, four_dimensional = false, dimension_line = false;
};

class OffReader {
 public:
  OffReader(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {
    if (bytes_.substr(0, 3) == "\xEF\xBB\xBF") bytes_.remove_prefix(3);  // UTF-8 byte order mark
  }

  Mesh read() {
    read_header();
    in_header_ = false;
    read_vertices();
    read_faces();
    if (next_line())
      fail(fmt::format("unexpected data: the header declares {} vertices and {} faces", vertex_count_, face_count_));
    vertex_colours_.finish(vertex_count_, mesh_.vertex_properties);
    face_colours_.finish(face_count_, mesh_.face_properties);
    return std::move(mesh_);
  }

  // The header as read() reads it, then the data lines in parallel (read_data_in_chunks);
  // nothing when that path declines.
  std::optional<Mesh> read_in_chunks(std::size_t chunks) {
    read_header();
    in_header_ = false;
    if (layout_.colours || !read_data_in_chunks(chunks)) return std::nullopt;
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { io::fail_at_line(name_, line_, what); }

  // Moves to the next line holding data; false at the end of the file.
  bool next_line() {
    tokens_.clear();
    next_token_ = 0;
    while (tokens_.empty()) {
      if (position_ >= bytes_.size()) return false;
      const char* start = bytes_.data() + position_;
      const std::size_t left = bytes_.size() - position_;
      const void* newline = std::memchr(start, '\n', left);
      const std::size_t length = newline ? std::size_t(static_cast<const char*>(newline) - start) : left;
      position_ += length + (newline ? 1 : 0);
      ++line_;
      std::string_view line(start, length);
      const std::size_t hash = line.find('#');
      split_into(line.substr(0, hash), tokens_);
      // Header comments: those in the header and on lines of their own before the first vertex.
      if (hash != std::string_view::npos && (in_header_ || (before_data_ && tokens_.empty())))
        keep_comment(line.substr(hash + 1));
      if (!in_header_ && !tokens_.empty()) before_data_ = false;
    }
    return true;
  }

  // One space after '#' is the usual separator, not part of the text; write_off puts it back.
  void keep_comment(std::string_view text) {
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    if (!text.empty() && text.front() == ' ') text.remove_prefix(1);
    mesh_.comments.emplace_back(text);
  }

  // ---- header

  void read_header() {
    if (!next_line()) {
      if (line_ == 0) {
        line_ = 1;
        fail("the file is empty; an OFF file starts with the keyword OFF");
      }
      fail("the file has no OFF header, only comments and blank lines");
    }
    read_keyword();
    if (layout_.four_dimensional) fail("4OFF (four-dimensional vertices) is not supported");
    if (layout_.dimension_line) {
      const std::uint64_t dimension = header_number("dimension");
      if (dimension != 3)
        fail(fmt::format("nOFF with dimension {} is not supported; normalkit reads 3D vertices", dimension));
    }
    const std::uint64_t vertices = header_number("vertex count");
    const std::uint64_t faces = header_number("face count");
    if (next_token_ < tokens_.size()) header_number("edge count");  // read, checked, not used
    if (next_token_ < tokens_.size())
      fail(fmt::format("unexpected {} after the element counts", quoted(tokens_[next_token_])));
    check_counts(vertices, faces);
  }

  // [ST][C][N][4][n]OFF, possibly followed directly by the vertex count ("OFF8 6 0", as some
  // datasets have it).
  void read_keyword() {
    std::string_view keyword = tokens_[0];
    const std::size_t off = keyword.find("OFF");
    if (off == std::string_view::npos)
      fail(fmt::format("not an OFF file: expected the keyword [ST][C][N][n]OFF, found {}", quoted(keyword)));
    std::string_view prefix = keyword.substr(0, off);
    const std::string_view glued = keyword.substr(off + 3);
    while (!prefix.empty()) {
      if (prefix.substr(0, 2) == "ST") {
        layout_.texcoords = true;
        prefix.remove_prefix(2);
        continue;
      }
      switch (prefix.front()) {
        case 'C': layout_.colours = true; break;
        case 'N': layout_.normals = true; break;
        case '4': layout_.four_dimensional = true; break;
        case 'n': layout_.dimension_line = true; break;
        default: fail(fmt::format("not an OFF file: unknown prefix in the keyword {}", quoted(keyword)));
      }
      prefix.remove_prefix(1);
    }
    if (glued.empty()) {
      next_token_ = 1;
    } else {
      tokens_[0] = glued;  // a number glued to the keyword
      next_token_ = 0;
    }
  }

  std::uint64_t header_number(const char* what) {
    if (next_token_ == tokens_.size() && !next_line()) fail(fmt::format("the file ends before the {}", what));
    const std::string_view token = tokens_[next_token_++];
    std::uint64_t value = 0;
    if (!parse_count(token, value)) fail(fmt::format("the {} {} is not a non-negative integer", what, quoted(token)));
    return value;
  }

  // Each vertex line has at least 5 bytes ("0 0 0") and each face line 7 ("3 0 1 2"), plus a
  // line break between lines; a header asking for more than the rest of the file can hold is
  // wrong, and is reported before anything is allocated from it.
  void check_counts(std::uint64_t vertices, std::uint64_t faces) {
    const std::uint64_t left = bytes_.size() - position_;
    const bool too_many = vertices > left || faces > left || 6 * vertices + 8 * faces > left + 1;
    if (too_many)
      fail(fmt::format("the header declares {} vertices and {} faces, but the {} bytes after it cannot hold them",
                       vertices, faces, left));
    vertex_count_ = std::size_t(vertices);
    face_count_ = std::size_t(faces);
    counts_line_ = line_;
  }

  // ---- vertices

  std::string layout_text() const {
    std::string text = "x y z";
    if (layout_.normals) text += " nx ny nz";
    if (layout_.colours) text += " r g b [a]";
    if (layout_.texcoords) text += " s t";
    return text;
  }

  [[noreturn]] void fail_truncated(const char* what, std::size_t read, std::size_t declared) const {
    fail(fmt::format("the file ends after {} of the {} {} declared on line {}", read, declared, what, counts_line_));
  }

  float number(std::string_view token) const {
    float value = 0;
    if (!parse_float(token, value)) fail(fmt::format("{} is not a number", quoted(token)));
    if (!std::isfinite(value)) fail(fmt::format("{} is not a finite number", quoted(token)));
    return value;
  }

  void read_vertices() {
    const std::size_t fixed = 3 + (layout_.normals ? 3 : 0) + (layout_.texcoords ? 2 : 0);
    mesh_.positions.reserve(vertex_count_);
    if (layout_.normals) mesh_.normals.reserve(vertex_count_);
    if (layout_.texcoords) mesh_.texcoords.reserve(vertex_count_);
    for (std::size_t vertex = 0; vertex < vertex_count_; ++vertex) {
      if (!next_line()) fail_truncated("vertices", vertex, vertex_count_);
      const std::size_t count = tokens_.size();
      const std::size_t colour = count - std::min(count, fixed);
      if (count < fixed + (layout_.colours ? 3 : 0) || colour > (layout_.colours ? 4 : 0))
        fail(fmt::format("vertex {} has {} numbers; expected {}", vertex, count, layout_text()));
      float values[12];
      for (std::size_t i = 0; i < count; ++i) values[i] = number(tokens_[i]);
      mesh_.positions.push_back({values[0], values[1], values[2]});
      std::size_t at = 3;
      if (layout_.normals) {
        mesh_.normals.push_back({values[3], values[4], values[5]});
        at = 6;
      }
      if (layout_.colours) {
        vertex_colours_.add_rgba(vertex, &tokens_[at], colour, &values[at]);
        at += colour;
      }
      if (layout_.texcoords) mesh_.texcoords.push_back({values[at], values[at + 1]});
    }
  }

  // ---- faces

  std::uint32_t vertex_index(std::size_t face, std::size_t corner) const {
    const std::string_view token = tokens_[1 + corner];
    std::uint64_t index = 0;
    if (!parse_count(token, index))
      fail(fmt::format("face {}, corner {}: {} is not a vertex index", face, corner, quoted(token)));
    if (index >= vertex_count_)
      fail(fmt::format("face {}, corner {}: vertex index {} is out of range: there are {} vertices", face, corner,
                       index, vertex_count_));
    return std::uint32_t(index);
  }

  void read_faces() {
    mesh_.indices.reserve(3 * face_count_);
    for (std::size_t face = 0; face < face_count_; ++face) {
      if (!next_line()) fail_truncated("faces", face, face_count_);
      std::uint64_t corners = 0;
      if (!parse_count(tokens_[0], corners))
        fail(fmt::format("face {}: the corner count {} is not a non-negative integer", face, quoted(tokens_[0])));
      if (corners < 3) fail(fmt::format("face {} has {} corners; a face needs at least 3", face, corners));
      if (corners > tokens_.size() - 1)
        fail(fmt::format("face {} declares {} corners but lists {} numbers after the count", face, corners,
                         tokens_.size() - 1));
      const std::size_t corner_count = std::size_t(corners);
      const std::size_t first_corner = mesh_.indices.size();
      for (std::size_t corner = 0; corner < corner_count; ++corner) mesh_.indices.push_back(vertex_index(face, corner));
      if (corner_count != 3 && mesh_.face_offsets.empty()) {
        for (std::size_t earlier = 0; earlier <= face; ++earlier)
          mesh_.face_offsets.push_back(std::uint32_t(3 * earlier));
      }
      if (!mesh_.face_offsets.empty()) mesh_.face_offsets.push_back(std::uint32_t(first_corner + corner_count));
      read_face_colour(face, 1 + corner_count);
    }
  }

  void read_face_colour(std::size_t face, std::size_t first) {
    const std::size_t count = tokens_.size() - first;
    if (count == 0) return;
    if (count == 1) {
      std::uint64_t index = 0;
      if (!parse_count(tokens_[first], index) || index > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
        fail(fmt::format("face {}: the colormap index {} is not a non-negative integer", face, quoted(tokens_[first])));
      face_colours_.add_colormap_index(face, double(index));
      return;
    }
    if (count != 3 && count != 4)
      fail(fmt::format(
          "face {} has {} numbers after its corners; a face colour is 1 (colormap index), 3 or 4 (r g b [a])", face,
          count));
    float values[4];
    for (std::size_t i = 0; i < count; ++i) values[i] = number(tokens_[first + i]);
    face_colours_.add_rgba(face, &tokens_[first], count, values);
  }

  // ---- the parallel path

  // The vertex and face lines after the header, parsed in `chunk_count` pieces on all threads,
  // into mesh_. Declines (false, mesh_ untouched: the sequential reader then reads from the
  // same place, and names the line of any error) on colours, face colours, any error, and
  // data lines that do not add up to the declared counts.
  bool read_data_in_chunks(std::size_t chunk_count) {
    const std::string_view data = bytes_.substr(position_);
    std::vector<OffChunk> chunks;
    for (const std::string_view piece : io::cut_at_lines(data, chunk_count)) chunks.emplace_back().bytes = piece;
    if (chunks.empty()) chunks.push_back({});  // no data lines: still one chunk, to count the faces (none)
    tbb::parallel_for(std::size_t(0), chunks.size(),
                      [&](std::size_t k) { chunks[k].data_lines = count_data_lines(chunks[k].bytes); });
    std::size_t lines = 0;
    for (OffChunk& chunk : chunks) chunk.first_line = lines, lines += chunk.data_lines;
    if (lines != vertex_count_ + face_count_) return false;
    tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t k) { count_corners(chunks[k]); });
    std::size_t corners = 0;
    for (OffChunk& chunk : chunks) {
      if (!chunk.ok) return false;
      chunk.first_corner = corners, corners += chunk.corners;
    }
    if (corners >= std::numeric_limits<std::uint32_t>::max()) return false;
    Mesh mesh;
    mesh.positions.resize(vertex_count_);
    if (layout_.normals) mesh.normals.resize(vertex_count_);
    if (layout_.texcoords) mesh.texcoords.resize(vertex_count_);
    mesh.indices.resize(corners);
    if (corners != 3 * face_count_) mesh.face_offsets.assign(face_count_ + 1, 0);
    tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t k) { parse_chunk(chunks[k], mesh); });
    if (!std::all_of(chunks.begin(), chunks.end(), [](const OffChunk& chunk) { return chunk.ok; })) return false;
    for (const OffChunk& chunk : chunks)  // only chunks before the first data line have any
      for (std::string_view comment : chunk.comments) keep_comment(comment);
    mesh.comments = std::move(mesh_.comments);
    mesh_ = std::move(mesh);
    return true;
  }

  struct OffChunk {
    std::string_view bytes;
    std::size_t data_lines = 0, first_line = 0;  // lines holding data: in it, and before it
    std::size_t corners = 0, first_corner = 0;   // of its face lines
    bool ok = true;
    std::vector<std::string_view> comments;  // comment-only lines before the first data line
  };

  // Calls visit(line without its comment) for every line of `bytes` that holds data.
  template <typename Visit>
  static void for_each_data_line(std::string_view bytes, const Visit& visit) {
    io::for_each_line(bytes, [&](std::string_view line) {
      line = line.substr(0, line.find('#'));
      if (std::any_of(line.begin(), line.end(), [](char c) { return !is_blank(c); })) visit(line);
    });
  }

  static std::size_t count_data_lines(std::string_view bytes) {
    std::size_t lines = 0;
    for_each_data_line(bytes, [&](std::string_view) { ++lines; });
    return lines;
  }

  // The corners its face lines declare (the first number of each).
  void count_corners(OffChunk& chunk) const {
    std::size_t line = chunk.first_line;
    for_each_data_line(chunk.bytes, [&](std::string_view text) {
      if (line++ < vertex_count_) return;
      std::uint64_t corners = 0;
      std::size_t at = 0;
      while (is_blank(text[at])) ++at;
      const std::size_t end = std::min(text.find_first_of(" \t\r\v\f", at), text.size());
      if (!parse_count(text.substr(at, end - at), corners) || corners < 3 || corners > text.size())
        chunk.ok = false;
      else
        chunk.corners += std::size_t(corners);
    });
  }

  // The second pass; any problem clears chunk.ok.
  void parse_chunk(OffChunk& chunk, Mesh& mesh) const {
    const std::size_t fixed = 3 + (layout_.normals ? 3 : 0) + (layout_.texcoords ? 2 : 0);
    std::size_t line = chunk.first_line, corner = chunk.first_corner;
    bool data_seen = false;
    std::vector<std::string_view> tokens;
    auto number = [&](std::string_view token, float& value) {
      if (!parse_float(token, value) || !std::isfinite(value)) chunk.ok = false;
    };
    io::for_each_line(chunk.bytes, [&](std::string_view full) {
      if (!chunk.ok) return;
      const std::size_t hash = full.find('#');
      tokens.clear();
      split_into(full.substr(0, hash), tokens);
      if (tokens.empty()) {
        if (hash != std::string_view::npos && !data_seen && chunk.first_line == 0)
          chunk.comments.push_back(full.substr(hash + 1));
        return;
      }
      data_seen = true;
      const std::size_t element = line++;
      if (element < vertex_count_) {
        if (tokens.size() != fixed) {
          chunk.ok = false;
          return;
        }
        float values[8];
        for (std::size_t i = 0; i < fixed; ++i) number(tokens[i], values[i]);
        mesh.positions[element] = {values[0], values[1], values[2]};
        if (layout_.normals) mesh.normals[element] = {values[3], values[4], values[5]};
        if (layout_.texcoords) mesh.texcoords[element] = {values[fixed - 2], values[fixed - 1]};
        return;
      }
      const std::size_t face = element - vertex_count_;
      std::uint64_t corners = 0;
      if (!parse_count(tokens[0], corners) || corners + 1 != tokens.size() ||
          corner + corners > chunk.first_corner + chunk.corners) {  // face colours, or an error
        chunk.ok = false;
        return;
      }
      for (std::size_t k = 1; k < tokens.size(); ++k) {
        std::uint64_t index = 0;
        if (!parse_count(tokens[k], index) || index >= vertex_count_) chunk.ok = false;
        mesh.indices[corner++] = std::uint32_t(index);
      }
      if (!mesh.face_offsets.empty()) mesh.face_offsets[face + 1] = std::uint32_t(corner);
    });
    if (corner != chunk.first_corner + chunk.corners) chunk.ok = false;
  }

  static void split_into(std::string_view line, std::vector<std::string_view>& tokens) {
    std::size_t at = 0;
    for (;;) {
      while (at < line.size() && is_blank(line[at])) ++at;
      if (at == line.size()) return;
      const std::size_t begin = at;
      while (at < line.size() && !is_blank(line[at])) ++at;
      tokens.push_back(line.substr(begin, at - begin));
    }
  }

  std::string_view bytes_;
  const std::string& name_;
  Mesh mesh_;
  Layout layout_;
  std::size_t position_ = 0;
  std::size_t line_ = 0;
  std::size_t counts_line_ = 0;
  bool in_header_ = true;
  bool before_data_ = true;
  std::vector<std::string_view> tokens_;
  std::size_t next_token_ = 0;
  std::size_t vertex_count_ = 0, face_count_ = 0;
  ColourColumns vertex_colours_, face_colours_;
};

// ---------------------------------------------------------------------------------------------
// The writer: [ST][C][N]OFF for what the mesh has per vertex, header comments, counts, vertices,
// faces with their colours. Floats are the shortest text that reads back as the same float.

[[noreturn]] void fail_write(const std::string& what) { throw Error("cannot write OFF: " + what); }

const Property* find_property(const std::vector<Property>& properties, std::string_view name, std::size_t count) {
  for (const Property& property : properties)
    if (property.name == name && !property.is_list && property.values.size() == count) return &property;
  return nullptr;
}

// The colour channels of one element kind that OFF can store: r g b [a], or a colormap index.
struct Colours {
  const Property* channels[4] = {nullptr, nullptr, nullptr, nullptr};
  std::size_t count = 0;  // 0, 3 or 4
  const Property* colormap_index = nullptr;
};

Colours find_colours(const std::vector<Property>& properties, std::size_t elements) {
  Colours colours;
  const char* names[4] = {"red", "green", "blue", "alpha"};
  for (std::size_t c = 0; c < 4; ++c) colours.channels[c] = find_property(properties, names[c], elements);
  if (colours.channels[0] && colours.channels[1] && colours.channels[2]) colours.count = colours.channels[3] ? 4 : 3;
  if (colours.count == 0) colours.colormap_index = find_property(properties, "color_index", elements);
  return colours;
}

bool is_integer_type(ScalarType type) { return type != ScalarType::Float32 && type != ScalarType::Float64; }

// Integer-typed channels as integers; real ones always with a '.' or exponent, so that reading
// the file back does not take all-whole float colours for 0..255 integers.
void write_colour_value(io::Writer& out, const Property& property, std::size_t element) {
  const double value = property.values[element];
  if (is_integer_type(property.type)) {
    out.print(" {}", static_cast<long long>(value));
    return;
  }
  const std::string text =
      property.type == ScalarType::Float32 ? fmt::format("{}", float(value)) : fmt::format("{}", value);
  out.print(" {}{}", text, text.find_first_of(".en") == std::string::npos ? ".0" : "");
}

void write_colours(io::Writer& out, const Colours& colours, std::size_t element) {
  for (std::size_t c = 0; c < colours.count; ++c) write_colour_value(out, *colours.channels[c], element);
  // A face without a colormap index (-1) is written without one, which reads back as -1.
  if (colours.colormap_index && colours.colormap_index->values[element] >= 0)
    out.print(" {}", static_cast<long long>(colours.colormap_index->values[element]));
}

void check_writable(const Mesh& mesh) {
  const std::size_t corners = mesh.indices.size();
  if (mesh.face_offsets.empty() ? corners % 3 != 0
                                : mesh.face_offsets.front() != 0 || mesh.face_offsets.back() != corners ||
                                      !std::is_sorted(mesh.face_offsets.begin(), mesh.face_offsets.end()))
    fail_write("face_offsets do not match indices");
  for (std::uint32_t index : mesh.indices)
    if (index >= mesh.positions.size()) fail_write(fmt::format("vertex index {} is out of range", index));
}

void write_space_number(io::Writer& out, float value) {
  out.write(" ");
  out.number(value);
}

}  // namespace

Mesh read_off(std::string_view bytes, const std::string& name) {
  if (const std::size_t chunks = io::parallel_chunks_for(bytes.size()))
    if (std::optional<Mesh> mesh = io::read_off_in_chunks(bytes, name, chunks)) return std::move(*mesh);
  return OffReader(bytes, name).read();
}

namespace io {

std::optional<Mesh> read_off_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks) {
  try {
    return OffReader(bytes, name).read_in_chunks(std::max<std::size_t>(1, chunks));
  } catch (const Error&) {
    return std::nullopt;  // a header error: the sequential reader reports it
  }
}

}  // namespace io

namespace io {

void write_off(Writer& file, const Mesh& mesh) {
  check_writable(mesh);
  const std::size_t vertex_count = mesh.vertex_count();
  const MeshView view = mesh.view();
  const bool texcoords =
      mesh.texcoord_indices.empty() && !mesh.texcoords.empty() && mesh.texcoords.size() == vertex_count;
  const bool normals = mesh.has_per_vertex_normals();
  const Colours vertex_colours = find_colours(mesh.vertex_properties, vertex_count);
  const Colours face_colours = find_colours(mesh.face_properties, view.face_count());

  file.print("{}{}{}OFF\n", texcoords ? "ST" : "", vertex_colours.count ? "C" : "", normals ? "N" : "");
  for (const std::string& comment : mesh.comments) {
    std::string line = comment;
    std::replace(line.begin(), line.end(), '\n', ' ');
    file.print("#{}{}\n", line.empty() ? "" : " ", line);
  }
  file.print("{} {} 0\n", vertex_count, view.face_count());

  io::write_items(file, vertex_count, [&](io::Writer& out, std::size_t vertex) {
    const Vec3& p = mesh.positions[vertex];
    out.vector(p);
    if (normals) {
      out.put(' ');
      out.vector(mesh.normals[vertex]);
    }
    if (vertex_colours.count) write_colours(out, vertex_colours, vertex);
    if (texcoords) {
      write_space_number(out, mesh.texcoords[vertex].x);
      write_space_number(out, mesh.texcoords[vertex].y);
    }
    out.write("\n");
  });

  io::write_items(file, view.face_count(), [&](io::Writer& out, std::size_t face) {
    out.integer(std::int64_t(view.face_size(face)));
    for (std::size_t corner = view.face_begin(face); corner < view.face_end(face); ++corner) {
      out.write(" ");
      out.integer(mesh.indices[corner]);
    }
    write_colours(out, face_colours, face);
    out.write("\n");
  });
}

}  // namespace io
}  // namespace nk

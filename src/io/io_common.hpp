// Shared plumbing of the format readers and writers (internal to src/io).
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/compile.h>
#include <fmt/format.h>

#include "normalkit/error.hpp"
#include "normalkit/io.hpp"

namespace nk::io {

// The whole file in memory; nk::Error "FILE: cannot open: reason" on failure.
std::string read_file(const std::filesystem::path& path);

// A file's bytes, memory-mapped read-only (no copy: a 1 GB PLY costs no 1 GB buffer, and pages
// are read as the parser reaches them); read into memory instead when mapping is impossible
// (pipes, empty files).
class FileBytes {
 public:
  explicit FileBytes(const std::filesystem::path& path);
  ~FileBytes();
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  std::string_view bytes() const { return view_; }

 private:
  void* mapping_ = nullptr;
  std::size_t mapped_size_ = 0;
  std::string copy_;
  std::string_view view_;
};

// "FILE:LINE: what" for text formats, "FILE: byte N: what" for binary ones.
[[noreturn]] void fail_at_line(const std::string& name, std::size_t line, const std::string& what);
[[noreturn]] void fail_at_byte(const std::string& name, std::size_t byte, const std::string& what);
[[noreturn]] void fail(const std::string& name, const std::string& what);

// Buffered output to a FILE*, for writers that emit millions of numbers; or, constructed
// without a file, text collected in memory (what write_items formats each chunk into).
class Writer {
 public:
  explicit Writer(std::FILE* file) : file_(file) { buffer_.reserve(capacity); }
  Writer() = default;
  ~Writer() { flush(); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // A block of at least `capacity` bytes goes to the file as it is, after what is buffered:
  // appended, a glTF's 124 MB binary chunk was first copied into as much fresh memory.
  void write(std::string_view text) {
    if (file_ && text.size() >= capacity) {
      flush();
      if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) failed_ = true;
      return;
    }
    buffer_.append(text);
    if (buffer_.size() >= capacity) flush();
  }
  void write_bytes(const void* data, std::size_t size) {
    write(std::string_view(static_cast<const char*>(data), size));
  }
  template <typename... Args>
  void print(fmt::format_string<Args...> format, Args&&... args) {
    fmt::format_to(std::back_inserter(buffer_), format, std::forward<Args>(args)...);
    if (buffer_.size() >= capacity) flush();
  }
  // Shortest decimal that reads back as the same float (fmt's default for float), formatted
  // by a compiled format into a local array: through a back_inserter and the runtime format
  // string it cost twice as much.
  void number(float value) {
    char text[32];  // the longest float, "-1.17549435e-38", has 15 characters
    const char* end = fmt::format_to(text, FMT_COMPILE("{}"), value);
    buffer_.append(text, std::size_t(end - text));
  }
  // x, y and z as number() writes them, separated by single spaces (no space before or after):
  // the coordinate triple of every text format's vertex, normal and facet lines.
  void vector(const Vec3& v) {
    number(v.x);
    put(' ');
    number(v.y);
    put(' ');
    number(v.z);
  }
  // One character (a separator), without the call a one-byte append makes.
  void put(char c) { buffer_.push_back(c); }
  // An integer in decimal, by std::to_chars into a local array: through print's runtime format
  // string an ascii PLY's face lines took three times as long.
  void integer(std::int64_t value) {
    char text[24];  // the longest int64, "-9223372036854775808", has 20 characters
    const char* end = std::to_chars(text, text + sizeof text, value).ptr;
    buffer_.append(text, std::size_t(end - text));
  }
  // To the file: written out once the buffer holds `capacity` bytes. In memory: nothing.
  void flush();
  bool failed() const { return failed_; }
  // In memory: the text so far, and starting again (keeping the capacity).
  std::string_view text() const { return buffer_; }
  void clear() { buffer_.clear(); }

 private:
  static constexpr std::size_t capacity = 1 << 20;
  std::FILE* file_ = nullptr;
  std::string buffer_;
  bool failed_ = false;
};

// How many chunks a text reader should cut `bytes` of input into: 8 per thread for files of
// 16 MB and more when there is more than one thread, else 0 (read it on one thread: cutting
// up a smaller file does not pay).
std::size_t parallel_chunks_for(std::size_t bytes);

// `text` cut into about `count` pieces of similar size, each ending at a line end (the last at
// the end of `text`), for parsing in parallel. No pieces for empty text.
std::vector<std::string_view> cut_at_lines(std::string_view text, std::size_t count);

// Calls visit(line) for every line of `text`, without its '\n' and a '\r' before it.
template <typename Visit>
void for_each_line(std::string_view text, const Visit& visit) {
  while (!text.empty()) {
    const void* newline = std::memchr(text.data(), '\n', text.size());
    const std::size_t length = newline ? std::size_t(static_cast<const char*>(newline) - text.data()) : text.size();
    std::string_view line = text.substr(0, length);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    visit(line);
    text.remove_prefix(std::min(text.size(), length + 1));
  }
}

// Writes item(w, i) for i in [0, count) to `out`, in order. Large counts are formatted in
// parallel, chunk by chunk, into in-memory Writers and written in order as they are done
// (tbb::parallel_pipeline, at most two chunks per thread in flight: a few MB, whatever the
// mesh), so the text is byte for byte what one thread would write. `item` must only format.
void write_items(Writer& out, std::size_t count, const std::function<void(Writer&, std::size_t)>& item);

// Writes through `emit` into a temporary file beside `path`, then renames it over `path`.
// On any failure (exception from emit, short write) the temporary is removed and nk::Error
// thrown; an existing file at `path` is left untouched.
void write_atomically(const std::filesystem::path& path, const std::function<void(Writer&)>& emit);

// The parallel OBJ read (obj.cpp) in `chunks` pieces: the mesh the sequential reader would
// give, or nothing when the file is not for this path or has an error (read_obj then reads it
// sequentially, which names the line). read_obj uses it for large files; tests call it.
std::optional<Mesh> read_obj_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks);

// The parallel OFF read (off.cpp): the header as usual, the vertex and face lines in `chunks`
// pieces; the sequential reader's mesh, or nothing when the file is not for this path (colours)
// or has an error. read_off uses it for large files; tests call it.
std::optional<Mesh> read_off_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks);

// The parallel read of an ascii PLY body (ply.cpp): the header as usual, the body in `chunks`
// pieces cut at line ends, on the guess that each line holds one element instance; the
// sequential reader's mesh, or nothing when the file is binary, the guess fails (a blank line
// or an instance split over lines inside the body) or it has an error. read_ply uses it for
// large bodies; tests call it.
std::optional<Mesh> read_ply_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks);

// The parallel read of an ascii STL (stl.cpp): the "solid" line as usual, the facets in `chunks`
// pieces cut at line ends, each piece's run starting at its first line that begins with "facet";
// the sequential reader's mesh, or nothing when the file is binary, not an STL file or has an
// error. read_stl uses it for large files; tests call it.
std::optional<Mesh> read_stl_in_chunks(std::string_view bytes, const std::string& name, std::size_t chunks,
                                       const ReadOptions& options = {});

// Per-format entry points used by read_mesh / write_mesh.
void write_obj(Writer& out, const Mesh& mesh, const std::filesystem::path& path);
void write_ply(Writer& out, const Mesh& mesh, const WriteOptions& options);
void write_stl(Writer& out, const Mesh& mesh, const WriteOptions& options);
void write_off(Writer& out, const Mesh& mesh);
// .glb (binary = true) or .gltf; writes its files through write_atomically (gltf_write.cpp).
void write_gltf(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options, bool binary);

}  // namespace nk::io

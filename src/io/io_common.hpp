// Shared plumbing of the format readers and writers (internal to src/io).
#pragma once

#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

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

// Buffered output to a FILE*, for writers that emit millions of numbers.
class Writer {
 public:
  explicit Writer(std::FILE* file) : file_(file) { buffer_.reserve(capacity); }
  ~Writer() { flush(); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void write(std::string_view text) {
    buffer_.append(text);
    if (buffer_.size() >= capacity) flush();
  }
  void write_bytes(const void* data, std::size_t size) { write(std::string_view(static_cast<const char*>(data), size)); }
  template <typename... Args>
  void print(fmt::format_string<Args...> format, Args&&... args) {
    fmt::format_to(std::back_inserter(buffer_), format, std::forward<Args>(args)...);
    if (buffer_.size() >= capacity) flush();
  }
  // Shortest decimal that reads back as the same float (fmt's default for float).
  void number(float value) { fmt::format_to(std::back_inserter(buffer_), "{}", value); }
  void flush();
  bool failed() const { return failed_; }

 private:
  static constexpr std::size_t capacity = 1 << 20;
  std::FILE* file_;
  std::string buffer_;
  bool failed_ = false;
};

// Writes through `emit` into a temporary file beside `path`, then renames it over `path`.
// On any failure (exception from emit, short write) the temporary is removed and nk::Error
// thrown; an existing file at `path` is left untouched.
void write_atomically(const std::filesystem::path& path, const std::function<void(Writer&)>& emit);

// Per-format entry points used by read_mesh / write_mesh.
void write_obj(Writer& out, const Mesh& mesh, const std::filesystem::path& path);
void write_ply(Writer& out, const Mesh& mesh, const WriteOptions& options);
void write_stl(Writer& out, const Mesh& mesh, const WriteOptions& options);
void write_off(Writer& out, const Mesh& mesh);
// .glb (binary = true) or .gltf; writes its files through write_atomically (gltf_write.cpp).
void write_gltf(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options, bool binary);

}  // namespace nk::io

// File plumbing shared by every format: whole-file reads, located errors, atomic writes.
#include "io_common.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <vector>

#include <tbb/parallel_pipeline.h>

#include "normalkit/threads.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace nk::io {

std::string read_file(const std::filesystem::path& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) fail(path.string(), fmt::format("cannot open: {}", std::strerror(errno)));
  std::string bytes;
  char chunk[1 << 16];
  std::size_t got = 0;
  while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0) bytes.append(chunk, got);
  const bool bad = std::ferror(file);
  std::fclose(file);
  if (bad) fail(path.string(), "read error");
  return bytes;
}

FileBytes::FileBytes(const std::filesystem::path& path) {
  const int descriptor = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (descriptor < 0) fail(path.string(), fmt::format("cannot open: {}", std::strerror(errno)));
  struct stat status {};
  if (::fstat(descriptor, &status) == 0 && S_ISREG(status.st_mode) && status.st_size > 0) {
    void* mapping = ::mmap(nullptr, std::size_t(status.st_size), PROT_READ, MAP_PRIVATE, descriptor, 0);
    if (mapping != MAP_FAILED) {
      ::madvise(mapping, std::size_t(status.st_size), MADV_SEQUENTIAL);
      mapping_ = mapping;
      mapped_size_ = std::size_t(status.st_size);
      view_ = std::string_view(static_cast<const char*>(mapping), mapped_size_);
      ::close(descriptor);
      return;
    }
  }
  if (S_ISDIR(status.st_mode)) {
    ::close(descriptor);
    fail(path.string(), "cannot read: is a directory");
  }
  ::close(descriptor);
  copy_ = read_file(path);
  view_ = copy_;
}

FileBytes::~FileBytes() {
  if (mapping_) ::munmap(mapping_, mapped_size_);
}

void fail_at_line(const std::string& name, std::size_t line, const std::string& what) {
  throw Error(fmt::format("{}:{}: {}", name, line, what));
}
void fail_at_byte(const std::string& name, std::size_t byte, const std::string& what) {
  throw Error(fmt::format("{}: byte {}: {}", name, byte, what));
}
void fail(const std::string& name, const std::string& what) { throw Error(fmt::format("{}: {}", name, what)); }

void Writer::flush() {
  if (buffer_.empty() || !file_) return;
  if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) failed_ = true;
  buffer_.clear();
}

std::size_t parallel_chunks_for(std::size_t bytes) {
  constexpr std::size_t parallel_bytes = std::size_t(16) << 20;
  const std::size_t threads = thread_count();
  return bytes >= parallel_bytes && threads > 1 ? 8 * threads : 0;
}

std::vector<std::string_view> cut_at_lines(std::string_view text, std::size_t count) {
  std::vector<std::string_view> pieces;
  for (std::size_t begin = 0, k = 1; begin < text.size(); ++k) {
    const std::size_t target = k >= count ? text.size() : std::max(begin, text.size() * k / count);
    const std::size_t newline = text.find('\n', target);
    const std::size_t end = newline == std::string_view::npos ? text.size() : newline + 1;
    pieces.push_back(text.substr(begin, end - begin));
    begin = end;
  }
  return pieces;
}

void write_items(Writer& out, std::size_t count, const std::function<void(Writer&, std::size_t)>& item) {
  // Items per chunk: a vertex or face line is 20-60 bytes, so a chunk is ~0.5-1 MB of text.
  constexpr std::size_t chunk_items = std::size_t(1) << 14;
  if (count < 4 * chunk_items) {
    for (std::size_t i = 0; i < count; ++i) item(out, i);
    return;
  }
  // Chunks carry no ownership: when an item throws, the pipeline is cancelled without
  // destroying the chunks in flight, so their buffers live here. Chunk k uses buffer
  // k % tokens: chunks leave the last (in-order) stage in order, so with at most `tokens` in
  // flight, chunk k is written before chunk k + tokens starts.
  const std::size_t threads = thread_count();
  const std::size_t tokens = 2 * threads;
  std::vector<Writer> buffers(tokens);
  struct Chunk {
    std::size_t first = 0, end = 0, buffer = 0;
  };
  std::size_t next = 0, issued = 0;
  tbb::parallel_pipeline(
      tokens, tbb::make_filter<void, Chunk>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& control) {
                if (next == count) {
                  control.stop();
                  return Chunk{};
                }
                const Chunk chunk{next, std::min(count, next + chunk_items), issued++ % tokens};
                next = chunk.end;
                return chunk;
              }) & tbb::make_filter<Chunk, Chunk>(tbb::filter_mode::parallel, [&](Chunk chunk) {
                Writer& text = buffers[chunk.buffer];
                text.clear();
                for (std::size_t i = chunk.first; i < chunk.end; ++i) item(text, i);
                return chunk;
              }) & tbb::make_filter<Chunk, void>(tbb::filter_mode::serial_in_order, [&](const Chunk& chunk) {
                out.write(buffers[chunk.buffer].text());
              }));
}

void write_atomically(const std::filesystem::path& path, const std::function<void(Writer&)>& emit) {
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::random_device random;
  const std::filesystem::path temporary = folder / fmt::format(".{}.tmp-{:08x}", path.filename().string(), random());
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (!file) fail(path.string(), fmt::format("cannot write: {}", std::strerror(errno)));
  bool ok = false;
  try {
    {
      Writer writer(file);
      emit(writer);
      writer.flush();
      ok = !writer.failed();
    }
    ok = (std::fclose(file) == 0) && ok;
    file = nullptr;
  } catch (...) {
    if (file) std::fclose(file);
    std::filesystem::remove(temporary);
    throw;
  }
  if (!ok) {
    std::filesystem::remove(temporary);
    fail(path.string(), "write failed (disk full?)");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary);
    fail(path.string(), fmt::format("cannot rename temporary file into place: {}", error.message()));
  }
}

}  // namespace nk::io

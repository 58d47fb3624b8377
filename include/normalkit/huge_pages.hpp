// Memory for large arrays, backed by transparent huge pages where the system offers them.
//
// Why: the first touch of every fresh 4 KiB page is a page fault. On the virtual machines this
// project is measured on a fault costs about 11 us, so filling a fresh 136 MB array costs
// 385 ms in faults alone against 12 ms when the same memory is asked for as 2 MiB huge pages
// (Linux transparent huge pages, THP, in its common "madvise" mode: only memory marked with
// madvise(MADV_HUGEPAGE) gets them). Topology::build, which allocates several arrays the size of
// the index buffer, was dominated by those faults (docs/normals.md, Memory).
//
// allocate_large(bytes) returns memory from malloc's family (release it with release_large, which
// is std::free); blocks of at least large_allocation_bytes are 2 MiB aligned and marked for huge
// pages. Elsewhere, or when the kernel declines, it is ordinary memory. HugePageAllocator<T>
// wraps it for containers; LargeBuffer<T> is an uninitialised array of it for scratch space that
// is filled in parallel (a vector would zero it first, on one thread).
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>

namespace nk {

inline constexpr std::size_t large_allocation_bytes = std::size_t(4) << 20;

// nullptr when out of memory.
void* allocate_large(std::size_t bytes) noexcept;

template <typename T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    void* p = allocate_large(n * sizeof(T));
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept;

  template <typename U>
  friend bool operator==(const HugePageAllocator&, const HugePageAllocator<U>&) noexcept {
    return true;
  }
};

void release_large(void* p) noexcept;

// HugePageAllocator whose containers leave the elements that resize(n) adds default-initialised,
// i.e. uninitialised for integers and floats: for arrays filled completely right after, often in
// parallel. Zeroing them first would be a sequential pass that also takes every page fault of
// the fresh memory on one thread.
template <typename T>
struct FillLaterAllocator : HugePageAllocator<T> {
  template <typename U>
  struct rebind {
    using other = FillLaterAllocator<U>;
  };
  FillLaterAllocator() = default;
  template <typename U>
  FillLaterAllocator(const FillLaterAllocator<U>&) noexcept {}

  template <typename U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <typename T>
void HugePageAllocator<T>::deallocate(T* p, std::size_t) noexcept {
  release_large(p);
}

// Scratch memory that is kept for reuse. Each call of the library's one-shot functions
// allocates its scratch afresh (vertex normals, sums, flags: tens of MB on a 5 M-triangle mesh),
// and what the allocator hands back for it varies: memory already touched as 4 KiB pages (which
// the huge-page advice does not convert), or fresh pages the kernel must zero. On this
// project's VM that made the same corner-normal call take 54 or 82 ms depending on what the
// process had allocated before (docs/normals.md, Memory). So scratch of at least
// large_allocation_bytes returns to a pool on release and is handed out again for a request of
// between half its size and its size, already on huge pages and faulted in. The pool holds at
// most scratch_pool_bytes (the oldest blocks are freed first) until release_scratch_memory(),
// which a program calls when it is done computing (the CLI does, before writing its output).
inline constexpr std::size_t scratch_pool_bytes = std::size_t(512) << 20;

// At least `bytes` of scratch, nullptr when out of memory; block_bytes is set to the size of the
// block, which release_scratch takes back.
void* acquire_scratch(std::size_t bytes, std::size_t& block_bytes) noexcept;
// acquire_scratch with the first `bytes` zero; zero_bytes is set to how many leading bytes of the
// block are zero (at least `bytes`). A pooled block that was released with its zero bytes
// declared (below) is handed out without clearing what is known to be zero.
void* acquire_zeroed_scratch(std::size_t bytes, std::size_t& block_bytes, std::size_t& zero_bytes) noexcept;
// Takes a block back; zero_bytes: how many of its leading bytes the owner guarantees are zero.
void release_scratch(void* p, std::size_t block_bytes, std::size_t zero_bytes = 0) noexcept;
// Frees the scratch the pool holds; the next calls allocate afresh.
void release_scratch_memory() noexcept;
// The bytes the pool holds now.
std::size_t scratch_memory_held() noexcept;
// Whether every block the pool holds is zero in the leading bytes it is declared zero in: the
// promise restored_zero makes, checked byte by byte (for tests).
bool scratch_zero_claims_hold() noexcept;

struct LargeRelease {
  std::size_t block_bytes = 0;
  std::size_t zero_bytes = 0;  // leading bytes known zero when the buffer was made (make_zeroed_buffer)
  bool zero_restored = false;  // set by restored_zero: they are zero again
  void operator()(void* p) const noexcept { release_scratch(p, block_bytes, zero_restored ? zero_bytes : 0); }
};

template <typename T>
using LargeBuffer = std::unique_ptr<T[], LargeRelease>;

// n uninitialised elements of an implicit-lifetime type (float, Vec3, ...) from the scratch
// pool; std::bad_alloc when out of memory.
template <typename T>
LargeBuffer<T> make_large_buffer(std::size_t n) {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);
  if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
  std::size_t block_bytes = 0;
  T* memory = static_cast<T*>(acquire_scratch(n * sizeof(T), block_bytes));  // before block_bytes is read
  LargeBuffer<T> buffer(memory, LargeRelease{block_bytes});
  if (!buffer) throw std::bad_alloc();
  return buffer;
}

// make_large_buffer with the n elements zero (all bits). An owner that leaves every element it
// wrote zero again (the record sums zero each record as they finish it: docs/normals.md) says so
// with restored_zero before the buffer goes, and the next zeroed buffer of the block is not
// cleared again: on a 5.2 M-triangle mesh that clearing was a pass over 42 MB per call.
template <typename T>
LargeBuffer<T> make_zeroed_buffer(std::size_t n) {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);
  if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
  std::size_t block_bytes = 0, zero_bytes = 0;
  T* memory = static_cast<T*>(acquire_zeroed_scratch(n * sizeof(T), block_bytes, zero_bytes));
  LargeBuffer<T> buffer(memory, LargeRelease{block_bytes, zero_bytes});
  if (!buffer) throw std::bad_alloc();
  return buffer;
}

// Declares that every byte of a make_zeroed_buffer buffer is zero again.
template <typename T>
void restored_zero(LargeBuffer<T>& buffer) noexcept {
  buffer.get_deleter().zero_restored = true;
}

}  // namespace nk

// See normalkit/huge_pages.hpp for why large arrays ask for transparent huge pages.
#include "normalkit/huge_pages.hpp"

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace nk {

void* allocate_large(std::size_t bytes) noexcept {
  if (bytes == 0) bytes = 1;
  if (bytes < large_allocation_bytes) return std::malloc(bytes);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::size_t huge_page = std::size_t(2) << 20;
  const std::size_t rounded = (bytes + huge_page - 1) / huge_page * huge_page;
  if (rounded < bytes) return nullptr;  // overflow
  void* p = std::aligned_alloc(huge_page, rounded);
  // Advice only: if the kernel has THP off, the memory is ordinary pages, which is still correct.
  if (p) (void)madvise(p, rounded, MADV_HUGEPAGE);
  return p;
#else
  return std::malloc(bytes);
#endif
}

void release_large(void* p) noexcept { std::free(p); }

namespace {

constexpr std::size_t huge_page_bytes = std::size_t(2) << 20;

// Blocks of at least large_allocation_bytes, with the size they were allocated for rounded up to
// whole huge pages (what allocate_large gave them).
struct Block {
  void* memory;
  std::size_t bytes;
};

struct ScratchPool {
  std::mutex mutex;
  std::vector<Block> blocks;
  std::size_t held = 0;

  // The smallest block of at least `bytes` and at most twice that, taken out; nullptr if none.
  void* take(std::size_t bytes) {
    std::lock_guard lock(mutex);
    auto best = blocks.end();
    for (auto b = blocks.begin(); b != blocks.end(); ++b)
      if (b->bytes >= bytes && b->bytes <= 2 * bytes && (best == blocks.end() || b->bytes < best->bytes)) best = b;
    if (best == blocks.end()) return nullptr;
    void* memory = best->memory;
    held -= best->bytes;
    blocks.erase(best);
    return memory;
  }

  // Keeps the block, freeing the oldest ones held while more than scratch_pool_bytes would be.
  void give(void* memory, std::size_t bytes) {
    std::vector<Block> evicted;
    {
      std::lock_guard lock(mutex);
      blocks.push_back({memory, bytes});
      held += bytes;
      while (held > scratch_pool_bytes) {
        evicted.push_back(blocks.front());
        held -= blocks.front().bytes;
        blocks.erase(blocks.begin());
      }
    }
    for (const Block& b : evicted) release_large(b.memory);
  }

  void clear() {
    std::vector<Block> freed;
    {
      std::lock_guard lock(mutex);
      freed.swap(blocks);
      held = 0;
    }
    for (const Block& b : freed) release_large(b.memory);
  }
};

// Never destroyed, so that buffers released by other static destructors still find it.
ScratchPool& pool() {
  static ScratchPool* const instance = new ScratchPool;
  return *instance;
}

std::size_t pooled_size(std::size_t bytes) { return (bytes + huge_page_bytes - 1) / huge_page_bytes * huge_page_bytes; }

}  // namespace

void* acquire_scratch(std::size_t bytes) noexcept {
  if (bytes < large_allocation_bytes) return allocate_large(bytes);
  const std::size_t rounded = pooled_size(bytes);
  if (rounded < bytes) return nullptr;  // overflow
  if (void* reused = pool().take(rounded)) return reused;
  return allocate_large(rounded);
}

void release_scratch(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (bytes < large_allocation_bytes) return release_large(p);
  pool().give(p, pooled_size(bytes));
}

void release_scratch_memory() noexcept { pool().clear(); }

std::size_t scratch_memory_held() noexcept {
  ScratchPool& p = pool();
  std::lock_guard lock(p.mutex);
  return p.held;
}

}  // namespace nk

// See normalkit/huge_pages.hpp for why large arrays ask for transparent huge pages.
#include "normalkit/huge_pages.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace nk {
namespace {

constexpr std::size_t huge_page_bytes = std::size_t(2) << 20;

// bytes rounded up to whole huge pages; less than bytes when that overflows.
std::size_t round_to_huge_pages(std::size_t bytes) {
  return (bytes + huge_page_bytes - 1) / huge_page_bytes * huge_page_bytes;
}

}  // namespace

void* allocate_large(std::size_t bytes) noexcept {
  if (bytes == 0) bytes = 1;
  if (bytes < large_allocation_bytes) return std::malloc(bytes);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const std::size_t rounded = round_to_huge_pages(bytes);
  if (rounded < bytes) return nullptr;  // overflow
  void* p = std::aligned_alloc(huge_page_bytes, rounded);
  // Advice only: if the kernel has THP off, the memory is ordinary pages, which is still correct.
  if (p) (void)madvise(p, rounded, MADV_HUGEPAGE);
  return p;
#else
  return std::malloc(bytes);
#endif
}

void release_large(void* p) noexcept { std::free(p); }

namespace {

// Blocks of at least large_allocation_bytes, with their size (what they were first allocated
// for, rounded up to whole huge pages) and how many of their leading bytes are known zero.
struct Block {
  void* memory;
  std::size_t bytes;
  std::size_t zero_bytes = 0;
};

struct ScratchPool {
  std::mutex mutex;
  std::vector<Block> blocks;
  std::size_t held = 0;

  // The smallest block of at least `bytes` and at most twice that, taken out; an empty Block
  // if none. Among those, one whose first `zero` bytes are zero first when zero > 0, else one
  // with no zero bytes first (so as not to spend a cleared block on a request that need not be).
  Block take(std::size_t bytes, std::size_t zero = 0) {
    std::lock_guard lock(mutex);
    const auto preferred = [zero](const Block& b) { return zero > 0 ? b.zero_bytes >= zero : b.zero_bytes == 0; };
    const auto better = [&](const Block& a, const Block& b) {
      return preferred(a) != preferred(b) ? preferred(a) : a.bytes < b.bytes;
    };
    auto best = blocks.end();
    for (auto b = blocks.begin(); b != blocks.end(); ++b)
      if (b->bytes >= bytes && b->bytes <= 2 * bytes && (best == blocks.end() || better(*b, *best))) best = b;
    if (best == blocks.end()) return {nullptr, 0};
    const Block taken = *best;
    held -= taken.bytes;
    blocks.erase(best);
    return taken;
  }

  // Keeps the block, freeing the oldest ones held while more than scratch_pool_bytes would be
  // (and the block itself if the list cannot grow).
  void give(void* memory, std::size_t bytes, std::size_t zero_bytes) {
    std::lock_guard lock(mutex);
    try {
      blocks.push_back({memory, bytes, zero_bytes});
    } catch (const std::bad_alloc&) {
      release_large(memory);
      return;
    }
    held += bytes;
    while (held > scratch_pool_bytes) {
      release_large(blocks.front().memory);
      held -= blocks.front().bytes;
      blocks.erase(blocks.begin());
    }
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

// A block of at least `bytes`: below large_allocation_bytes from allocate_large; else from the
// pool (ScratchPool::take with `zero`) or, when it has none that fits, whole fresh huge pages.
// Its memory is null on overflow or when out of memory.
Block acquire_block(std::size_t bytes, std::size_t zero) noexcept {
  if (bytes < large_allocation_bytes) return {allocate_large(bytes), bytes};
  const std::size_t rounded = round_to_huge_pages(bytes);
  if (rounded < bytes) return {nullptr, bytes};  // overflow
  const Block reused = pool().take(rounded, zero);
  if (reused.memory) return reused;
  return {allocate_large(rounded), rounded};
}

}  // namespace

void* acquire_scratch(std::size_t bytes, std::size_t& block_bytes) noexcept {
  const Block block = acquire_block(bytes, 0);
  block_bytes = block.bytes;
  return block.memory;
}

void* acquire_zeroed_scratch(std::size_t bytes, std::size_t& block_bytes, std::size_t& zero_bytes) noexcept {
  const Block block = acquire_block(bytes, bytes);
  block_bytes = block.bytes, zero_bytes = 0;
  if (!block.memory) return nullptr;
  if (block.zero_bytes < bytes)
    std::memset(static_cast<char*>(block.memory) + block.zero_bytes, 0, bytes - block.zero_bytes);
  zero_bytes = std::max(block.zero_bytes, bytes);
  return block.memory;
}

void release_scratch(void* p, std::size_t block_bytes, std::size_t zero_bytes) noexcept {
  if (!p) return;
  if (block_bytes < large_allocation_bytes) return release_large(p);
  pool().give(p, block_bytes, std::min(zero_bytes, block_bytes));
}

void release_scratch_memory() noexcept { pool().clear(); }

bool scratch_zero_claims_hold() noexcept {
  ScratchPool& p = pool();
  std::lock_guard lock(p.mutex);
  return std::all_of(p.blocks.begin(), p.blocks.end(), [](const Block& b) {
    const auto* bytes = static_cast<const unsigned char*>(b.memory);
    return std::all_of(bytes, bytes + b.zero_bytes, [](unsigned char c) { return c == 0; });
  });
}

std::size_t scratch_memory_held() noexcept {
  ScratchPool& p = pool();
  std::lock_guard lock(p.mutex);
  return p.held;
}

}  // namespace nk

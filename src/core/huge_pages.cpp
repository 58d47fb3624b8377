// See normalkit/huge_pages.hpp for why large arrays ask for transparent huge pages.
#include "normalkit/huge_pages.hpp"

#include <cstdlib>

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

}  // namespace nk

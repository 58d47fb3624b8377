// The CLI's global operator new: every allocation of 4 MiB or more (positions, indices, file
// buffers, output arrays) goes through nk::allocate_large, i.e. onto transparent huge pages.
//
// A whole `normalkit normals` run on a 5.2 M-triangle binary PLY spends about a third of its
// time in first-touch page faults of fresh 4 KiB pages on a VM (measured: 1.27 s, 0.83 s with
// huge pages; docs/benchmarks.md). The library cannot make that choice for the programs that
// link it; a program can, and this one does. Library users get the same effect by linking a
// file like this one, or with GLIBC_TUNABLES=glibc.malloc.hugetlb=1.
//
// Smaller blocks go straight to malloc. All memory comes from malloc's family and is released
// with free, so every variant of new and delete agrees. Not compiled into sanitizer builds,
// whose own operator new does the allocation checks.
#if !defined(NK_SANITIZE_BUILD)

#include <cstddef>
#include <new>

#include "normalkit/huge_pages.hpp"

void* operator new(std::size_t bytes) {
  void* p = nk::allocate_large(bytes);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t bytes) { return operator new(bytes); }
void* operator new(std::size_t bytes, const std::nothrow_t&) noexcept { return nk::allocate_large(bytes); }
void* operator new[](std::size_t bytes, const std::nothrow_t&) noexcept { return nk::allocate_large(bytes); }
void operator delete(void* p) noexcept { nk::release_large(p); }
void operator delete[](void* p) noexcept { nk::release_large(p); }
void operator delete(void* p, std::size_t) noexcept { nk::release_large(p); }
void operator delete[](void* p, std::size_t) noexcept { nk::release_large(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { nk::release_large(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { nk::release_large(p); }

#endif

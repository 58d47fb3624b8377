// nk::allocate_large and HugePageAllocator: usable memory of the asked size, 2 MiB aligned from
// large_allocation_bytes up, ordinary below; containers built on it behave like std::vector.
// The scratch pool behind make_large_buffer: a released block is handed out again for requests
// of half its size up to its size, small blocks bypass it, it frees its oldest blocks beyond
// scratch_pool_bytes, and release_scratch_memory empties it; zeroed buffers from it are zero, and
// a block declared zero again on release is not cleared twice.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "normalkit/huge_pages.hpp"
#include "normalkit/mesh.hpp"

namespace nk {
namespace {

TEST(HugePages, LargeBlocksAreHugePageAlignedAndUsable) {
  const std::size_t bytes = large_allocation_bytes + 12345;
  void* p = allocate_large(bytes);
  ASSERT_NE(p, nullptr);
#if defined(__linux__)
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % (std::uintptr_t(2) << 20), 0u);
#endif
  std::memset(p, 0xab, bytes);  // every byte is ours (ASan checks this in the sanitizer build)
  EXPECT_EQ(static_cast<unsigned char*>(p)[bytes - 1], 0xab);
  release_large(p);
}

TEST(HugePages, SmallBlocksAndZeroBytesWork) {
  void* small = allocate_large(100);
  void* zero = allocate_large(0);
  ASSERT_NE(small, nullptr);
  ASSERT_NE(zero, nullptr);
  std::memset(small, 1, 100);
  release_large(small);
  release_large(zero);
}

TEST(HugePages, AllocatorBacksAVector) {
  std::vector<std::uint32_t, HugePageAllocator<std::uint32_t>> v(3'000'000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::uint32_t(i);
  v.push_back(7);
  EXPECT_EQ(v[2'999'999], 2'999'999u);
  EXPECT_EQ(v.back(), 7u);
  const HugePageAllocator<float> other(v.get_allocator());
  EXPECT_TRUE(other == v.get_allocator());
}

// Default initialisation still runs a class type's constructor.
struct Marked {
  int value = 41;
};

TEST(HugePages, FillLaterAllocatorBehavesLikeAVectorWithoutZeroingWhatItAdds) {
  std::vector<std::uint32_t, FillLaterAllocator<std::uint32_t>> v;
  v.assign(3'000'000, 5u);  // explicit values are kept
  EXPECT_EQ(v[2'999'999], 5u);
  v.resize(3'000'010);  // added elements are the caller's to fill
  for (std::size_t i = 3'000'000; i < v.size(); ++i) v[i] = std::uint32_t(i);
  EXPECT_EQ(v.back(), 3'000'009u);
  v.resize(3'000'020, 9u);
  EXPECT_EQ(v.back(), 9u);
  const auto copy = v;
  EXPECT_EQ(copy, v);
  std::vector<Marked, FillLaterAllocator<Marked>> marked(4);
  EXPECT_EQ(marked[3].value, 41);  // class types still run their default constructor
  const HugePageAllocator<float> base(v.get_allocator());
  EXPECT_TRUE(base == v.get_allocator());
}

TEST(HugePages, ImpossibleSizesFailCleanly) {
  EXPECT_EQ(allocate_large(std::size_t(-1)), nullptr);
  HugePageAllocator<double> allocator;
  EXPECT_THROW((void)allocator.allocate(std::size_t(-1) / 4), std::bad_array_new_length);
}

TEST(HugePages, LargeBufferHoldsItsElementsAndRejectsOverflowingSizes) {
  const std::size_t n = large_allocation_bytes / sizeof(Vec3) + 7;
  const LargeBuffer<Vec3> buffer = make_large_buffer<Vec3>(n);
  for (std::size_t i = 0; i < n; ++i) buffer[i] = {float(i), 0, 0};
  EXPECT_EQ(buffer[n - 1].x, float(n - 1));
  EXPECT_THROW((void)make_large_buffer<Vec3>(std::size_t(-1) / 4), std::bad_array_new_length);
}

TEST(ScratchPool, AReleasedBlockServesRequestsFromHalfItsSizeToItsSize) {
  release_scratch_memory();
  constexpr std::size_t mb = std::size_t(1) << 20;
  float* first = nullptr;
  {
    LargeBuffer<float> a = make_large_buffer<float>(10 * mb / sizeof(float));  // 10 MiB
    first = a.get();
    a[0] = 1;
  }
  EXPECT_EQ(scratch_memory_held(), 10 * mb);
  {
    LargeBuffer<float> bigger = make_large_buffer<float>(11 * mb / sizeof(float));  // too big for it
    EXPECT_NE(bigger.get(), first);
    EXPECT_EQ(scratch_memory_held(), 10 * mb);
  }
  EXPECT_EQ(scratch_memory_held(), 22 * mb);  // both held now (11 MiB rounds to 12)
  {
    // 5 MiB (6 in whole huge pages): the 10 and the 12 MiB blocks fit, the smaller is taken.
    LargeBuffer<std::uint8_t> half = make_large_buffer<std::uint8_t>(5 * mb);
    EXPECT_EQ(static_cast<void*>(half.get()), static_cast<void*>(first));
    EXPECT_EQ(scratch_memory_held(), 12 * mb);
    LargeBuffer<std::uint8_t> third = make_large_buffer<std::uint8_t>(4 * mb);  // a third of 12: fresh
    EXPECT_EQ(scratch_memory_held(), 12 * mb);
  }
  EXPECT_EQ(scratch_memory_held(), 26 * mb);  // each block back at its own size: 12 + 10 + 4
  release_scratch_memory();
  EXPECT_EQ(scratch_memory_held(), 0u);
}

// Zeroed buffers are zero, whatever the block held; a block released with restored_zero is
// trusted (here, a lie about one byte shows it is not cleared again), beyond its known zero
// prefix it is cleared; plain requests leave such a block to the zeroed ones.
TEST(ScratchPool, ZeroedBuffersAreZeroAndARestoredBlockIsNotClearedAgain) {
  release_scratch_memory();
  constexpr std::size_t mb = std::size_t(1) << 20;
  const auto all_zero = [](const std::uint8_t* p, std::size_t begin, std::size_t end) {
    return std::all_of(p + begin, p + end, [](std::uint8_t b) { return b == 0; });
  };
  void* block = nullptr;
  {
    LargeBuffer<std::uint8_t> dirty = make_large_buffer<std::uint8_t>(10 * mb);
    std::fill(dirty.get(), dirty.get() + 10 * mb, std::uint8_t(0xab));
    block = dirty.get();
  }
  {
    LargeBuffer<std::uint8_t> zeroed = make_zeroed_buffer<std::uint8_t>(8 * mb);
    ASSERT_EQ(static_cast<void*>(zeroed.get()), block);
    EXPECT_TRUE(all_zero(zeroed.get(), 0, 8 * mb));
    EXPECT_EQ(zeroed[8 * mb], 0xab);  // beyond the request: not cleared
    zeroed[100] = 7;
    restored_zero(zeroed);
  }
  EXPECT_FALSE(scratch_zero_claims_hold());  // the lie is seen
  {
    // Another zeroed buffer of a block held by the pool, and a plain one: the plain request
    // takes the dirty block even though the restored one is smaller.
    LargeBuffer<std::uint8_t> other = make_large_buffer<std::uint8_t>(12 * mb);
    std::fill(other.get(), other.get() + 12 * mb, std::uint8_t(0xcd));
  }
  EXPECT_EQ(scratch_memory_held(), 22 * mb);
  {
    LargeBuffer<std::uint8_t> plain = make_large_buffer<std::uint8_t>(7 * mb);
    EXPECT_NE(static_cast<void*>(plain.get()), block);
    LargeBuffer<std::uint8_t> zeroed = make_zeroed_buffer<std::uint8_t>(9 * mb);
    ASSERT_EQ(static_cast<void*>(zeroed.get()), block);
    EXPECT_EQ(zeroed[100], 7);                         // trusted: the known 8 MiB are not cleared
    EXPECT_TRUE(all_zero(zeroed.get(), 101, 9 * mb));  // the next MiB is
    EXPECT_EQ(zeroed[9 * mb], 0xab);
  }
  {
    // Released without restored_zero: cleared again in full.
    LargeBuffer<std::uint8_t> zeroed = make_zeroed_buffer<std::uint8_t>(9 * mb);
    ASSERT_EQ(static_cast<void*>(zeroed.get()), block);
    EXPECT_TRUE(all_zero(zeroed.get(), 0, 9 * mb));
  }
  EXPECT_TRUE(scratch_zero_claims_hold());
  // Small zeroed buffers bypass the pool and are zero too.
  {
    LargeBuffer<float> small = make_zeroed_buffer<float>(1000);
    EXPECT_TRUE(std::all_of(small.get(), small.get() + 1000, [](float x) { return x == 0; }));
  }
  EXPECT_THROW((void)make_zeroed_buffer<Vec3>(std::size_t(-1) / 4), std::bad_array_new_length);
  release_scratch_memory();
}

TEST(ScratchPool, SmallBlocksBypassItAndItStaysUnderItsLimit) {
  release_scratch_memory();
  { LargeBuffer<float> small = make_large_buffer<float>(1000); }
  EXPECT_EQ(scratch_memory_held(), 0u);
  constexpr std::size_t block = std::size_t(100) << 20;
  {
    std::vector<LargeBuffer<std::uint8_t>> many;
    for (std::size_t held = 0; held <= scratch_pool_bytes; held += block)
      many.push_back(make_large_buffer<std::uint8_t>(block));
  }
  EXPECT_LE(scratch_memory_held(), scratch_pool_bytes);
  EXPECT_GE(scratch_memory_held(), scratch_pool_bytes - block);
  release_scratch_memory();
}

}  // namespace
}  // namespace nk

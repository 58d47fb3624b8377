// nk::allocate_large and HugePageAllocator: usable memory of the asked size, 2 MiB aligned from
// large_allocation_bytes up, ordinary below; containers built on it behave like std::vector.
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

}  // namespace
}  // namespace nk

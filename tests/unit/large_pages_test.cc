#include "densik/large_pages.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <vector>

namespace densik {
namespace {

TEST(LargePagesTest, RoundsLargeAllocationsToWholeHugePages) {
  EXPECT_EQ(LargePageRoundUp(100), 100u);
  EXPECT_EQ(LargePageRoundUp(kLargePageThreshold - 1), kLargePageThreshold - 1);
  EXPECT_EQ(LargePageRoundUp(kLargePageThreshold), kLargePageBytes);
  EXPECT_EQ(LargePageRoundUp(kLargePageBytes), kLargePageBytes);
  EXPECT_EQ(LargePageRoundUp(kLargePageBytes + 1), 2 * kLargePageBytes);
}

TEST(LargePagesTest, LargeBlocksAreHugePageAlignedAndUsable) {
  for (const size_t bytes :
       {size_t{16}, kLargePageThreshold - 8, kLargePageThreshold, 3 * kLargePageBytes + 5}) {
    auto* p = static_cast<uint8_t*>(AllocateLargePages(bytes));
    ASSERT_NE(p, nullptr);
    if (bytes >= kLargePageThreshold) {
      EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % kLargePageBytes, 0u) << bytes;
    }
    p[0] = 1;
    p[bytes - 1] = 2;  // the whole block is writable (ASan checks the bounds)
    EXPECT_EQ(p[0] + p[bytes - 1], 3);
    FreeLargePages(p, bytes);
  }
  FreeLargePages(nullptr, kLargePageBytes);  // like free(nullptr)
}

TEST(LargePagesTest, VectorWithTheAllocatorGrowsAndCopiesAcrossTheThreshold) {
  std::vector<uint16_t, LargePageAllocator<uint16_t>> v;
  for (int k = 0; k < (1 << 20); ++k) v.push_back(static_cast<uint16_t>(k));  // 2 MiB of codes
  EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % kLargePageBytes, 0u);
  const std::vector<uint16_t, LargePageAllocator<uint16_t>> copy = v;
  EXPECT_EQ(copy, v);
  uint64_t sum = std::accumulate(copy.begin(), copy.end(), uint64_t{0});
  EXPECT_EQ(sum, uint64_t{(1 << 20)} / 65536 * (65535ull * 65536 / 2));
}

}  // namespace
}  // namespace densik

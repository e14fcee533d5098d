// Memory for the large read-mostly tables a solve reads at random (density codes, reachability
// bitmaps), backed by transparent huge pages where the system allows it.
#pragma once

#include <cstddef>
#include <limits>
#include <new>

namespace densik {

/// Allocations of at least this many bytes are aligned to and rounded up to whole huge pages.
inline constexpr std::size_t kLargePageThreshold = std::size_t{1} << 20;
/// The huge page size assumed (x86-64 and most arm64 kernels).
inline constexpr std::size_t kLargePageBytes = std::size_t{2} << 20;

/// Bytes of `bytes` requested: rounded up to whole huge pages from kLargePageThreshold on.
std::size_t LargePageRoundUp(std::size_t bytes);
/// Allocates `bytes` (from kLargePageThreshold on: 2 MiB aligned, rounded up to whole huge
/// pages and advised MADV_HUGEPAGE, so that the kernel backs it with huge pages when
/// transparent huge pages are "always" or "madvise"). A random read of an 18 MiB table on 4 KiB
/// pages misses the TLB almost every time; on 2 MiB pages its whole range fits in the TLB.
/// @throws std::bad_alloc
void* AllocateLargePages(std::size_t bytes);
/// Frees what AllocateLargePages(bytes) returned.
void FreeLargePages(void* pointer, std::size_t bytes) noexcept;

/// A standard allocator over AllocateLargePages, for std::vector of such tables. Stateless.
template <typename T>
struct LargePageAllocator {
  using value_type = T;
  LargePageAllocator() = default;
  template <typename U>
  explicit LargePageAllocator(const LargePageAllocator<U>& /*other*/) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::numeric_limits<std::size_t>::max() / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(AllocateLargePages(n * sizeof(T)));
  }
  void deallocate(T* pointer, std::size_t n) noexcept { FreeLargePages(pointer, n * sizeof(T)); }

  template <typename U>
  bool operator==(const LargePageAllocator<U>& /*other*/) const noexcept {
    return true;
  }
};

}  // namespace densik

#include "densik/large_pages.h"

#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace densik {

std::size_t LargePageRoundUp(std::size_t bytes) {
  if (bytes < kLargePageThreshold) return bytes;
  if (bytes > std::numeric_limits<std::size_t>::max() - kLargePageBytes) throw std::bad_alloc();
  return (bytes + kLargePageBytes - 1) / kLargePageBytes * kLargePageBytes;
}

void* AllocateLargePages(std::size_t bytes) {
  if (bytes < kLargePageThreshold) return ::operator new(bytes);
  const std::size_t rounded = LargePageRoundUp(bytes);
  void* pointer = std::aligned_alloc(kLargePageBytes, rounded);
  if (pointer == nullptr) throw std::bad_alloc();
#if defined(MADV_HUGEPAGE)
  // Advice only: without transparent huge pages the memory stays on small pages.
  (void)::madvise(pointer, rounded, MADV_HUGEPAGE);
#endif
  return pointer;
}

void FreeLargePages(void* pointer, std::size_t bytes) noexcept {
  if (pointer == nullptr) return;
  if (bytes < kLargePageThreshold) {
    ::operator delete(pointer);
  } else {
    std::free(pointer);
  }
}

}  // namespace densik

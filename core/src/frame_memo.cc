#include "frame_memo.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <new>
#include <thread>
#include <utility>

#include "densik/large_pages.h"

namespace densik::internal {

namespace {

// Large tables given back, for the next search that outgrows the small ones: at most a few per
// core stay allocated (8 MiB each at the default bound); the rest are freed.
class WordsPool {
 public:
  static WordsPool& Instance() {
    static WordsPool* pool = new WordsPool;  // never destroyed: tables return at any exit
    return *pool;
  }

  uint64_t* Take(size_t words) {
    {
      const std::lock_guard lock(mutex_);
      for (size_t k = 0; k < free_.size(); ++k) {
        if (free_[k].second != words) continue;
        uint64_t* data = free_[k].first;
        free_.erase(free_.begin() + static_cast<std::ptrdiff_t>(k));
        return data;
      }
    }
    void* p = AllocateLargePages(words * sizeof(uint64_t));
    std::fill_n(static_cast<uint64_t*>(p), words, uint64_t{0});
    return static_cast<uint64_t*>(p);
  }

  void Give(uint64_t* data, size_t words) {
    {
      const std::lock_guard lock(mutex_);
      if (free_.size() < kept_) {
        free_.emplace_back(data, words);
        return;
      }
    }
    FreeLargePages(data, words * sizeof(uint64_t));
  }

 private:
  std::mutex mutex_;
  std::vector<std::pair<uint64_t*, size_t>> free_;
  const size_t kept_ = std::max(2U, std::thread::hardware_concurrency());
};

}  // namespace

PooledWords::PooledWords(size_t words) : data_(WordsPool::Instance().Take(words)), size_(words) {}

PooledWords& PooledWords::operator=(PooledWords&& other) noexcept {
  if (this == &other) return *this;
  if (data_ != nullptr) WordsPool::Instance().Give(data_, size_);
  data_ = std::exchange(other.data_, nullptr);
  size_ = std::exchange(other.size_, 0);
  return *this;
}

PooledWords::~PooledWords() {
  if (data_ != nullptr) WordsPool::Instance().Give(data_, size_);
}

uint64_t NewMemoSalt() {
  static std::atomic<uint64_t> counter{0};
  // splitmix64 of a counter: distinct for every table, and far apart in every bit.
  uint64_t z = counter.fetch_add(1, std::memory_order_relaxed) + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace densik::internal

// The search's transposition table: the (depth, proximal frame) nodes whose subtree was
// searched to the end without a solution. What lies below a node depends only on its depth and
// its frame (reachability, bodies, the suffix match), and arms whose state angles share a
// common step reach the same frame by many orders of the same turns, so a node met again is
// skipped. Frames are the same node when they agree to 1e-9 (the rounding of different orders
// of the same sums). The table is bounded: when full it forgets some deep nodes. Once Share()
// has sized it for good, several threads may look up and insert at once.
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "densik/se2.h"

namespace densik::internal {

/// A large table's words, lent by a process-wide pool: a search that outgrows the small tables
/// takes one without allocating (a fresh 8 MiB table costs page faults, on huge pages possibly
/// a compaction stall of milliseconds). The words still hold an earlier search's slots, which
/// the table's salt makes match nothing.
class PooledWords {
 public:
  PooledWords() = default;
  explicit PooledWords(size_t words);  // from the pool, else newly zeroed
  PooledWords(PooledWords&& other) noexcept { *this = std::move(other); }
  PooledWords& operator=(PooledWords&& other) noexcept;
  ~PooledWords();  // back to the pool (which keeps a few per core)

  uint64_t* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  uint64_t* data_ = nullptr;
  size_t size_ = 0;
};

/// A salt no table has used before in this process.
uint64_t NewMemoSalt();

class FrameMemo {
 public:
  /// At most `max_slots` slots of 32 bytes (rounded down to a power of two); when the table
  /// is full a new node replaces the deepest of the few it would probe (a deep node stands for
  /// the smallest subtree).
  explicit FrameMemo(size_t max_slots = size_t{1} << 18)
      : max_slots_(std::bit_floor(max_slots)), salt_(NewMemoSalt()) {}

  /// Forgets every node. Not while another thread uses the table.
  void Clear() {
    std::vector<uint64_t>().swap(small_);
    pooled_ = PooledWords();
    words_ = nullptr;
    slots_ = 0;
    shared_ = false;
    salt_ = NewMemoSalt();
    size_.store(0, std::memory_order_relaxed);
  }

  /// Grows the table to its bound and fixes its size: from then on any number of threads may
  /// call Contains and Insert at once (until the next Clear).
  void Share() {
    while (slots_ < max_slots_) Grow();
    shared_ = true;
  }

  /// Whether the node was recorded as exhausted.
  bool Contains(int depth, const Pose2& frame) const {
    Key key;
    if (slots_ == 0 || !MakeKey(depth, frame, &key)) return false;
    const size_t mask = slots_ - 1;
    const uint64_t check = Check(key);
    size_t i = check & mask;
    for (int probe = 0; probe < kProbes; ++probe, i = (i + 1) & mask) {
      const Key slot = Load(i);
      if (slot.never_written()) return false;
      if (slot == key && slot.check == check) return true;
    }
    return false;
  }

  /// Records an exhausted node.
  void Insert(int depth, const Pose2& frame) {
    Key key;
    if (!MakeKey(depth, frame, &key)) return;
    key.check = Check(key);
    if (!shared_ && 2 * (size() + 1) > slots_ && slots_ < max_slots_) Grow();
    if (Place(key)) size_.fetch_add(1, std::memory_order_relaxed);
  }

  /// Nodes held (approximate while shared).
  size_t size() const { return size_.load(std::memory_order_relaxed); }
  size_t memory_bytes() const { return slots_ * kWords * sizeof(uint64_t); }

 private:
  // A slot's four words. The check is a 64-bit hash of the key and the table's salt (never
  // 0): a slot of an earlier search (a pooled table) fails it, and so does a slot two threads
  // wrote at once, whose words may mix, but with odds of 2^-63 for the one its check came from.
  struct Key {
    int64_t x = 0, y = 0;
    int64_t theta_depth = 0;  // the orientation's step count << 16 | depth + 1
    uint64_t check = 0;       // 0: never written
    bool never_written() const { return check == 0; }
    int depth() const { return static_cast<int>(theta_depth & 0xFFFF) - 1; }
    bool operator==(const Key& o) const {
      return x == o.x && y == o.y && theta_depth == o.theta_depth;
    }
  };
  static constexpr size_t kWords = 4;
  // Tables from this many slots on (1 MiB) come from the pool, at the bound at once.
  static constexpr size_t kPooledSlots = size_t{1} << 15;

  static constexpr double kScale = 1e9;  // frames agreeing to 1e-9 are one node
  static constexpr double kLargest = 1e8;
  static constexpr int kProbes = 8;

  static bool MakeKey(int depth, const Pose2& frame, Key* key) {
    if (!(std::abs(frame.x()) < kLargest && std::abs(frame.y()) < kLargest)) return false;
    if (depth < 0 || depth >= 0xFFFF) return false;
    key->x = std::llround(frame.x() * kScale);
    key->y = std::llround(frame.y() * kScale);
    key->theta_depth =
        static_cast<int64_t>(static_cast<uint64_t>(std::llround(frame.theta() * kScale)) << 16) |
        static_cast<int64_t>(depth + 1);
    return true;
  }

  // The key's salted hash: its low bits pick the first slot, all of it checks the slot.
  uint64_t Check(const Key& k) const {
    uint64_t h = (static_cast<uint64_t>(k.x) ^ salt_) * 0x9E3779B97F4A7C15ULL;
    h ^= static_cast<uint64_t>(k.y) + 0x7F4A7C159E3779B9ULL + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.theta_depth) + 0x94D049BB133111EBULL + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ULL;
    return (h ^ (h >> 29)) | 1U;
  }
  // A slot of this table's search (not of an earlier one, nor torn).
  bool Current(const Key& slot) const { return slot.check == Check(slot); }

  static uint64_t LoadWord(uint64_t* words, size_t w) {
    return std::atomic_ref<uint64_t>(words[w]).load(std::memory_order_relaxed);
  }
  void StoreWord(size_t w, uint64_t v) {
    std::atomic_ref<uint64_t>(words_[w]).store(v, std::memory_order_relaxed);
  }
  static Key Load(uint64_t* words, size_t slot) {
    const size_t w = slot * kWords;
    return {static_cast<int64_t>(LoadWord(words, w)), static_cast<int64_t>(LoadWord(words, w + 1)),
            static_cast<int64_t>(LoadWord(words, w + 2)), LoadWord(words, w + 3)};
  }
  Key Load(size_t slot) const { return Load(words_, slot); }
  void Store(size_t slot, const Key& key) {
    const size_t w = slot * kWords;
    StoreWord(w, static_cast<uint64_t>(key.x));
    StoreWord(w + 1, static_cast<uint64_t>(key.y));
    StoreWord(w + 2, static_cast<uint64_t>(key.theta_depth));
    StoreWord(w + 3, key.check);
  }

  // true when the key was new (and did not replace another of this search).
  bool Place(const Key& key) {
    if (slots_ == 0) return false;
    const size_t mask = slots_ - 1;
    size_t i = key.check & mask;
    size_t deepest = i;
    int deepest_depth = -1;
    for (int probe = 0; probe < kProbes; ++probe, i = (i + 1) & mask) {
      const Key slot = Load(i);
      if (slot.never_written() || !Current(slot)) {
        Store(i, key);
        return true;
      }
      if (slot == key) return false;
      if (slot.depth() > deepest_depth) {
        deepest = i;
        deepest_depth = slot.depth();
      }
    }
    if (deepest_depth < key.depth()) return false;  // keep the larger subtrees
    Store(deepest, key);
    return false;
  }

  // Doubles the table; from kPooledSlots on it jumps to the bound, in pooled words.
  void Grow() {
    const size_t old_slots = slots_;
    uint64_t* const old_words = words_;
    std::vector<uint64_t> old_small;
    old_small.swap(small_);
    PooledWords old_pooled = std::move(pooled_);
    size_t new_slots = old_slots == 0 ? std::min<size_t>(1024, max_slots_) : 2 * old_slots;
    if (new_slots >= kPooledSlots) {
      new_slots = max_slots_;
      pooled_ = PooledWords(new_slots * kWords);
      words_ = pooled_.data();
    } else {
      small_.assign(new_slots * kWords, 0);
      words_ = small_.data();
    }
    slots_ = new_slots;
    size_t held = 0;
    for (size_t s = 0; s < old_slots; ++s) {
      const Key k = Load(old_words, s);
      if (!k.never_written() && Current(k) && Place(k)) ++held;
    }
    size_.store(held, std::memory_order_relaxed);
  }

  std::vector<uint64_t> small_;  // a small table's words (kWords per slot)
  PooledWords pooled_;           // a large table's
  uint64_t* words_ = nullptr;    // the table in use: small_ or pooled_
  size_t slots_ = 0;
  bool shared_ = false;  // the size is fixed
  std::atomic<size_t> size_{0};
  size_t max_slots_;
  uint64_t salt_;
};

}  // namespace densik::internal

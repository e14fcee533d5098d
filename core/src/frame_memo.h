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

#include "densik/large_pages.h"
#include "densik/se2.h"

namespace densik::internal {

class FrameMemo {
 public:
  /// At most `max_slots` slots of 32 bytes (rounded down to a power of two); when the table
  /// is full a new node replaces the deepest of the few it would probe (a deep node stands for
  /// the smallest subtree).
  explicit FrameMemo(size_t max_slots = size_t{1} << 18) : max_slots_(std::bit_floor(max_slots)) {}

  /// Not while another thread uses the table.
  void Clear() {
    Words().swap(words_);
    slots_ = 0;
    shared_ = false;
    size_.store(0, std::memory_order_relaxed);
  }

  /// Grows the table to `slots` (within its bound) and fixes its size: from then on any number
  /// of threads may call Contains and Insert at once (until the next Clear).
  void Share(size_t slots) {
    while (slots_ < std::min(std::bit_floor(slots), max_slots_)) Grow();
    shared_ = true;
  }

  /// Whether the node was recorded as exhausted.
  bool Contains(int depth, const Pose2& frame) const {
    Key key;
    if (slots_ == 0 || !MakeKey(depth, frame, &key)) return false;
    const size_t mask = slots() - 1;
    const uint64_t check = Check(key);
    size_t i = check & mask;
    for (int probe = 0; probe < kProbes; ++probe, i = (i + 1) & mask) {
      const Key slot = Load(i);
      if (slot.empty()) return false;
      if (slot == key && slot.check == check) return true;
    }
    return false;
  }

  /// Records an exhausted node.
  void Insert(int depth, const Pose2& frame) {
    Key key;
    if (!MakeKey(depth, frame, &key)) return;
    key.check = Check(key);
    if (!shared_ && 2 * (size() + 1) > slots() && slots() < max_slots_) Grow();
    if (Place(key)) size_.fetch_add(1, std::memory_order_relaxed);
  }

  /// Nodes held (approximate while shared).
  size_t size() const { return size_.load(std::memory_order_relaxed); }
  size_t memory_bytes() const { return slots_ * kWords * sizeof(uint64_t); }

 private:
  // A slot's four words. Threads sharing the table write them one by one, so a slot two
  // threads wrote at once may mix their words; the check (a 64-bit hash of the key, never 0)
  // makes such a slot match no key but, with odds of 2^-63, the one its check came from.
  struct Key {
    int64_t x = 0, y = 0;
    int64_t theta_depth = 0;  // the orientation's step count << 16 | depth + 1
    uint64_t check = 0;       // 0: empty
    bool empty() const { return check == 0; }
    int depth() const { return static_cast<int>(theta_depth & 0xFFFF) - 1; }
    bool operator==(const Key& o) const {
      return x == o.x && y == o.y && theta_depth == o.theta_depth;
    }
  };
  static constexpr size_t kWords = 4;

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

  // The key's hash: its low bits pick the first slot, all of it checks the slot's words.
  static uint64_t Check(const Key& k) {
    uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ULL;
    h ^= static_cast<uint64_t>(k.y) + 0x7F4A7C159E3779B9ULL + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.theta_depth) + 0x94D049BB133111EBULL + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ULL;
    return (h ^ (h >> 29)) | 1U;
  }

  size_t slots() const { return slots_; }

  uint64_t LoadWord(size_t w) const {
    // atomic_ref takes no const object; a load writes nothing.
    return std::atomic_ref<uint64_t>(const_cast<uint64_t&>(words_[w]))
        .load(std::memory_order_relaxed);
  }
  void StoreWord(size_t w, uint64_t v) {
    std::atomic_ref<uint64_t>(words_[w]).store(v, std::memory_order_relaxed);
  }
  Key Load(size_t slot) const {
    const size_t w = slot * kWords;
    return {static_cast<int64_t>(LoadWord(w)), static_cast<int64_t>(LoadWord(w + 1)),
            static_cast<int64_t>(LoadWord(w + 2)), LoadWord(w + 3)};
  }
  void Store(size_t slot, const Key& key) {
    const size_t w = slot * kWords;
    StoreWord(w, static_cast<uint64_t>(key.x));
    StoreWord(w + 1, static_cast<uint64_t>(key.y));
    StoreWord(w + 2, static_cast<uint64_t>(key.theta_depth));
    StoreWord(w + 3, key.check);
  }

  // true when the key was new (and did not replace another).
  bool Place(const Key& key) {
    if (slots_ == 0) return false;
    const size_t mask = slots() - 1;
    size_t i = key.check & mask;
    size_t deepest = i;
    int deepest_depth = -1;
    for (int probe = 0; probe < kProbes; ++probe, i = (i + 1) & mask) {
      const Key slot = Load(i);
      if (slot.empty()) {
        Store(i, key);
        return true;
      }
      if (slot == key && slot.check == key.check) return false;
      if (slot.depth() > deepest_depth) {
        deepest = i;
        deepest_depth = slot.depth();
      }
    }
    if (deepest_depth < key.depth()) return false;  // keep the larger subtrees
    Store(deepest, key);
    return false;
  }

  // On huge pages from 1 MiB on: the table is read at random, and a large one set up on 4 KiB
  // pages would cost a page fault per 128 slots.
  using Words = std::vector<uint64_t, LargePageAllocator<uint64_t>>;

  void Grow() {
    const size_t old_slots = slots_;
    const size_t new_slots = old_slots == 0 ? std::min<size_t>(1024, max_slots_) : 2 * old_slots;
    Words old(new_slots * kWords, 0);
    old.swap(words_);
    slots_ = new_slots;
    size_t held = 0;
    for (size_t s = 0; s < old_slots; ++s) {
      const uint64_t* w = &old[s * kWords];
      const Key k{static_cast<int64_t>(w[0]), static_cast<int64_t>(w[1]),
                  static_cast<int64_t>(w[2]), w[3]};
      if (!k.empty() && Place(k)) ++held;
    }
    size_.store(held, std::memory_order_relaxed);
  }

  Words words_;  // kWords per slot
  size_t slots_ = 0;
  bool shared_ = false;  // the size is fixed
  std::atomic<size_t> size_{0};
  size_t max_slots_;
};

}  // namespace densik::internal

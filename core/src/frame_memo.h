// The search's transposition table: the (depth, proximal frame) nodes whose subtree was
// searched to the end without a solution. What lies below a node depends only on its depth and
// its frame (reachability, bodies, the suffix match), and arms whose state angles share a
// common step reach the same frame by many orders of the same turns, so a node met again is
// skipped. Frames are the same node when they agree to 1e-9 (the rounding of different orders
// of the same sums). The table is bounded: when full it forgets some deep nodes.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "densik/se2.h"

namespace densik::internal {

class FrameMemo {
 public:
  /// At most `max_slots` slots of 24 bytes (rounded down to a power of two); when the table
  /// is full a new node replaces the deepest of the few it would probe (a deep node stands for
  /// the smallest subtree).
  explicit FrameMemo(size_t max_slots = size_t{1} << 18) : max_slots_(std::bit_floor(max_slots)) {}

  void Clear() {
    slots_.clear();
    size_ = 0;
  }

  /// Whether the node was recorded as exhausted.
  bool Contains(int depth, const Pose2& frame) const {
    Key key;
    if (slots_.empty() || !MakeKey(depth, frame, &key)) return false;
    const size_t mask = slots_.size() - 1;
    size_t i = Hash(key) & mask;
    for (int probe = 0; probe < kProbes; ++probe, i = (i + 1) & mask) {
      if (slots_[i].empty()) return false;
      if (slots_[i] == key) return true;
    }
    return false;
  }

  /// Records an exhausted node.
  void Insert(int depth, const Pose2& frame) {
    Key key;
    if (!MakeKey(depth, frame, &key)) return;
    if (2 * (size_ + 1) > slots_.size() && slots_.size() < max_slots_) Grow();
    if (Place(key)) ++size_;
  }

  /// Nodes held.
  size_t size() const { return size_; }
  size_t memory_bytes() const { return slots_.size() * sizeof(Key); }

 private:
  struct Key {
    int64_t x = 0, y = 0;
    int64_t theta_depth = 0;  // the orientation's step count << 16 | depth + 1; 0: empty
    bool empty() const { return theta_depth == 0; }
    int depth() const { return static_cast<int>(theta_depth & 0xFFFF) - 1; }
    bool operator==(const Key&) const = default;
  };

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

  static size_t Hash(const Key& k) {
    uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ULL;
    h ^= static_cast<uint64_t>(k.y) + 0x7F4A7C159E3779B9ULL + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.theta_depth) + 0x94D049BB133111EBULL + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ULL;
    return static_cast<size_t>(h ^ (h >> 29));
  }

  // true when the key was new (and did not replace another).
  bool Place(const Key& key) {
    if (slots_.empty()) return false;
    const size_t mask = slots_.size() - 1;
    size_t i = Hash(key) & mask;
    size_t deepest = i;
    for (int probe = 0; probe < kProbes; ++probe, i = (i + 1) & mask) {
      if (slots_[i].empty()) {
        slots_[i] = key;
        return true;
      }
      if (slots_[i] == key) return false;
      if (slots_[i].depth() > slots_[deepest].depth()) deepest = i;
    }
    if (slots_[deepest].depth() < key.depth()) return false;  // keep the larger subtrees
    slots_[deepest] = key;
    return false;
  }

  void Grow() {
    std::vector<Key> old;
    old.swap(slots_);
    slots_.assign(old.empty() ? std::min<size_t>(1024, max_slots_) : 2 * old.size(), Key{});
    size_ = 0;
    for (const Key& k : old)
      if (!k.empty() && Place(k)) ++size_;
  }

  std::vector<Key> slots_;
  size_t size_ = 0;
  size_t max_slots_;
};

}  // namespace densik::internal

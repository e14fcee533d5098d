// Obstacle maps registered with PutObstacleMap: keyed by the SHA-256 of their canonical
// content, held in an LRU cache bounded in bytes, each with the ObstacleFields prepared from it
// per (manipulator, outside_occupied) so that solves by map_id never re-prepare.
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/sectors.h"
#include "densik/wire/digest.h"

namespace densik::server {

using wire::Digest;

/// The registry. Thread-safe.
class MapRegistry {
 public:
  /// @param capacity_bytes bound on the bytes of all maps and their prepared fields.
  explicit MapRegistry(size_t capacity_bytes);

  struct PutResult {
    Digest id{};
    bool already_present = false;
    size_t bytes = 0;     ///< Bytes accounted for the map's cells.
    bool stored = false;  ///< False when the map alone exceeds the capacity.
  };
  /// Registers a grid (its outside_occupied is ignored), evicting least recently used maps as
  /// needed. A map larger than the whole capacity is not stored.
  PutResult Put(const OccupancyGrid& grid);

  /// Whether the registry holds a map.
  bool Contains(const Digest& id) const;

  /// The obstacle field of a map prepared for a manipulator with its sectors, built on first
  /// use (outside the lock) and kept with the map; nullptr when the registry does not hold the
  /// map. Marks the map as recently used. Fields are kept by manipulator name: a name always
  /// comes with the same manipulator and sectors.
  std::shared_ptr<const ObstacleField> Field(const Digest& id, const Manipulator& manipulator,
                                             const SectorSpec& sectors, bool outside_occupied);
  std::shared_ptr<const ObstacleField> Field(const Digest& id, const Manipulator& manipulator,
                                             bool outside_occupied) {
    return Field(id, manipulator, SectorSpec{}, outside_occupied);
  }

  struct Stats {
    size_t maps = 0;
    size_t bytes = 0;
    size_t capacity_bytes = 0;
    uint64_t evictions = 0;
    uint64_t fields_prepared = 0;
  };
  Stats stats() const;

 private:
  struct DigestHash {
    size_t operator()(const Digest& d) const;
  };
  using FieldKey = std::pair<std::string, bool>;  // manipulator name, outside_occupied
  struct Entry {
    Digest id{};
    std::shared_ptr<const OccupancyGrid> grid;  // outside free
    std::map<FieldKey, std::shared_ptr<const ObstacleField>> fields;
    size_t bytes = 0;
  };
  using Lru = std::list<Entry>;  // most recently used first

  // Drops least recently used entries other than `keep` until the total fits. Locked.
  void EvictLocked(const Entry* keep);

  mutable std::mutex mutex_;
  size_t capacity_bytes_;
  size_t bytes_ = 0;
  uint64_t evictions_ = 0;
  uint64_t fields_prepared_ = 0;
  Lru lru_;
  std::unordered_map<Digest, Lru::iterator, DigestHash> index_;
};

}  // namespace densik::server

#include "map_registry.h"

#include <algorithm>
#include <cstring>

namespace densik::server {

size_t MapRegistry::DigestHash::operator()(const Digest& d) const {
  size_t h;
  std::memcpy(&h, d.data(), sizeof(h));  // a SHA-256 is uniformly distributed already
  return h;
}

MapRegistry::MapRegistry(size_t capacity_bytes) : capacity_bytes_(capacity_bytes) {}

MapRegistry::PutResult MapRegistry::Put(const OccupancyGrid& grid) {
  PutResult result;
  result.id = wire::GridDigest(grid);
  result.bytes = grid.cells().size();
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(result.id); it != index_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    result.already_present = true;
    result.stored = true;
    return result;
  }
  if (result.bytes > capacity_bytes_) return result;
  Entry entry;
  entry.id = result.id;
  entry.grid = std::make_shared<const OccupancyGrid>(grid.WithOutsideOccupied(false));
  entry.bytes = result.bytes;
  lru_.push_front(std::move(entry));
  index_[result.id] = lru_.begin();
  bytes_ += result.bytes;
  EvictLocked(&lru_.front());
  result.stored = true;
  return result;
}

bool MapRegistry::Contains(const Digest& id) const {
  std::lock_guard lock(mutex_);
  return index_.contains(id);
}

std::shared_ptr<const ObstacleField> MapRegistry::Field(const Digest& id,
                                                        const Manipulator& manipulator,
                                                        const SectorSpec& sectors,
                                                        bool outside_occupied) {
  const FieldKey key{manipulator.name(), outside_occupied};
  std::shared_ptr<const OccupancyGrid> grid;
  {
    std::lock_guard lock(mutex_);
    auto it = index_.find(id);
    if (it == index_.end()) return nullptr;
    lru_.splice(lru_.begin(), lru_, it->second);
    Entry& entry = *it->second;
    if (auto f = entry.fields.find(key); f != entry.fields.end()) return f->second;
    grid = entry.grid;
  }
  // Prepare without the lock: two threads may both prepare the same field; the first to
  // insert wins and both answers are identical.
  auto field = std::make_shared<const ObstacleField>(
      manipulator, grid->WithOutsideOccupied(outside_occupied), sectors);
  const size_t field_bytes = field->memory_bytes();
  std::lock_guard lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end()) return field;  // evicted meanwhile: serve this request only
  Entry& entry = *it->second;
  auto [f, inserted] = entry.fields.emplace(key, field);
  if (inserted) {
    entry.bytes += field_bytes;
    bytes_ += field_bytes;
    ++fields_prepared_;
    EvictLocked(&entry);
  }
  return f->second;
}

void MapRegistry::EvictLocked(const Entry* keep) {
  auto it = lru_.end();
  while (bytes_ > capacity_bytes_ && it != lru_.begin()) {
    --it;
    if (&*it == keep) continue;
    bytes_ -= it->bytes;
    index_.erase(it->id);
    it = lru_.erase(it);
    ++evictions_;
  }
}

MapRegistry::Stats MapRegistry::stats() const {
  std::lock_guard lock(mutex_);
  return Stats{index_.size(), bytes_, capacity_bytes_, evictions_, fields_prepared_};
}

}  // namespace densik::server

#include "map_registry.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace densik::server {

namespace {

constexpr std::string_view kGridDigestTag = "densik.v1.OccupancyGrid\n";

template <typename T>
void AppendLittleEndian(Sha256& sha, T value) {
  static_assert(std::endian::native == std::endian::little, "big-endian hosts need a swap here");
  uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  sha.Update(std::span<const uint8_t>(bytes, sizeof(T)));
}

void AppendDouble(Sha256& sha, double value) {
  AppendLittleEndian(sha, value == 0.0 ? 0.0 : value);  // -0 and +0 are the same grid
}

// Mirrors ObstacleField's arm rounding: a whole number of cells, at least one.
int ArmCells(double arm, double resolution) {
  return std::max(1, static_cast<int>(std::lround(arm / resolution)));
}

}  // namespace

Digest GridDigest(const OccupancyGrid& grid) {
  Sha256 sha;
  sha.Update(kGridDigestTag);
  AppendDouble(sha, grid.origin().x());
  AppendDouble(sha, grid.origin().y());
  AppendDouble(sha, grid.resolution());
  AppendLittleEndian(sha, static_cast<uint32_t>(grid.width()));
  AppendLittleEndian(sha, static_cast<uint32_t>(grid.height()));
  sha.Update(grid.cells());  // already normalized to 0/1
  return sha.Final();
}

size_t EstimateObstacleFieldBytes(const OccupancyGrid& grid, const Manipulator& manipulator) {
  const SectorSpec spec;
  const int pad =
      std::max(ArmCells(spec.b_arm, grid.resolution()), ArmCells(spec.c_arm, grid.resolution()));
  const size_t padded = static_cast<size_t>(grid.width() + 2 * pad + 2) *
                        static_cast<size_t>(grid.height() + 2 * pad + 2);
  size_t bytes = grid.cells().size() + 4 * sizeof(uint16_t) * padded;
  for (const Module& module : manipulator.modules()) {
    const size_t states = module.states.size();
    const double body_cells = module.Reach() / grid.resolution();
    // A: one point per body cell; B: a cross per state of the next module; C: likewise.
    const size_t points_per_state =
        static_cast<size_t>(std::ceil(body_cells)) + 1 + states * static_cast<size_t>(4 * pad + 2);
    // Each point is stored twice: as a vector (16 bytes) and in the x / y arrays (16 bytes).
    bytes += states * (points_per_state * 32 + 256);
  }
  return bytes;
}

size_t MapRegistry::DigestHash::operator()(const Digest& d) const {
  size_t h;
  std::memcpy(&h, d.data(), sizeof(h));  // a SHA-256 is uniformly distributed already
  return h;
}

MapRegistry::MapRegistry(size_t capacity_bytes) : capacity_bytes_(capacity_bytes) {}

MapRegistry::PutResult MapRegistry::Put(const OccupancyGrid& grid) {
  PutResult result;
  result.id = GridDigest(grid);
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
  entry.grid = std::make_shared<const OccupancyGrid>(grid.origin(), grid.resolution(), grid.width(),
                                                     grid.height(), grid.cells(),
                                                     /*outside_occupied=*/false);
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
      manipulator, OccupancyGrid(grid->origin(), grid->resolution(), grid->width(), grid->height(),
                                 grid->cells(), outside_occupied));
  const size_t field_bytes = EstimateObstacleFieldBytes(*grid, manipulator);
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

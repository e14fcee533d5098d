#include "map_registry.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/wire/digest.h"

namespace densik::server {
namespace {

using wire::GridDigest;

// A grid of `width` x 10 cells (its registry bytes) whose occupied cell is `marker`: grids of
// distinct markers have distinct digests.
OccupancyGrid Grid(int width, int marker) {
  std::vector<uint8_t> cells(static_cast<size_t>(width) * 10, 0);
  cells.at(static_cast<size_t>(marker)) = 1;
  return OccupancyGrid(Eigen::Vector2d(-1.0, -1.0), 0.5, width, 10, std::move(cells));
}

TEST(MapRegistryTest, PutThenHitAndMiss) {
  MapRegistry registry(1000);
  const MapRegistry::PutResult first = registry.Put(Grid(10, 0));
  EXPECT_TRUE(first.stored);
  EXPECT_FALSE(first.already_present);
  EXPECT_EQ(first.bytes, 100u);
  EXPECT_EQ(first.id, GridDigest(Grid(10, 0)));
  EXPECT_TRUE(registry.Contains(first.id));

  const MapRegistry::PutResult again = registry.Put(Grid(10, 0));
  EXPECT_TRUE(again.stored);
  EXPECT_TRUE(again.already_present);
  EXPECT_EQ(again.id, first.id);

  const Digest unknown = GridDigest(Grid(10, 1));
  EXPECT_FALSE(registry.Contains(unknown));
  const Manipulator arm = MakePaperManipulator(3);
  EXPECT_EQ(registry.Field(unknown, arm, false), nullptr);

  const MapRegistry::Stats stats = registry.stats();
  EXPECT_EQ(stats.maps, 1u);
  EXPECT_EQ(stats.bytes, 100u);
  EXPECT_EQ(stats.capacity_bytes, 1000u);
  EXPECT_EQ(stats.evictions, 0u);
  EXPECT_EQ(stats.fields_prepared, 0u);
}

TEST(MapRegistryTest, EvictsTheLeastRecentlyUsedFirst) {
  MapRegistry registry(300);
  const Digest a = registry.Put(Grid(10, 0)).id;
  const Digest b = registry.Put(Grid(10, 1)).id;
  const Digest c = registry.Put(Grid(10, 2)).id;
  EXPECT_EQ(registry.stats().maps, 3u);
  EXPECT_TRUE(registry.Put(Grid(10, 0)).already_present);  // a is used again: b is the oldest
  const Digest d = registry.Put(Grid(10, 3)).id;
  EXPECT_FALSE(registry.Contains(b));
  EXPECT_TRUE(registry.Contains(a));
  EXPECT_TRUE(registry.Contains(c));
  EXPECT_TRUE(registry.Contains(d));
  EXPECT_EQ(registry.stats().evictions, 1u);
  EXPECT_EQ(registry.stats().bytes, 300u);
  registry.Put(Grid(10, 4));  // now c is the oldest
  EXPECT_FALSE(registry.Contains(c));
  EXPECT_TRUE(registry.Contains(a));
  EXPECT_EQ(registry.stats().evictions, 2u);
}

TEST(MapRegistryTest, AFieldRequestMarksItsMapRecentlyUsed) {
  const Manipulator arm = MakePaperManipulator(3);
  size_t field_bytes = 0;
  {
    MapRegistry sizing(size_t{1} << 30);
    field_bytes = sizing.Field(sizing.Put(Grid(10, 0)).id, arm, false)->memory_bytes();
  }
  MapRegistry registry(300 + field_bytes);
  const Digest a = registry.Put(Grid(10, 0)).id;
  const Digest b = registry.Put(Grid(10, 1)).id;
  const Digest c = registry.Put(Grid(10, 2)).id;
  ASSERT_NE(registry.Field(a, arm, false), nullptr);  // a, the oldest, is used again
  EXPECT_EQ(registry.stats().evictions, 0u);
  EXPECT_EQ(registry.stats().bytes, 300u + field_bytes);
  registry.Put(Grid(10, 3));
  EXPECT_FALSE(registry.Contains(b));
  EXPECT_TRUE(registry.Contains(a));
  EXPECT_TRUE(registry.Contains(c));
  EXPECT_EQ(registry.stats().evictions, 1u);
}

TEST(MapRegistryTest, StaysWithinItsByteBound) {
  MapRegistry registry(250);
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(registry.Put(Grid(10, k)).stored);
    EXPECT_LE(registry.stats().bytes, 250u);
  }
  const MapRegistry::Stats stats = registry.stats();
  EXPECT_EQ(stats.maps, 2u);
  EXPECT_EQ(stats.bytes, 200u);
  EXPECT_EQ(stats.evictions, 18u);
  // The two most recent remain.
  EXPECT_TRUE(registry.Contains(GridDigest(Grid(10, 19))));
  EXPECT_TRUE(registry.Contains(GridDigest(Grid(10, 18))));
  EXPECT_FALSE(registry.Contains(GridDigest(Grid(10, 17))));
}

TEST(MapRegistryTest, AMapLargerThanTheCapacityIsNotStoredAndEvictsNothing) {
  MapRegistry registry(150);
  const Digest small = registry.Put(Grid(10, 0)).id;
  const MapRegistry::PutResult big = registry.Put(Grid(20, 0));
  EXPECT_FALSE(big.stored);
  EXPECT_EQ(big.bytes, 200u);
  EXPECT_FALSE(registry.Contains(big.id));
  EXPECT_TRUE(registry.Contains(small));
  EXPECT_EQ(registry.stats().evictions, 0u);
  EXPECT_EQ(registry.stats().bytes, 100u);
}

TEST(MapRegistryTest, PreparesEachFieldOnceAndCountsItsBytes) {
  MapRegistry registry(size_t{1} << 30);
  const Digest id = registry.Put(Grid(10, 0)).id;
  const Manipulator arm = MakePaperManipulator(3);
  const auto field = registry.Field(id, arm, /*outside_occupied=*/false);
  ASSERT_NE(field, nullptr);
  EXPECT_EQ(field->num_modules(), arm.num_modules());
  EXPECT_FALSE(field->grid().outside_occupied());
  EXPECT_EQ(registry.Field(id, arm, false), field);  // the same object, not a new one
  EXPECT_EQ(registry.stats().fields_prepared, 1u);
  EXPECT_EQ(registry.stats().bytes, 100u + field->memory_bytes());

  const auto outside = registry.Field(id, arm, /*outside_occupied=*/true);
  ASSERT_NE(outside, nullptr);
  EXPECT_NE(outside, field);
  EXPECT_TRUE(outside->grid().outside_occupied());
  const Manipulator other = MakePaperManipulator(4);
  const auto other_field = registry.Field(id, other, false);
  ASSERT_NE(other_field, nullptr);
  EXPECT_EQ(other_field->num_modules(), 4);
  EXPECT_EQ(registry.stats().fields_prepared, 3u);
  EXPECT_EQ(registry.stats().bytes,
            100u + field->memory_bytes() + outside->memory_bytes() + other_field->memory_bytes());
}

TEST(MapRegistryTest, ConcurrentPutsAndFieldsKeepTheBound) {
  const Manipulator arm = MakePaperManipulator(3);
  size_t field_bytes = 0;
  {
    MapRegistry sizing(size_t{1} << 30);
    field_bytes = sizing.Field(sizing.Put(Grid(10, 0)).id, arm, false)->memory_bytes();
  }
  // Room for three maps with both their fields, of the 30 the threads use.
  const size_t capacity = 3 * (100 + 2 * field_bytes);
  MapRegistry registry(capacity);
  constexpr int kThreads = 4;
  constexpr int kRounds = 200;
  std::atomic<int> fields{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < kRounds; ++k) {
        const MapRegistry::PutResult put = registry.Put(Grid(10, (t * 7 + k) % 30));
        const auto field = registry.Field(put.id, arm, k % 2 == 0);
        // nullptr only when another thread evicted the map in between.
        if (field != nullptr) {
          EXPECT_EQ(field->num_modules(), arm.num_modules());
          ++fields;
        }
        EXPECT_LE(registry.stats().bytes, capacity);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_GT(fields.load(), 0);
  const MapRegistry::Stats stats = registry.stats();
  EXPECT_LE(stats.bytes, capacity);
  EXPECT_GT(stats.evictions, 0u);
  EXPECT_GE(stats.maps, 1u);
}

}  // namespace
}  // namespace densik::server

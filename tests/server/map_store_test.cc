// The map store (server/map_store.h): maps written to and read back from their files, files
// that do not hash to their name refused and removed, other format versions ignored, the bound
// on disk, and what writers killed mid-write leave behind.
#include "map_store.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "../common/file_bytes.h"
#include "densik/wire/digest.h"

namespace densik::server {
namespace {

using test::ReadFileBytes;
using test::WriteFileBytes;

// Offsets in a version 1 file (map_store.cc's Header).
constexpr size_t kVersionOffset = 8;
constexpr size_t kIdOffset = 16;

// A folder of its own per test, removed afterwards.
class MapStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("densik-map-store-unit-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A 40 x 40 grid with a pattern of occupied cells that depends on `seed`.
  static OccupancyGrid Grid(int seed, double yaw = 0.0) {
    std::vector<uint8_t> cells(40 * 40);
    for (size_t k = 0; k < cells.size(); ++k) cells[k] = (k * 7 + seed) % 5 == 0 ? 1 : 0;
    return OccupancyGrid({-1.5 + seed, 2.25}, 0.1, 40, 40, std::move(cells), false, yaw);
  }
  std::set<std::string> Files() const {
    std::set<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir_)) {
      names.insert(e.path().filename().string());
    }
    return names;
  }

  std::filesystem::path dir_;
  const RequestLimits limits_{};
};

void ExpectSameGrid(const OccupancyGrid& a, const OccupancyGrid& b) {
  EXPECT_EQ(a.origin(), b.origin());
  EXPECT_EQ(a.resolution(), b.resolution());
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  EXPECT_EQ(a.yaw(), b.yaw());
  EXPECT_EQ(a.cells(), b.cells());
}

TEST_F(MapStoreTest, AStoredMapLoadsBackIdenticalInANewStore) {
  const OccupancyGrid grid = Grid(1, 0.25);
  const Digest id = wire::GridDigest(grid);
  {
    MapStore store(dir_, 1 << 20);  // creates the missing folder
    ASSERT_TRUE(store.Store(id, grid));
    EXPECT_EQ(store.stats().stored, 1u);
    EXPECT_EQ(Files(), std::set<std::string>{wire::ToHex(id) + ".map"});
  }
  MapStore reopened(dir_, 1 << 20);  // a restarted server
  EXPECT_EQ(reopened.stats().files, 1u);
  EXPECT_EQ(reopened.stats().bytes, std::filesystem::file_size(MapStore::PathOf(dir_, id)));
  const MapLoadResult loaded = reopened.Load(id, limits_);
  ASSERT_EQ(loaded.status, MapFileStatus::kLoaded) << loaded.detail;
  ASSERT_TRUE(loaded.grid.has_value());
  ExpectSameGrid(*loaded.grid, grid);
  EXPECT_EQ(wire::GridDigest(*loaded.grid), id);  // recomputed here, not trusted
  EXPECT_EQ(reopened.stats().loaded, 1u);

  // A map never stored is missing, and nothing is removed for it.
  const MapLoadResult missing = reopened.Load(wire::GridDigest(Grid(2)), limits_);
  EXPECT_EQ(missing.status, MapFileStatus::kMissing);
  EXPECT_EQ(reopened.stats().files, 1u);
}

TEST_F(MapStoreTest, StoringAMapTwiceWritesItOnce) {
  MapStore store(dir_, 1 << 20);
  const OccupancyGrid grid = Grid(3);
  const Digest id = wire::GridDigest(grid);
  ASSERT_TRUE(store.Store(id, grid));
  ASSERT_TRUE(store.Store(id, grid));
  EXPECT_EQ(store.stats().stored, 1u);
  EXPECT_EQ(store.stats().files, 1u);
  // Removed behind the store's back: written again.
  std::filesystem::remove(MapStore::PathOf(dir_, id));
  ASSERT_TRUE(store.Store(id, grid));
  EXPECT_EQ(store.stats().stored, 2u);
  EXPECT_TRUE(std::filesystem::exists(MapStore::PathOf(dir_, id)));
}

TEST_F(MapStoreTest, ACorruptedFileIsRefusedAndRemoved) {
  const OccupancyGrid grid = Grid(4);
  const Digest id = wire::GridDigest(grid);
  MapStore(dir_, 1 << 20).Store(id, grid);
  const std::filesystem::path path = MapStore::PathOf(dir_, id);
  std::string bytes = ReadFileBytes(path);
  bytes[bytes.size() - 10] ^= 1;  // a cell (the last field of the grid): 0 <-> 1
  WriteFileBytes(path, bytes);

  MapStore store(dir_, 1 << 20);
  const MapLoadResult r = store.Load(id, limits_);
  EXPECT_EQ(r.status, MapFileStatus::kRefused);
  EXPECT_FALSE(r.grid.has_value());
  EXPECT_NE(r.detail.find("hashes to"), std::string::npos) << r.detail;
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_EQ(store.stats().refused, 1u);
  EXPECT_EQ(store.stats().files, 0u);
  EXPECT_EQ(store.Load(id, limits_).status, MapFileStatus::kMissing);
}

TEST_F(MapStoreTest, ARenamedFileIsRefusedAndRemoved) {
  const OccupancyGrid grid = Grid(5);
  const Digest id = wire::GridDigest(grid);
  const Digest other = wire::GridDigest(Grid(6));
  MapStore(dir_, 1 << 20).Store(id, grid);
  std::filesystem::rename(MapStore::PathOf(dir_, id), MapStore::PathOf(dir_, other));
  {
    MapStore store(dir_, 1 << 20);
    const MapLoadResult r = store.Load(other, limits_);
    EXPECT_EQ(r.status, MapFileStatus::kRefused) << r.detail;
    EXPECT_FALSE(std::filesystem::exists(MapStore::PathOf(dir_, other)));
  }
  // Renamed with its header's id rewritten to match: the content still hashes to the old name.
  MapStore(dir_, 1 << 20).Store(id, grid);
  std::string bytes = ReadFileBytes(MapStore::PathOf(dir_, id));
  std::memcpy(bytes.data() + kIdOffset, other.data(), other.size());
  std::filesystem::remove(MapStore::PathOf(dir_, id));
  WriteFileBytes(MapStore::PathOf(dir_, other), bytes);
  MapStore store(dir_, 1 << 20);
  const MapLoadResult r = store.Load(other, limits_);
  EXPECT_EQ(r.status, MapFileStatus::kRefused);
  EXPECT_NE(r.detail.find("hashes to " + wire::ToHex(id)), std::string::npos) << r.detail;
  EXPECT_FALSE(std::filesystem::exists(MapStore::PathOf(dir_, other)));
  EXPECT_EQ(store.stats().refused, 1u);
}

TEST_F(MapStoreTest, TruncatedAndForeignFilesAreRefusedAndRemoved) {
  const OccupancyGrid grid = Grid(7);
  const Digest id = wire::GridDigest(grid);
  const std::filesystem::path path = MapStore::PathOf(dir_, id);
  for (const size_t keep : {size_t{0}, size_t{20}, size_t{60}, size_t{500}}) {
    SCOPED_TRACE(keep);
    MapStore(dir_, 1 << 20).Store(id, grid);
    WriteFileBytes(path, ReadFileBytes(path).substr(0, keep));
    MapStore store(dir_, 1 << 20);
    EXPECT_EQ(store.Load(id, limits_).status, MapFileStatus::kRefused);
    EXPECT_FALSE(std::filesystem::exists(path));
  }
  WriteFileBytes(path, std::string(4096, 'x'));  // not a map file at all
  MapStore store(dir_, 1 << 20);
  const MapLoadResult r = store.Load(id, limits_);
  EXPECT_EQ(r.status, MapFileStatus::kRefused);
  EXPECT_NE(r.detail.find("not a densik map file"), std::string::npos) << r.detail;
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST_F(MapStoreTest, AFileOverTheLimitsIsRefusedAsAnUploadWouldBe) {
  const OccupancyGrid grid = Grid(8);
  const Digest id = wire::GridDigest(grid);
  MapStore store(dir_, 1 << 20);
  store.Store(id, grid);
  RequestLimits lowered;
  lowered.max_grid_cells = 1000;  // the grid has 1,600
  const MapLoadResult r = store.Load(id, lowered);
  EXPECT_EQ(r.status, MapFileStatus::kRefused);
  EXPECT_NE(r.detail.find("--max-grid-cells"), std::string::npos) << r.detail;
}

TEST_F(MapStoreTest, AFileOfAnotherFormatVersionIsIgnoredAndKept) {
  const OccupancyGrid grid = Grid(9);
  const Digest id = wire::GridDigest(grid);
  const std::filesystem::path path = MapStore::PathOf(dir_, id);
  MapStore(dir_, 1 << 20).Store(id, grid);
  std::string bytes = ReadFileBytes(path);
  const uint32_t next_version = 2;
  std::memcpy(bytes.data() + kVersionOffset, &next_version, sizeof(next_version));
  WriteFileBytes(path, bytes);

  MapStore store(dir_, 1 << 20);
  const MapLoadResult r = store.Load(id, limits_);
  EXPECT_EQ(r.status, MapFileStatus::kOtherVersion) << r.detail;
  EXPECT_FALSE(r.grid.has_value());
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_EQ(ReadFileBytes(path), bytes);
  EXPECT_EQ(store.stats().refused, 0u);
  // An upload of the map replaces it with a file of this version.
  ASSERT_TRUE(store.Store(id, grid));
  EXPECT_EQ(store.Load(id, limits_).status, MapFileStatus::kLoaded);
}

TEST_F(MapStoreTest, TheLeastRecentlyUsedFilesGoFirst) {
  const OccupancyGrid a = Grid(10), b = Grid(11), c = Grid(12);
  const Digest ia = wire::GridDigest(a), ib = wire::GridDigest(b), ic = wire::GridDigest(c);
  size_t file_bytes = 0;
  {
    MapStore probe(dir_ / "probe", 1 << 20);
    probe.Store(ia, a);
    file_bytes = probe.stats().bytes;
  }
  std::filesystem::remove_all(dir_ / "probe");
  ASSERT_GT(file_bytes, 1600u);
  const size_t capacity = 2 * file_bytes + file_bytes / 2;  // two files fit, not three
  {
    MapStore store(dir_, capacity);
    ASSERT_TRUE(store.Store(ia, a));
    ASSERT_TRUE(store.Store(ib, b));
    ASSERT_EQ(store.Load(ia, limits_).status, MapFileStatus::kLoaded);  // a: recently used
    ASSERT_TRUE(store.Store(ic, c));                                    // b goes
    EXPECT_EQ(store.stats().evictions, 1u);
    EXPECT_EQ(store.stats().files, 2u);
    EXPECT_LE(store.stats().bytes, capacity);
    EXPECT_TRUE(std::filesystem::exists(MapStore::PathOf(dir_, ia)));
    EXPECT_FALSE(std::filesystem::exists(MapStore::PathOf(dir_, ib)));
    EXPECT_TRUE(std::filesystem::exists(MapStore::PathOf(dir_, ic)));
  }
  // A restart with a smaller bound keeps the most recently written or read file (by the
  // files' modification times): c, written after a was last read.
  std::filesystem::last_write_time(
      MapStore::PathOf(dir_, ia),
      std::filesystem::last_write_time(MapStore::PathOf(dir_, ic)) - std::chrono::seconds(10));
  MapStore smaller(dir_, file_bytes + file_bytes / 2);
  EXPECT_EQ(smaller.stats().files, 1u);
  EXPECT_FALSE(std::filesystem::exists(MapStore::PathOf(dir_, ia)));
  EXPECT_TRUE(std::filesystem::exists(MapStore::PathOf(dir_, ic)));

  // A map alone over the bound is not written.
  MapStore tiny(dir_ / "tiny", 100);
  EXPECT_FALSE(tiny.Store(ia, a));
  EXPECT_FALSE(std::filesystem::exists(MapStore::PathOf(dir_ / "tiny", ia)));
}

// A pid that no process has any more: a child that has exited and been reaped.
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

TEST_F(MapStoreTest, AWriteLeavesNoPartialFileAndKilledWritersTemporariesAreRemoved) {
  const OccupancyGrid grid = Grid(13);
  const Digest id = wire::GridDigest(grid);
  const std::filesystem::path path = MapStore::PathOf(dir_, id);
  std::filesystem::create_directories(dir_);
  // What a writer killed mid-write leaves: its temporary file, never a partial final file.
  const std::filesystem::path killed =
      path.string() + ".tmp." + std::to_string(static_cast<long>(DeadPid()));
  WriteFileBytes(killed, "DENSIKMP partial");
  // A live writer's (this process stands in for another server sharing the folder) stays.
  const std::filesystem::path live = dir_ / ("other.map.tmp." + std::to_string(::getppid()));
  WriteFileBytes(live, "being written");
  // Not a map file: ignored, neither listed nor removed.
  WriteFileBytes(dir_ / "README", "hello");

  MapStore store(dir_, 1 << 20);
  EXPECT_FALSE(std::filesystem::exists(killed));
  EXPECT_TRUE(std::filesystem::exists(live));
  EXPECT_EQ(store.stats().files, 0u);
  EXPECT_EQ(store.Load(id, limits_).status, MapFileStatus::kMissing);

  ASSERT_TRUE(store.Store(id, grid));
  // The write's own temporary file is gone: only the final file was added.
  EXPECT_EQ(Files(),
            (std::set<std::string>{path.filename().string(), live.filename().string(), "README"}));
  EXPECT_EQ(store.Load(id, limits_).status, MapFileStatus::kLoaded);
}

}  // namespace
}  // namespace densik::server

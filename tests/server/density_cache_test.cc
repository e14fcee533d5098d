#include "density_cache.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "../common/file_bytes.h"
#include "../common/identical_densities.h"
#include "densik/density.h"
#include "densik/manipulator.h"

namespace densik::server {
namespace {

using test::ReadFileBytes;
using test::WriteFileBytes;

// A folder of its own per test, removed afterwards.
class DensityCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("densik-density-cache-unit-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  const Manipulator arm_ = MakePaperManipulator(5);
  const DensityGridSpec spec_{};
  std::filesystem::path dir_;
};

TEST_F(DensityCacheTest, StoredDensitiesLoadBackIdentical) {
  const SectionDensities built = SectionDensities::Build(arm_, spec_);
  StoreDensityCache(dir_, arm_, built);  // creates the missing folder
  EXPECT_TRUE(std::filesystem::exists(DensityCachePath(dir_, arm_)));

  const CacheLoadResult loaded = LoadDensityCache(dir_, arm_, spec_);
  ASSERT_EQ(loaded.status, CacheStatus::kLoaded) << loaded.detail;
  ASSERT_TRUE(loaded.densities.has_value());
  test::ExpectIdenticalDensities(*loaded.densities, built);
}

TEST_F(DensityCacheTest, ACorruptedFileIsRefused) {
  StoreDensityCache(dir_, arm_, SectionDensities::Build(arm_, spec_));
  const std::filesystem::path path = DensityCachePath(dir_, arm_);
  std::string bytes = ReadFileBytes(path);
  bytes[bytes.size() - 10] ^= 0x20;  // a payload byte: the checksum no longer matches
  WriteFileBytes(path, bytes);
  const CacheLoadResult r = LoadDensityCache(dir_, arm_, spec_);
  EXPECT_EQ(r.status, CacheStatus::kChecksum);
  EXPECT_FALSE(r.densities.has_value());
  EXPECT_FALSE(r.detail.empty());
}

TEST_F(DensityCacheTest, AFileForAnotherGridSpecIsAMismatch) {
  StoreDensityCache(dir_, arm_, SectionDensities::Build(arm_, spec_));
  const DensityGridSpec coarser{.cell_size = 0.2, .orientation_bins = 60};
  const CacheLoadResult r = LoadDensityCache(dir_, arm_, coarser);
  EXPECT_EQ(r.status, CacheStatus::kMismatch);
  EXPECT_FALSE(r.densities.has_value());
}

TEST_F(DensityCacheTest, NoFolderOrNoFileIsMissing) {
  const CacheLoadResult r = LoadDensityCache(dir_, arm_, spec_);
  EXPECT_EQ(r.status, CacheStatus::kMissing);
  EXPECT_FALSE(r.densities.has_value());
}

TEST_F(DensityCacheTest, TemporariesOfDeadWritersAreRemovedOnStore) {
  std::filesystem::create_directories(dir_);
  const std::string file = DensityCachePath(dir_, arm_).filename().string();
  // pid_max is at most 2^22 on Linux: no process has this id.
  const std::filesystem::path dead = dir_ / (file + ".tmp.99999999");
  const std::filesystem::path live = dir_ / (file + ".tmp." + std::to_string(::getppid()));
  const std::filesystem::path unrelated = dir_ / (file + ".tmp.notapid");
  for (const auto& p : {dead, live, unrelated}) WriteFileBytes(p, "partial");
  StoreDensityCache(dir_, arm_, SectionDensities::Build(arm_, spec_));
  EXPECT_FALSE(std::filesystem::exists(dead));
  EXPECT_TRUE(std::filesystem::exists(live));
  EXPECT_TRUE(std::filesystem::exists(unrelated));
}

// The file name ends in the arm's fingerprint, in 16 hex digits.
std::string FingerprintSuffix(const Manipulator& arm) {
  char hex[32];
  std::snprintf(hex, sizeof hex, "-%016llx.densities",
                static_cast<unsigned long long>(ModelFingerprint(arm)));
  return hex;
}

TEST(DensityCachePathTest, ReplacesCharactersOutsideThePortableSet) {
  const Manipulator odd("arm/1 x:y", MakePaperManipulator(2).modules());
  EXPECT_EQ(DensityCachePath("/c", odd), "/c/arm_1_x_y" + FingerprintSuffix(odd));
  const Manipulator hidden(".arm", MakePaperManipulator(2).modules());
  EXPECT_EQ(DensityCachePath("/c", hidden), "/c/_.arm" + FingerprintSuffix(hidden));
  const Manipulator paper = MakePaperManipulator(17);
  EXPECT_EQ(DensityCachePath("/c", paper), "/c/paper-17" + FingerprintSuffix(paper));
}

TEST(DensityCachePathTest, AnArmWhoseModulesChangeGetsAFileOfItsOwn) {
  const Manipulator before("arm", MakePaperManipulator(8).modules());
  std::vector<Module> modules = before.modules();
  modules.back().states.pop_back();
  const Manipulator after("arm", modules);
  EXPECT_NE(DensityCachePath("/c", before), DensityCachePath("/c", after));
  EXPECT_EQ(DensityCachePath("/c", before),
            DensityCachePath("/c", Manipulator("arm", MakePaperManipulator(8).modules())));
}

TEST(DensityConfigDigestTest, ChangesWithTheManipulatorAndTheGridSpec) {
  const Manipulator arm = MakePaperManipulator(4);
  const DensityGridSpec spec;
  EXPECT_EQ(DensityConfigDigest(arm, spec), DensityConfigDigest(MakePaperManipulator(4), spec));
  EXPECT_NE(DensityConfigDigest(arm, spec), DensityConfigDigest(MakePaperManipulator(5), spec));
  EXPECT_NE(DensityConfigDigest(arm, spec),
            DensityConfigDigest(arm, DensityGridSpec{.cell_size = 0.05}));
  EXPECT_NE(DensityConfigDigest(arm, spec),
            DensityConfigDigest(arm, DensityGridSpec{.orientation_bins = 72}));
  const Manipulator renamed("other", arm.modules(), arm.base());
  EXPECT_NE(DensityConfigDigest(arm, spec), DensityConfigDigest(renamed, spec));
}

TEST(CacheStatusNameTest, EveryStatusHasItsOwnName) {
  std::set<std::string> names;
  for (CacheStatus s : {CacheStatus::kLoaded, CacheStatus::kMissing, CacheStatus::kUnreadable,
                        CacheStatus::kTruncated, CacheStatus::kBadHeader, CacheStatus::kMismatch,
                        CacheStatus::kChecksum, CacheStatus::kCorrupt, CacheStatus::kStale}) {
    const std::string name = CacheStatusName(s);
    EXPECT_FALSE(name.empty());
    names.insert(name);
  }
  EXPECT_EQ(names.size(), 9u);
}

}  // namespace
}  // namespace densik::server

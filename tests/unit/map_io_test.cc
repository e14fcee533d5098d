#include "densik/map_io.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "densik/io/map_file.h"
#include "densik/obstacle_map.h"

namespace densik {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

// Runs `load` and expects a FormatError whose message contains every one of `parts`.
void ExpectFormatError(const std::function<void()>& load,
                       std::initializer_list<std::string> parts) {
  try {
    load();
    ADD_FAILURE() << "no FormatError thrown";
  } catch (const FormatError& e) {
    const std::string message = e.what();
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos)
          << "message '" << message << "' does not mention '" << part << "'";
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

// Each test gets a fresh folder under the system's temporary directory, removed afterwards.
class MapIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device entropy;
    const std::string name = std::string("densik_map_io_") +
                             ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                             std::to_string(entropy());
    dir_ = fs::temp_directory_path() / name;
    ASSERT_TRUE(fs::create_directories(dir_));
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  fs::path Write(const std::string& name, const std::string& bytes) const {
    const fs::path path = dir_ / name;
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    EXPECT_TRUE(out.good()) << path;
    return path;
  }

  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

TEST_F(MapIoTest, LoadsTargetsCsv) {
  const fs::path path =
      Write("targets.csv", "x,y,theta\n0,0,-3.1415926535897931\n1.5, -2 ,0.5\n\n18,12,1e-1\r\n");
  const std::vector<Pose2> targets = LoadTargetsCsv(path);
  ASSERT_EQ(targets.size(), 3u);
  EXPECT_DOUBLE_EQ(targets[0].x(), 0.0);
  EXPECT_DOUBLE_EQ(targets[0].theta(), -kPi);
  EXPECT_DOUBLE_EQ(targets[1].x(), 1.5);
  EXPECT_DOUBLE_EQ(targets[1].y(), -2.0);
  EXPECT_DOUBLE_EQ(targets[1].theta(), 0.5);
  EXPECT_DOUBLE_EQ(targets[2].x(), 18.0);
  EXPECT_DOUBLE_EQ(targets[2].y(), 12.0);
  EXPECT_DOUBLE_EQ(targets[2].theta(), 0.1);
  EXPECT_TRUE(LoadTargetsCsv(Write("header.csv", "x,y,theta\n")).empty());
}

TEST_F(MapIoTest, RejectsBadTargetFiles) {
  ExpectFormatError([&] { LoadTargetsCsv(dir() / "none.csv"); }, {"none.csv"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("empty.csv", "")); }, {"empty.csv"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("two.csv", "x,y,theta\n1,2,3\n1,2\n")); },
                    {"two.csv", "line 3"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("four.csv", "x,y,theta\n1,2,3,4\n")); },
                    {"four.csv", "line 2"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("word.csv", "x,y,theta\n1,two,3\n")); },
                    {"word.csv", "line 2", "y"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("nan.csv", "x,y,theta\n1,nan,0\n")); },
                    {"nan.csv", "line 2"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("nan2.csv", "x,y,theta\n1,2,NaN\n")); },
                    {"nan2.csv", "theta"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("inf.csv", "x,y,theta\ninf,0,0\n")); },
                    {"inf.csv", "line 2"});
  ExpectFormatError([&] { LoadTargetsCsv(Write("empty_field.csv", "x,y,theta\n1,,0\n")); },
                    {"empty_field.csv"});
}

TEST_F(MapIoTest, LoadsPathsCsv) {
  const std::vector<std::vector<Pose2>> paths = LoadPathsCsv(
      Write("paths.csv", "path,step,x,y,theta\n0,0,1,2,0.5\n0,1,1.1,2,0.5\n\n7,0,-3,4,-1\n"));
  ASSERT_EQ(paths.size(), 2u);
  ASSERT_EQ(paths[0].size(), 2u);
  ASSERT_EQ(paths[1].size(), 1u);
  EXPECT_DOUBLE_EQ(paths[0][1].x(), 1.1);
  EXPECT_DOUBLE_EQ(paths[1][0].y(), 4.0);
  EXPECT_DOUBLE_EQ(paths[1][0].theta(), -1.0);
  EXPECT_TRUE(LoadPathsCsv(Write("header.csv", "path,step,x,y,theta\n")).empty());
}

TEST_F(MapIoTest, RejectsBadPathFiles) {
  ExpectFormatError([&] { LoadPathsCsv(Write("skip.csv", "h\n0,0,1,2,3\n0,2,1,2,3\n")); },
                    {"skip.csv", "line 3", "step"});
  ExpectFormatError([&] { LoadPathsCsv(Write("start.csv", "h\n0,1,1,2,3\n")); },
                    {"start.csv", "line 2", "step"});
  ExpectFormatError([&] { LoadPathsCsv(Write("half.csv", "h\n0.5,0,1,2,3\n")); },
                    {"half.csv", "whole"});
  ExpectFormatError([&] { LoadPathsCsv(Write("short.csv", "h\n0,0,1,2\n")); },
                    {"short.csv", "line 2", "path,step,x,y,theta"});
  ExpectFormatError([&] { LoadPathsCsv(Write("nan.csv", "h\n0,0,1,nan,3\n")); }, {"nan.csv", "y"});
}

TEST(BenchmarkDataTest, Map1000HasTheDocumentedShape) {
  const OccupancyGrid grid =
      io::LoadMapServerMap(fs::path(DENSIK_TEST_DATA_DIR) / "bench" / "map_1000.yaml");
  EXPECT_EQ(grid.width(), 200);
  EXPECT_EQ(grid.height(), 190);
  EXPECT_DOUBLE_EQ(grid.resolution(), 0.1);
  EXPECT_DOUBLE_EQ(grid.origin().x(), -1.0);
  EXPECT_DOUBLE_EQ(grid.origin().y(), -6.0);
  EXPECT_FALSE(grid.outside_occupied());
  const int64_t occupied = grid.CountOccupied();
  EXPECT_GT(occupied, 0);
  EXPECT_LT(occupied, 0.3 * 200 * 190);
  // 8 to 15 discs of radius 0.3-1.0: at least 8 * pi 0.3^2 / 0.01 ~ 226 cells minus edge
  // effects, at most 15 * pi / 0.01 ~ 4712.
  EXPECT_GT(occupied, 100);
  EXPECT_LT(occupied, 4800);
  // No disc comes within 0.2 of the base.
  for (double x = -0.2; x <= 0.2; x += 0.05) {
    for (double y = -0.2; y <= 0.2; y += 0.05) EXPECT_FALSE(grid.OccupiedAt({x, y}));
  }
  // Everything occupied lies over the circle field's placement box widened by the largest
  // radius: 0 <= x <= 18, -1 <= y <= 12, plus 1.
  for (int iy = 0; iy < grid.height(); ++iy) {
    for (int ix = 0; ix < grid.width(); ++ix) {
      if (!grid.Occupied(ix, iy)) continue;
      const Eigen::Vector2d c = grid.CellCenter(ix, iy);
      EXPECT_GE(c.x(), -1.0);
      EXPECT_LE(c.x(), 19.0);
      EXPECT_GE(c.y(), -2.0);
    }
  }
}

TEST(BenchmarkDataTest, TargetsAreThe20By14By30Grid) {
  const std::vector<Pose2> targets =
      LoadTargetsCsv(fs::path(DENSIK_TEST_DATA_DIR) / "bench" / "targets.csv");
  ASSERT_EQ(targets.size(), 8400u);
  std::set<std::tuple<long, long, long>> seen;
  for (const Pose2& t : targets) {
    const double i = t.x() * 19.0 / 18.0, j = t.y() * 13.0 / 12.0,
                 k = (t.theta() + kPi) * 30.0 / (2 * kPi);
    ASSERT_NEAR(i, std::round(i), 1e-9);
    ASSERT_NEAR(j, std::round(j), 1e-9);
    ASSERT_NEAR(k, std::round(k), 1e-9);
    seen.emplace(std::lround(i), std::lround(j), std::lround(k));
  }
  EXPECT_EQ(seen.size(), 8400u);
  EXPECT_EQ(std::get<0>(*seen.begin()), 0);
  EXPECT_EQ(std::get<0>(*seen.rbegin()), 19);
  for (const auto& [i, j, k] : seen) {
    ASSERT_TRUE(i >= 0 && i < 20 && j >= 0 && j < 14 && k >= 0 && k < 30) << i << j << k;
  }
}

}  // namespace
}  // namespace densik

namespace densik {
namespace {

TEST(CanonicalGridBytesTest, NormalizesCellsAndSignedZero) {
  const OccupancyGrid a({-0.0, 1.5}, 0.25, 2, 1, {0, 7});
  const OccupancyGrid b({0.0, 1.5}, 0.25, 2, 1, {0, 1});
  EXPECT_EQ(CanonicalGridBytes(a), CanonicalGridBytes(b));
  const std::vector<uint8_t> bytes = CanonicalGridBytes(b);
  const std::string tag = "densik.v1.OccupancyGrid\n";
  ASSERT_EQ(bytes.size(), tag.size() + 3 * 8 + 2 * 4 + 2);
  EXPECT_TRUE(std::equal(tag.begin(), tag.end(), bytes.begin()));
  EXPECT_EQ(bytes.back(), 1);
  const OccupancyGrid c({0.0, 1.5}, 0.25, 1, 2, {0, 1});  // same cells, other shape
  EXPECT_NE(CanonicalGridBytes(c), CanonicalGridBytes(b));
}

}  // namespace
}  // namespace densik

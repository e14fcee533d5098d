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

  // A map_server YAML next to an image file.
  fs::path WriteMap(const std::string& name, const std::string& image_name,
                    const std::string& image_bytes, const std::string& extra_yaml = "",
                    const std::string& origin = "[0.0, 0.0, 0.0]",
                    const std::string& resolution = "0.1") const {
    Write(image_name, image_bytes);
    return Write(name + ".yaml", "image: " + image_name + "\nresolution: " + resolution +
                                     "\norigin: " + origin + "\n" + extra_yaml);
  }

  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

std::string Bytes(std::initializer_list<int> values) {
  std::string s;
  for (int v : values) s.push_back(static_cast<char>(static_cast<unsigned char>(v)));
  return s;
}

// Cell occupancy of a grid, top row (largest iy) first, as in the image.
std::vector<std::vector<int>> RowsFromTop(const OccupancyGrid& grid) {
  std::vector<std::vector<int>> rows;
  for (int iy = grid.height() - 1; iy >= 0; --iy) {
    std::vector<int> row;
    for (int ix = 0; ix < grid.width(); ++ix) row.push_back(grid.Occupied(ix, iy) ? 1 : 0);
    rows.push_back(row);
  }
  return rows;
}

TEST(PgmTest, ParsesAsciiWithComments) {
  const GrayImage image = ParsePgm(
      "P2\n# created by hand\n3 # width\n2\n# max follows\n255\n0 128 255\n# in the raster\n"
      "10\t20\n30\n",
      "ascii.pgm");
  EXPECT_EQ(image.width, 3);
  EXPECT_EQ(image.height, 2);
  EXPECT_EQ(image.max_value, 255);
  EXPECT_EQ(image.pixels, (std::vector<uint16_t>{0, 128, 255, 10, 20, 30}));
}

TEST(PgmTest, ParsesBinaryEightBit) {
  const GrayImage image =
      ParsePgm("P5\n# binary\n3 2\n255\n" + Bytes({0, 128, 255, 1, 35, 254}), "binary8.pgm");
  EXPECT_EQ(image.width, 3);
  EXPECT_EQ(image.height, 2);
  EXPECT_EQ(image.max_value, 255);
  EXPECT_EQ(image.pixels, (std::vector<uint16_t>{0, 128, 255, 1, 35, 254}));
  // A raster byte equal to '#' or white space is data, not a comment.
  const GrayImage tricky = ParsePgm("P5 2 1 255\n" + Bytes({'#', '\n'}), "tricky.pgm");
  EXPECT_EQ(tricky.pixels, (std::vector<uint16_t>{'#', '\n'}));
}

TEST(PgmTest, ParsesBinarySixteenBitBigEndian) {
  // Max value above 255: two bytes per pixel, most significant first.
  const GrayImage image = ParsePgm(
      "P5\n2 2\n1000\n" + Bytes({0x00, 0x00, 0x03, 0xE8, 0x03, 0x24, 0x01, 0x5E}), "binary16.pgm");
  EXPECT_EQ(image.max_value, 1000);
  EXPECT_EQ(image.pixels, (std::vector<uint16_t>{0, 1000, 804, 350}));
  const GrayImage full = ParsePgm("P5 1 1 65535\n" + Bytes({0xFF, 0xFE}), "full.pgm");
  EXPECT_EQ(full.pixels, (std::vector<uint16_t>{65534}));
}

TEST(PgmTest, RejectsMalformedImages) {
  ExpectFormatError(
      [] {
        ParsePgm("P6\n2 2\n255\n" + Bytes({0, 0, 0, 0}), "magic.pgm");
      },
      {"magic.pgm", "magic"});
  ExpectFormatError([] { ParsePgm("", "empty.pgm"); }, {"empty.pgm"});
  ExpectFormatError([] { ParsePgm("P5\n4 4\n255\n" + std::string(10, 'x'), "short.pgm"); },
                    {"short.pgm", "truncated"});
  ExpectFormatError([] { ParsePgm("P5\n4 4\n1000\n" + std::string(31, 'x'), "short16.pgm"); },
                    {"short16.pgm", "truncated"});
  ExpectFormatError([] { ParsePgm("P5\n4 4\n255", "noraster.pgm"); }, {"noraster.pgm"});
  ExpectFormatError([] { ParsePgm("P2\n2 2\n255\n1 2 3", "short.pgm"); }, {"short.pgm", "pixel"});
  ExpectFormatError([] { ParsePgm("P2\n2 1\n100\n50 101\n", "above.pgm"); }, {"above.pgm"});
  ExpectFormatError(
      [] {
        ParsePgm("P5\n2 1\n100\n" + Bytes({50, 101}), "above5.pgm");
      },
      {"above5.pgm"});
  ExpectFormatError([] { ParsePgm("P2\n2 1\n0\n0 0\n", "max0.pgm"); }, {"max0.pgm", "max"});
  ExpectFormatError([] { ParsePgm("P2\n2 1\n70000\n0 0\n", "max.pgm"); }, {"max.pgm", "max"});
  ExpectFormatError([] { ParsePgm("P2\n-2 1\n255\n0 0\n", "neg.pgm"); }, {"neg.pgm", "width"});
  ExpectFormatError([] { ParsePgm("P2\nabc 1\n255\n0\n", "nan.pgm"); }, {"nan.pgm", "width"});
}

TEST(PgmTest, RejectsHeadersAboveThePixelLimitWithoutReadingThem) {
  // 10000 x 10000 = 1e8 pixels > 2^26: refused from the header alone.
  ASSERT_GT(int64_t{10000} * 10000, kMaxImagePixels);
  ExpectFormatError([] { ParsePgm("P5\n10000 10000\n255\n", "huge.pgm"); }, {"huge.pgm"});
  ExpectFormatError([] { ParsePgm("P2\n10000 10000\n255\n", "huge2.pgm"); }, {"huge2.pgm"});
  // One dimension alone beyond the limit, and beyond int.
  ExpectFormatError([] { ParsePgm("P5\n70000000 1\n255\n", "wide.pgm"); }, {"wide.pgm", "width"});
  ExpectFormatError([] { ParsePgm("P5\n1 99999999999\n255\n", "tall.pgm"); },
                    {"tall.pgm", "height"});
  // Exactly at the limit is a size question, not a format error: only the raster is short.
  ExpectFormatError([] { ParsePgm("P5\n8192 8192\n255\n", "limit.pgm"); },
                    {"limit.pgm", "truncated"});
}

TEST(YamlTest, ParsesKeysCommentsAndQuotes) {
  const MapMetadata meta = ParseMapYaml(
      "---\n# a map\nimage: \"my map.pgm\"  # quoted\nresolution: 0.05\n"
      "origin: [-1.5, 2.25, 0.0]\nnegate: 1\noccupied_thresh: 0.7\nfree_thresh: 0.2\n"
      "mode: trinary\nname: lab\n",
      "meta.yaml");
  EXPECT_EQ(meta.image, "my map.pgm");
  EXPECT_DOUBLE_EQ(meta.resolution, 0.05);
  EXPECT_DOUBLE_EQ(meta.origin.x(), -1.5);
  EXPECT_DOUBLE_EQ(meta.origin.y(), 2.25);
  EXPECT_DOUBLE_EQ(meta.origin_yaw, 0.0);
  EXPECT_TRUE(meta.negate);
  EXPECT_DOUBLE_EQ(meta.occupied_thresh, 0.7);
  EXPECT_DOUBLE_EQ(meta.free_thresh, 0.2);
  const MapMetadata defaults = ParseMapYaml("image: m.pgm\nresolution: 1\norigin: [0,0,0]\n");
  EXPECT_FALSE(defaults.negate);
  EXPECT_DOUBLE_EQ(defaults.occupied_thresh, 0.65);
  EXPECT_DOUBLE_EQ(defaults.free_thresh, 0.196);
}

TEST(YamlTest, RejectsBadOrMissingFieldsNamingTheField) {
  const std::string base = "image: m.pgm\n";
  ExpectFormatError([&] { ParseMapYaml(base + "origin: [0, 0, 0]\n", "nores.yaml"); },
                    {"nores.yaml", "resolution"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: abc\norigin: [0, 0, 0]\n", "a.yaml"); },
                    {"a.yaml", "resolution", "abc"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: 0.1x\norigin: [0, 0, 0]\n", "b.yaml"); },
                    {"b.yaml", "resolution"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: -0.1\norigin: [0, 0, 0]\n", "c.yaml"); },
                    {"c.yaml", "resolution"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: 0\norigin: [0, 0, 0]\n", "d.yaml"); },
                    {"d.yaml", "resolution"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: nan\norigin: [0, 0, 0]\n", "e.yaml"); },
                    {"e.yaml", "resolution"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: 0.1\norigin: [1.0, 2.0]\n", "f.yaml"); },
                    {"f.yaml", "origin"});
  ExpectFormatError(
      [&] { ParseMapYaml(base + "resolution: 0.1\norigin: [1, 2, 0, 4]\n", "g.yaml"); },
      {"g.yaml", "origin"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: 0.1\norigin: [1, x, 0]\n", "h.yaml"); },
                    {"h.yaml", "origin"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: 0.1\norigin: 1, 2, 0\n", "i.yaml"); },
                    {"i.yaml", "origin"});
  ExpectFormatError([&] { ParseMapYaml(base + "resolution: 0.1\n", "j.yaml"); },
                    {"j.yaml", "origin"});
  ExpectFormatError([&] { ParseMapYaml("resolution: 0.1\norigin: [0, 0, 0]\n", "k.yaml"); },
                    {"k.yaml", "image"});
  ExpectFormatError(
      [&] { ParseMapYaml(base + "resolution: 0.1\norigin: [0, 0, 0.5]\n", "yaw.yaml"); },
      {"yaw.yaml", "yaw"});
  ExpectFormatError(
      [&] { ParseMapYaml(base + "resolution: 0.1\norigin: [0, 0, 0]\nnegate: 2\n", "n.yaml"); },
      {"n.yaml", "negate"});
  ExpectFormatError(
      [&] {
        ParseMapYaml(base + "resolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.7\n", "t.yaml");
      },
      {"t.yaml", "thresh"});
  ExpectFormatError(
      [&] {
        ParseMapYaml(base + "resolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n", "u.yaml");
      },
      {"u.yaml", "thresh"});
  ExpectFormatError([&] { ParseMapYaml(base + "just words\n", "w.yaml"); }, {"w.yaml", "line 2"});
}

TEST_F(MapIoTest, TopImageRowIsTheHighestGridRow) {
  // p = (255 - v) / 255 with the default thresholds 0.65 / 0.196:
  //   0 -> 1.0 occupied; 128 -> 0.498 unknown, counted occupied; 254 -> 0.004 free;
  //   210 -> 0.176 free; 89 -> 0.651 occupied; 255 -> 0 free.
  const fs::path yaml =
      WriteMap("rows", "rows.pgm", "P2\n3 2\n255\n0 128 254\n210 89 255\n", "negate: 0\n");
  const OccupancyGrid grid = LoadMapServerMap(yaml);
  ASSERT_EQ(grid.width(), 3);
  ASSERT_EQ(grid.height(), 2);
  EXPECT_EQ(RowsFromTop(grid), (std::vector<std::vector<int>>{{1, 1, 0}, {0, 1, 0}}));
  // Row-major cells, index = ix + iy * width, iy = 0 the bottom image row.
  EXPECT_EQ(grid.cells(), (std::vector<uint8_t>{0, 1, 0, 1, 1, 0}));
  EXPECT_FALSE(grid.outside_occupied());
}

TEST_F(MapIoTest, ThresholdsAreInclusiveForOccupiedAndUnknownCountsAsOccupied) {
  // 16-bit image with max 1000: p = (1000 - v) / 1000 exactly at the thresholds.
  //   350 -> 0.65 (= occupied_thresh) occupied; 351 -> 0.649 unknown -> occupied;
  //   804 -> 0.196 (= free_thresh, not below it) unknown -> occupied; 805 -> 0.195 free.
  const std::string raster = Bytes({0x01, 0x5E, 0x01, 0x5F, 0x03, 0x24, 0x03, 0x25});
  const fs::path yaml = WriteMap("thresh", "thresh.pgm", "P5\n4 1\n1000\n" + raster,
                                 "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  const OccupancyGrid grid = LoadMapServerMap(yaml);
  EXPECT_EQ(RowsFromTop(grid), (std::vector<std::vector<int>>{{1, 1, 1, 0}}));

  // Custom thresholds, 8-bit binary image.
  const fs::path custom =
      WriteMap("custom", "custom.pgm", "P5\n4 1\n255\n" + Bytes({0, 100, 200, 250}),
               "occupied_thresh: 0.9\nfree_thresh: 0.1\n");
  // p = 1.0 occupied, 0.608 unknown, 0.216 unknown, 0.0196 free.
  EXPECT_EQ(RowsFromTop(LoadMapServerMap(custom)), (std::vector<std::vector<int>>{{1, 1, 1, 0}}));
  const fs::path wide = WriteMap("wide", "wide.pgm", "P5\n4 1\n255\n" + Bytes({0, 100, 200, 250}),
                                 "occupied_thresh: 0.5\nfree_thresh: 0.5\n");
  // No unknown band: p >= 0.5 occupied, below free.
  EXPECT_EQ(RowsFromTop(LoadMapServerMap(wide)), (std::vector<std::vector<int>>{{1, 1, 0, 0}}));
}

TEST_F(MapIoTest, NegateReadsBrightPixelsAsOccupied) {
  const std::string image = "P2\n4 1\n255\n0 40 128 255\n";
  // negate 0: p = 1, 0.843, 0.498, 0 -> occupied, occupied, unknown (occupied), free.
  EXPECT_EQ(RowsFromTop(LoadMapServerMap(WriteMap("plain", "plain.pgm", image, "negate: 0\n"))),
            (std::vector<std::vector<int>>{{1, 1, 1, 0}}));
  // negate 1: p = v / 255 = 0, 0.157, 0.502, 1 -> free, free, unknown (occupied), occupied.
  EXPECT_EQ(RowsFromTop(LoadMapServerMap(WriteMap("neg", "neg.pgm", image, "negate: 1\n"))),
            (std::vector<std::vector<int>>{{0, 0, 1, 1}}));
}

TEST_F(MapIoTest, OriginAndResolutionPlaceTheCells) {
  // 4 x 3 image, one occupied pixel in the top row, third column (ix 2, iy 2).
  const fs::path yaml = WriteMap("offset", "offset.pgm",
                                 "P2\n4 3\n255\n255 255 0 255\n255 255 255 255\n255 255 255 255\n",
                                 "", "[2.0, -1.5, 0.0]", "0.5");
  const OccupancyGrid grid = LoadMapServerMap(yaml);
  EXPECT_DOUBLE_EQ(grid.resolution(), 0.5);
  EXPECT_DOUBLE_EQ(grid.origin().x(), 2.0);
  EXPECT_DOUBLE_EQ(grid.origin().y(), -1.5);
  EXPECT_EQ(grid.CountOccupied(), 1);
  EXPECT_TRUE(grid.Occupied(2, 2));
  // Cell (2, 2) covers x in [3.0, 3.5), y in [-0.5, 0.0).
  EXPECT_EQ(grid.CellOf({3.25, -0.25}), Eigen::Vector2i(2, 2));
  EXPECT_EQ(grid.CellOf({2.0, -1.5}), Eigen::Vector2i(0, 0));
  EXPECT_EQ(grid.CellOf({1.9, -1.6}), Eigen::Vector2i(-1, -1));
  EXPECT_TRUE(grid.OccupiedAt({3.25, -0.25}));
  EXPECT_TRUE(grid.OccupiedAt({3.0, -0.5}));    // lower-left corner belongs to the cell
  EXPECT_FALSE(grid.OccupiedAt({3.5, -0.25}));  // right edge belongs to the next cell
  EXPECT_FALSE(grid.OccupiedAt({3.25, 0.0}));   // top edge: outside the grid
  EXPECT_FALSE(grid.OccupiedAt({2.75, -0.25}));
  EXPECT_FALSE(grid.OccupiedAt({3.25, -0.75}));
  EXPECT_FALSE(grid.OccupiedAt({100.0, 100.0}));
  EXPECT_TRUE(grid.CellCenter(2, 2).isApprox(Eigen::Vector2d(3.25, -0.25)));
}

TEST_F(MapIoTest, RejectsBadFilesNamingThem) {
  ExpectFormatError([&] { LoadMapServerMap(dir() / "missing.yaml"); }, {"missing.yaml"});
  const fs::path no_image = Write("noimage.yaml",
                                  "image: absent.pgm\nresolution: 0.1\n"
                                  "origin: [0, 0, 0]\n");
  ExpectFormatError([&] { LoadMapServerMap(no_image); }, {"absent.pgm"});
  ExpectFormatError(
      [&] {
        LoadMapServerMap(WriteMap("magic", "magic.pgm", "P6\n1 1\n255\n" + Bytes({0, 0, 0})));
      },
      {"magic.pgm", "magic"});
  ExpectFormatError(
      [&] {
        LoadMapServerMap(WriteMap("trunc", "trunc.pgm", "P5\n3 3\n255\n" + Bytes({0, 0})));
      },
      {"trunc.pgm", "truncated"});
  ExpectFormatError(
      [&] { LoadMapServerMap(WriteMap("huge", "huge.pgm", "P5\n20000 20000\n255\n")); },
      {"huge.pgm"});
  const std::string image = "P2\n1 1\n255\n0\n";
  Write("ok.pgm", image);
  ExpectFormatError(
      [&] { LoadMapServerMap(Write("nores.yaml", "image: ok.pgm\norigin: [0, 0, 0]\n")); },
      {"nores.yaml", "resolution"});
  ExpectFormatError(
      [&] {
        LoadMapServerMap(
            Write("text.yaml", "image: ok.pgm\nresolution: fine\norigin: [0, 0, 0]\n"));
      },
      {"text.yaml", "resolution"});
  ExpectFormatError(
      [&] {
        LoadMapServerMap(Write("two.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0, 0]\n"));
      },
      {"two.yaml", "origin"});
  ExpectFormatError(
      [&] {
        LoadMapServerMap(
            Write("negres.yaml", "image: ok.pgm\nresolution: -0.1\norigin: [0, 0, 0]\n"));
      },
      {"negres.yaml", "resolution"});
  // The good YAML next to them loads.
  const OccupancyGrid ok =
      LoadMapServerMap(Write("ok.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"));
  EXPECT_EQ(ok.CountOccupied(), 1);
}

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

TEST(BenchmarkDataTest, Map1000HasTheDocumentedShape) {
  const OccupancyGrid grid =
      LoadMapServerMap(fs::path(DENSIK_TEST_DATA_DIR) / "bench" / "map_1000.yaml");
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

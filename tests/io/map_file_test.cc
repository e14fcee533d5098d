// The map_server reader against images written from their spec; every expected value is
// worked out by hand from map_io's rules (in the comments), not by the code under test.
#include "densik/io/map_file.h"

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "map_test_images.h"

namespace densik::io {
namespace {

namespace fs = std::filesystem;
using test::PgmBytes;
using test::PngSpec;
using Rows = std::vector<std::vector<int>>;

class MapFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device entropy;
    dir_ = fs::temp_directory_path() /
           ("densik_map_file_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(entropy()));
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
    return path;
  }
  fs::path WriteYaml(const std::string& image, const std::string& extra) const {
    return Write("map.yaml", "image: " + image + "\nresolution: 0.5\norigin: [0, 0, 0]\n" + extra);
  }
  fs::path WritePng(const std::string& name, const PngSpec& spec) const {
    test::WritePng(dir_ / name, spec);
    return dir_ / name;
  }

  // map_server's cell values, top image row first (as the image is written).
  static Rows Values(const fs::path& yaml_path) {
    std::ifstream in(yaml_path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const MapYaml yaml = ParseMapYaml(text, yaml_path);
    std::ifstream image_in(yaml.image, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(image_in)),
                            std::istreambuf_iterator<char>());
    const MapImage image = DecodeMapImage(bytes, yaml.image.string());
    const std::vector<int8_t> cells = MapServerCells(image, yaml);
    Rows rows;
    for (int iy = image.height - 1; iy >= 0; --iy) {
      rows.emplace_back();
      for (int ix = 0; ix < image.width; ++ix) rows.back().push_back(cells[iy * image.width + ix]);
    }
    return rows;
  }
  // Occupancy, top row first.
  static Rows Occupancy(const OccupancyGrid& grid) {
    Rows rows;
    for (int iy = grid.height() - 1; iy >= 0; --iy) {
      rows.emplace_back();
      for (int ix = 0; ix < grid.width(); ++ix) rows.back().push_back(grid.Occupied(ix, iy));
    }
    return rows;
  }

  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

TEST_F(MapFileTest, PgmP2TopRowIsHighestAndUnknownFollowsThePolicy) {
  // occ = 1 - v / 255 against 0.65 / 0.196: 0 -> 1 occupied; 128 -> 0.498 unknown; 254 ->
  // 0.004 free; 210 -> 0.176 free; 89 -> 0.651 occupied; 255 -> 0 free.
  Write("rows.pgm", PgmBytes("P2", 3, 2, 255, {0, 128, 254, 210, 89, 255}));
  const fs::path yaml =
      WriteYaml("rows.pgm", "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  EXPECT_EQ(Values(yaml), (Rows{{100, -1, 0}, {0, 100, 0}}));
  const OccupancyGrid grid = LoadMapServerMap(yaml);
  EXPECT_EQ(Occupancy(grid), (Rows{{1, 1, 0}, {0, 1, 0}}));
  EXPECT_EQ(grid.cells(), (std::vector<uint8_t>{0, 1, 0, 1, 1, 0}));  // bottom image row first
  EXPECT_EQ(Occupancy(LoadMapServerMap(yaml, {.unknown_free = true})),
            (Rows{{1, 0, 0}, {0, 1, 0}}));
}

TEST_F(MapFileTest, ThresholdsAtTheirEdgesAreUnknown) {
  // max 4 makes every occ exact: 1, 0.75, 0.5, 0.25, 0. Occupied needs occ > 0.75, free
  // occ < 0.25: the two edges are unknown.
  const std::string extra = "occupied_thresh: 0.75\nfree_thresh: 0.25\nnegate: 0\n";
  Write("p2.pgm", PgmBytes("P2", 5, 1, 4, {0, 1, 2, 3, 4}));
  EXPECT_EQ(Values(WriteYaml("p2.pgm", extra)), (Rows{{100, -1, -1, -1, 0}}));
  // Same in P5, 8 bit.
  Write("p5.pgm", PgmBytes("P5", 5, 1, 4, {0, 1, 2, 3, 4}));
  EXPECT_EQ(Values(WriteYaml("p5.pgm", extra)), (Rows{{100, -1, -1, -1, 0}}));
  // P5 16 bit, max 1024: 0, 256, 512, 768, 1024 give the same occ.
  Write("p16.pgm", PgmBytes("P5", 5, 1, 1024, {0, 256, 512, 768, 1024}));
  EXPECT_EQ(Values(WriteYaml("p16.pgm", extra)), (Rows{{100, -1, -1, -1, 0}}));
  // P2 16 bit.
  Write("p2_16.pgm", PgmBytes("P2", 2, 1, 40000, {0, 40000}));
  EXPECT_EQ(Values(WriteYaml("p2_16.pgm", extra)), (Rows{{100, 0}}));
}

TEST_F(MapFileTest, NegateTakesBrightAsOccupied) {
  // negate: occ = v / 4 = 0, 0.25, 0.75, 1.
  Write("n.pgm", PgmBytes("P2", 4, 1, 4, {0, 1, 3, 4}));
  EXPECT_EQ(Values(WriteYaml("n.pgm", "occupied_thresh: 0.75\nfree_thresh: 0.25\nnegate: 1\n")),
            (Rows{{0, -1, -1, 100}}));
  EXPECT_EQ(Values(WriteYaml("n.pgm", "occupied_thresh: 0.75\nfree_thresh: 0.25\nnegate: true\n")),
            (Rows{{0, -1, -1, 100}}));
}

TEST_F(MapFileTest, PngGreyOf8And16Bits) {
  WritePng("g8.png", {3, 1, PNG_COLOR_TYPE_GRAY, 8, {0, 128, 255}});
  // occ 1, 0.498, 0.
  EXPECT_EQ(Values(WriteYaml("g8.png", "")), (Rows{{100, -1, 0}}));
  WritePng("g16.png", {3, 1, PNG_COLOR_TYPE_GRAY, 16, {0, 32768, 65535}});
  EXPECT_EQ(Values(WriteYaml("g16.png", "")), (Rows{{100, -1, 0}}));
}

TEST_F(MapFileTest, PngInterlaced) {
  // Adam7 over 3 x 3: the pixels come back in place. Black on the diagonal, white elsewhere.
  PngSpec spec(3, 3, PNG_COLOR_TYPE_GRAY, 8, {0, 255, 255, 255, 0, 255, 255, 255, 0});
  spec.interlaced = true;
  WritePng("i.png", spec);
  EXPECT_EQ(Values(WriteYaml("i.png", "")), (Rows{{100, 0, 0}, {0, 100, 0}, {0, 0, 100}}));
}

TEST_F(MapFileTest, AlphaIsAveragedInTrinaryAndUnknownInScale) {
  // Grey + alpha, 8 bit: (grey, alpha) = (0, 255), (255, 0), (255, 255), (0, 0).
  // Trinary averages r, g, b and alpha: shade = (3 g + a) / 4 / 255 = 0.25, 0.75, 1, 0;
  // occ = 0.75 occupied, 0.25 unknown, 0 free, 1 occupied.
  WritePng("ga.png", {4, 1, PNG_COLOR_TYPE_GRAY_ALPHA, 8, {0, 255, 255, 0, 255, 255, 0, 0}});
  EXPECT_EQ(Values(WriteYaml("ga.png", "mode: trinary\n")), (Rows{{100, -1, 0, 100}}));
  // Scale: any pixel not fully opaque is unknown; opaque ones occ 1 and 0.
  EXPECT_EQ(Values(WriteYaml("ga.png", "mode: scale\n")), (Rows{{100, -1, 0, -1}}));
  // RGBA 16 bit: white opaque, white transparent, black opaque.
  WritePng("rgba16.png", {3,
                          1,
                          PNG_COLOR_TYPE_RGB_ALPHA,
                          16,
                          {65535, 65535, 65535, 65535, 65535, 65535, 65535, 0, 0, 0, 0, 65535}});
  EXPECT_EQ(Values(WriteYaml("rgba16.png", "")), (Rows{{0, -1, 100}}));
  EXPECT_EQ(Values(WriteYaml("rgba16.png", "mode: scale\n")), (Rows{{0, -1, 100}}));
}

TEST_F(MapFileTest, ColourIsTheMeanOfTheChannels) {
  // RGB 8 bit: red shade 1/3 (occ 0.667 > 0.65), yellow 2/3 (occ 0.333 unknown), white, black.
  WritePng("rgb.png",
           {4, 1, PNG_COLOR_TYPE_RGB, 8, {255, 0, 0, 255, 255, 0, 255, 255, 255, 0, 0, 0}});
  EXPECT_EQ(Values(WriteYaml("rgb.png", "")), (Rows{{100, -1, 0, 100}}));
  // RGB 16 bit, same colours.
  WritePng("rgb16.png", {2, 1, PNG_COLOR_TYPE_RGB, 16, {65535, 0, 0, 65535, 65535, 0}});
  EXPECT_EQ(Values(WriteYaml("rgb16.png", "")), (Rows{{100, -1}}));
  // Palette: black, white, grey 128 (occ 0.498 unknown).
  PngSpec palette{3, 1, PNG_COLOR_TYPE_PALETTE, 8, {0, 1, 2}};
  palette.palette = {{0, 0, 0}, {255, 255, 255}, {128, 128, 128}};
  WritePng("pal.png", palette);
  EXPECT_EQ(Values(WriteYaml("pal.png", "")), (Rows{{100, 0, -1}}));
  // Palette with transparency on white: trinary shade (765 + 0) / 4 / 255 = 0.75, unknown.
  palette.palette_alpha = {255, 0};
  WritePng("pal_t.png", palette);
  EXPECT_EQ(Values(WriteYaml("pal_t.png", "")), (Rows{{100, -1, -1}}));
}

TEST_F(MapFileTest, ScaleModeScalesBetweenTheThresholds) {
  // Grey 8 bit against 0.8 / 0.2: 0 -> occ 1 (100); 255 -> 0 (0); 128 -> occ 0.49804,
  // (0.49804 - 0.2) / 0.6 * 100 = 49.67 -> 50; 51 -> occ 0.8 exactly? 1 - 0.2 = 0.8 is not
  // above 0.8: (0.8 - 0.2) / 0.6 * 100 = 100.
  Write("s.pgm", PgmBytes("P5", 3, 1, 255, {0, 255, 128}));
  const fs::path yaml = WriteYaml("s.pgm", "mode: scale\noccupied_thresh: 0.8\nfree_thresh: 0.2\n");
  EXPECT_EQ(Values(yaml), (Rows{{100, 0, 50}}));
  // Every value above 0 is an obstacle.
  EXPECT_EQ(Occupancy(LoadMapServerMap(yaml)), (Rows{{1, 0, 1}}));
}

TEST_F(MapFileTest, RawModeKeepsTheValues) {
  // round(shade * 255) = v: 0..100 kept, above unknown; negate does not apply.
  Write("r.pgm", PgmBytes("P2", 4, 1, 255, {0, 37, 100, 101}));
  EXPECT_EQ(Values(WriteYaml("r.pgm", "mode: raw\n")), (Rows{{0, 37, 100, -1}}));
  EXPECT_EQ(Values(WriteYaml("r.pgm", "mode: raw\nnegate: 1\n")), (Rows{{0, 37, 100, -1}}));
  EXPECT_EQ(Occupancy(LoadMapServerMap(WriteYaml("r.pgm", "mode: raw\n"), {.unknown_free = true})),
            (Rows{{0, 1, 1, 0}}));
}

TEST_F(MapFileTest, OddYamlAsOtherProjectsWriteIt) {
  Write("odd.pgm", PgmBytes("P5", 2, 1, 255, {0, 255}));
  fs::create_directories(dir() / "sub");
  Write("sub/deep.pgm", PgmBytes("P5", 2, 1, 255, {255, 0}));
  // Comments, blank lines, quoted mode, integers for floats, keys in any order, unknown keys.
  const fs::path yaml = Write("odd.yaml",
                              "# a map saved by some tool\n\n"
                              "free_thresh: 0.196 # comment after a value\n"
                              "mode: \"trinary\"\n"
                              "origin: [-3, 2, 0]\n"
                              "negate: 0\n"
                              "name: the lab\n"
                              "resolution: 1\n"
                              "\n"
                              "image: ./odd.pgm\n"
                              "occupied_thresh: 0.65\n"
                              "extra: {nested: [1, 2]}\n");
  const OccupancyGrid grid = LoadMapServerMap(yaml);
  EXPECT_EQ(grid.resolution(), 1.0);
  EXPECT_EQ(grid.origin(), Eigen::Vector2d(-3, 2));
  EXPECT_EQ(grid.yaw(), 0.0);
  EXPECT_EQ(Occupancy(grid), (Rows{{1, 0}}));
  // 'scale' in single quotes; a sub-folder; an absolute path.
  const fs::path sub = Write("sub.yaml",
                             "image: sub/deep.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
                             "mode: 'scale'\n");
  EXPECT_EQ(Occupancy(LoadMapServerMap(sub)), (Rows{{0, 1}}));
  const fs::path absolute = Write("abs.yaml", "image: " + (dir() / "sub" / "deep.pgm").string() +
                                                  "\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n");
  EXPECT_EQ(Occupancy(LoadMapServerMap(absolute)), (Rows{{0, 1}}));
}

TEST_F(MapFileTest, YawBecomesTheGridsRotation) {
  Write("y.pgm", PgmBytes("P2", 2, 2, 255, {0, 255, 255, 255}));
  const OccupancyGrid grid = LoadMapServerMap(
      Write("y.yaml", "image: y.pgm\nresolution: 1.0\norigin: [1.0, 2.0, 1.5707963267948966]\n"));
  EXPECT_EQ(grid.yaw(), 1.5707963267948966);
  // Top-left pixel = cell (0, 1), whose centre in the grid frame (0.5, 1.5) is at world
  // (1, 2) + R(90 deg) (0.5, 1.5) = (1 - 1.5, 2 + 0.5).
  EXPECT_TRUE(grid.Occupied(0, 1));
  EXPECT_TRUE(grid.OccupiedAt({-0.5, 2.5}));
  EXPECT_FALSE(grid.OccupiedAt({0.5, 2.5}));  // cell (0, 0)
  EXPECT_NEAR(grid.CellCenter(0, 1).x(), -0.5, 1e-12);
  EXPECT_NEAR(grid.CellCenter(0, 1).y(), 2.5, 1e-12);
}

// Expects a FileError mentioning every part.
void ExpectFileError(const std::function<void()>& load, std::vector<std::string> parts) {
  try {
    load();
    ADD_FAILURE() << "no FileError";
  } catch (const FileError& e) {
    for (const std::string& part : parts) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what() << " / " << part;
    }
  }
}

TEST_F(MapFileTest, ErrorsNameTheFileTheLineAndTheKey) {
  Write("ok.pgm", PgmBytes("P5", 1, 1, 255, {0}));
  const auto load = [&](const std::string& name, const std::string& text) {
    return [this, name, text] { LoadMapServerMap(Write(name, text)); };
  };
  ExpectFileError(load("nores.yaml", "image: ok.pgm\norigin: [0, 0, 0]\n"),
                  {"nores.yaml", "resolution", "missing"});
  ExpectFileError(
      load("mode.yaml", "image: ok.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: bogus\n"),
      {"mode.yaml:4:", "mode", "bogus"});
  ExpectFileError(load("two.yaml", "image: ok.pgm\nresolution: 1\norigin: [0, 0]\n"),
                  {"two.yaml:3:", "origin"});
  ExpectFileError(load("word.yaml", "image: ok.pgm\nresolution: fine\norigin: [0, 0, 0]\n"),
                  {"word.yaml:2:", "resolution"});
  ExpectFileError(load("neg.yaml", "image: ok.pgm\nresolution: -1\norigin: [0, 0, 0]\n"),
                  {"neg.yaml:2:", "resolution", "positive"});
  ExpectFileError(load("thr.yaml",
                       "image: ok.pgm\nresolution: 1\norigin: [0, 0, 0]\n"
                       "occupied_thresh: 0.1\nfree_thresh: 0.5\n"),
                  {"thr.yaml", "free_thresh"});
  ExpectFileError(load("bad.yaml", "image: [ok.pgm\n"), {"bad.yaml", "malformed YAML"});
  ExpectFileError(load("gone.yaml", "image: gone.png\nresolution: 1\norigin: [0, 0, 0]\n"),
                  {"gone.png", "cannot open"});
  Write("bmp.bmp", "BM\x10\x00\x00\x00");
  ExpectFileError(load("bmp.yaml", "image: bmp.bmp\nresolution: 1\norigin: [0, 0, 0]\n"),
                  {"bmp.bmp", "not a PGM"});
  Write("short.png", "\x89PNG\r\n\x1a\n\x00\x00");
  ExpectFileError(load("short.yaml", "image: short.png\nresolution: 1\norigin: [0, 0, 0]\n"),
                  {"short.png", "bad PNG"});
  Write("short.pgm", "P5\n4 4\n255\nxx");
  ExpectFileError(load("spgm.yaml", "image: short.pgm\nresolution: 1\norigin: [0, 0, 0]\n"),
                  {"short.pgm", "truncated"});
  ExpectFileError([&] { LoadMapServerMap(dir() / "none.yaml"); }, {"none.yaml", "cannot open"});
}

}  // namespace
}  // namespace densik::io

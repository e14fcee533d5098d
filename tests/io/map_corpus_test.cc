// The corpus of map_server YAML files written by other projects (tests/data/maps, sources in its
// README): each YAML is copied verbatim beside an image generated here of the kind it names,
// loaded, checked against the values the YAML states, and solved over, every answer checked
// by forward kinematics and fine point sampling of every body against the image's pixels.
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/section_densities.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "map_test_images.h"

namespace densik::io {
namespace {

namespace fs = std::filesystem;

enum class Kind { kPgmP5, kPgmP2, kPngGrey, kPngPalette };

// What each YAML says, copied by hand from the file, and the image generated for it.
struct CorpusMap {
  const char* yaml;
  const char* image;  // as the YAML names it
  Kind kind;
  double resolution;
  double origin_x, origin_y, yaw;
  bool negate;
};

const CorpusMap kCorpus[] = {
    {"nav2_turtlebot3_world.yaml", "100by50_10.pgm", Kind::kPgmP5, 0.05, 0.0, 0.0, 0.0, true},
    {"nav2_testmap.yaml", "test/testmap.png", Kind::kPngPalette, 0.1, 2.0, 3.0, 1.0, false},
    {"f1tenth_levine.yaml", "levine.png", Kind::kPngGrey, 0.05, -51.224998, -51.224998, 0.0, false},
    {"aws_small_house.yaml", "map.pgm", Kind::kPgmP2, 0.05, -12.5, -12.5, 0.0, false},
    {"nav2_map_circular.yaml", "map_circular.pgm", Kind::kPgmP5, 0.05, -10.0, -10.0, 0.0, false},
};

constexpr int kWidth = 240, kHeight = 200;

// A room: walls two pixels thick, a few discs, and a band of unknown (205) pixels; in
// map_saver's values 0 occupied, 254 free, 205 unknown. true where a pixel is occupied or
// unknown, indexed from the top row.
std::vector<uint8_t> RoomPixels(uint64_t seed) {
  std::vector<uint8_t> grey(kWidth * kHeight, 254);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> cx(20, kWidth - 20), cy(20, kHeight - 20), r(4, 14);
  std::vector<std::array<double, 3>> discs;
  for (int k = 0; k < 6; ++k) discs.push_back({cx(rng), cy(rng), r(rng)});
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      uint8_t& v = grey[y * kWidth + x];
      if (x < 2 || y < 2 || x >= kWidth - 2 || y >= kHeight - 2) v = 0;
      for (const auto& [dx, dy, dr] : discs) {
        if ((x - dx) * (x - dx) + (y - dy) * (y - dy) < dr * dr) v = 0;
      }
      if (y >= 100 && y < 104 && x >= 150 && x < 200) v = 205;
    }
  }
  return grey;
}

void WriteImage(const fs::path& path, const CorpusMap& map, const std::vector<uint8_t>& grey) {
  fs::create_directories(path.parent_path());
  std::vector<uint16_t> samples(grey.begin(), grey.end());
  if (map.negate) {
    for (uint16_t& v : samples) v = static_cast<uint16_t>(255 - v);
  }
  switch (map.kind) {
    case Kind::kPgmP5:
    case Kind::kPgmP2: {
      std::ofstream out(path, std::ios::binary);
      out << test::PgmBytes(map.kind == Kind::kPgmP5 ? "P5" : "P2", kWidth, kHeight, 255, samples);
      break;
    }
    case Kind::kPngGrey:
      test::WritePng(path, test::PngSpec(kWidth, kHeight, PNG_COLOR_TYPE_GRAY, 8, samples));
      break;
    case Kind::kPngPalette: {
      // Palette 0 black, 1 free grey, 2 unknown grey.
      std::vector<uint16_t> index(samples.size());
      for (size_t i = 0; i < samples.size(); ++i) {
        index[i] = samples[i] == 0 ? 0 : samples[i] == 254 ? 1 : 2;
      }
      test::PngSpec spec(kWidth, kHeight, PNG_COLOR_TYPE_PALETTE, 8, index);
      spec.palette = {{0, 0, 0}, {254, 254, 254}, {205, 205, 205}};
      test::WritePng(path, spec);
      break;
    }
  }
}

// Whether a world point lies inside an occupied or unknown pixel, from the pixels and the YAML's
// numbers alone.
bool PixelBlocked(const std::vector<uint8_t>& grey, const CorpusMap& map,
                  const Eigen::Vector2d& p) {
  const double dx = p.x() - map.origin_x, dy = p.y() - map.origin_y;
  const double c = std::cos(map.yaw), s = std::sin(map.yaw);
  const double u = (c * dx + s * dy) / map.resolution, v = (-s * dx + c * dy) / map.resolution;
  if (u < 0 || v < 0 || u >= kWidth || v >= kHeight) return false;
  // The collision rule counts cell interiors only: a point on a cell's edge touches it.
  if (std::abs(u - std::round(u)) < 1e-9 || std::abs(v - std::round(v)) < 1e-9) return false;
  const int column = static_cast<int>(u), row = kHeight - 1 - static_cast<int>(v);
  return grey[row * kWidth + column] != 254;
}

bool SampledCollision(const Manipulator& arm, const std::vector<int>& states,
                      const std::vector<uint8_t>& grey, const CorpusMap& map) {
  const std::vector<Pose2> frames = arm.ForwardKinematics(states);
  Pose2 proximal = arm.base();
  for (int i = 0; i < arm.num_modules(); ++i) {
    const auto& body = arm.module(i).states[static_cast<size_t>(states[i])].body;
    for (size_t k = 0; k + 1 < body.size(); ++k) {
      const Eigen::Vector2d a = proximal * body[k], b = proximal * body[k + 1];
      const int steps = static_cast<int>((b - a).norm() / (map.resolution / 50)) + 1;
      for (int t = 0; t <= steps; ++t) {
        if (PixelBlocked(grey, map, a + (b - a) * (static_cast<double>(t) / steps))) return true;
      }
    }
    proximal = frames[static_cast<size_t>(i)];
  }
  return false;
}

TEST(MapCorpusTest, EveryMapLoadsAndItsSolvesAreRight) {
  const fs::path corpus = fs::path(DENSIK_TEST_DATA_DIR) / "maps";
  const fs::path dir =
      fs::temp_directory_path() / ("densik_map_corpus_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const Manipulator arm = MakePaperManipulator(17);
  const SectionDensities densities = SectionDensities::Build(arm);
  const Solver solver(arm, densities);
  int blocked = 0, free = 0;
  for (size_t m = 0; m < std::size(kCorpus); ++m) {
    const CorpusMap& map = kCorpus[m];
    SCOPED_TRACE(map.yaml);
    fs::copy_file(corpus / map.yaml, dir / map.yaml, fs::copy_options::overwrite_existing);
    const std::vector<uint8_t> grey = RoomPixels(m);
    WriteImage(dir / map.image, map, grey);
    const OccupancyGrid grid = LoadMapServerMap(dir / map.yaml);
    EXPECT_EQ(grid.width(), kWidth);
    EXPECT_EQ(grid.height(), kHeight);
    EXPECT_EQ(grid.resolution(), map.resolution);
    EXPECT_EQ(grid.origin(), Eigen::Vector2d(map.origin_x, map.origin_y));
    EXPECT_EQ(grid.yaw(), map.yaw);
    // Targets spread over the map's area (world frame), the arm's base at the world origin.
    const ObstacleField field(arm, grid);
    std::mt19937_64 rng(100 + m);
    std::uniform_real_distribution<double> u(0.1, 0.9), angle(-3.1, 3.1);
    for (int k = 0; k < 40; ++k) {
      const Eigen::Vector2d local(u(rng) * kWidth * map.resolution,
                                  u(rng) * kHeight * map.resolution);
      const double c = std::cos(map.yaw), s = std::sin(map.yaw);
      const Pose2 target(map.origin_x + c * local.x() - s * local.y(),
                         map.origin_y + s * local.x() + c * local.y(), angle(rng));
      const Solution solution = solver.Solve(target, &field);
      ASSERT_EQ(solution.states.size(), 17u);
      EXPECT_EQ(solution.collision_free, !SampledCollision(arm, solution.states, grey, map))
          << "target " << k;
      blocked += !solution.collision_free;
      free += solution.collision_free;
    }
  }
  EXPECT_GT(free, 0);
  EXPECT_GT(blocked, 0);  // the walls and discs stop some answers: the check has teeth
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}

}  // namespace
}  // namespace densik::io

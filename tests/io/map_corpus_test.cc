// The corpus of map_server YAML files written by other projects (tests/data/maps): each YAML
// copied verbatim beside an image generated of the kind it names (map_corpus.h), loaded,
// checked against the values the YAML states, and solved over, every answer checked by fine
// point sampling of every body against the image's pixels.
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
#include "map_corpus.h"

namespace densik::io {
namespace {

namespace fs = std::filesystem;

TEST(MapCorpusTest, EveryMapLoadsAndItsSolvesAreRight) {
  const fs::path corpus = fs::path(DENSIK_TEST_DATA_DIR) / "maps";
  const fs::path dir =
      fs::temp_directory_path() / ("densik_map_corpus_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const Manipulator arm = MakePaperManipulator(17);
  const SectionDensities densities = SectionDensities::Build(arm);
  const Solver solver(arm, densities);
  int blocked = 0, free = 0;
  for (size_t m = 0; m < test::MapCorpus().size(); ++m) {
    const test::CorpusMap& map = test::MapCorpus()[m];
    SCOPED_TRACE(map.yaml);
    const std::vector<uint8_t> grey = test::RoomPixels(m);
    test::WriteCorpusMap(corpus, dir, map, grey);
    const OccupancyGrid grid = LoadMapServerMap(dir / map.yaml);
    EXPECT_EQ(grid.width(), test::kCorpusWidth);
    EXPECT_EQ(grid.height(), test::kCorpusHeight);
    EXPECT_EQ(grid.resolution(), map.resolution);
    EXPECT_EQ(grid.origin(), Eigen::Vector2d(map.origin_x, map.origin_y));
    EXPECT_EQ(grid.yaw(), map.yaw);
    // Targets spread over the map's area (world frame), the arm's base at the world origin.
    const ObstacleField field(arm, grid);
    std::mt19937_64 rng(100 + m);
    std::uniform_real_distribution<double> u(0.1, 0.9), angle(-3.1, 3.1);
    for (int k = 0; k < 40; ++k) {
      const Eigen::Vector2d local(u(rng) * test::kCorpusWidth * map.resolution,
                                  u(rng) * test::kCorpusHeight * map.resolution);
      const double c = std::cos(map.yaw), s = std::sin(map.yaw);
      const Pose2 target(map.origin_x + c * local.x() - s * local.y(),
                         map.origin_y + s * local.x() + c * local.y(), angle(rng));
      const Solution solution = solver.Solve(target, &field);
      ASSERT_EQ(solution.states.size(), 17u);
      EXPECT_EQ(solution.collision_free, !test::SampledCollision(arm, solution.states, grey, map))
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

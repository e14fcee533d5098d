// The client's map digest equals the server's map_id for the same grid: the client can name a
// map by id before any upload.
#include <gtest/gtest.h>

#include <random>

#include "densik/client.h"
#include "densik/io/map_file.h"
#include "densik/map_digest.h"
#include "densik/wire/digest.h"
#include "grid_source.h"
#include "map_registry.h"

namespace densik {
namespace {

std::string ServerId(const OccupancyGrid& grid) { return wire::ToHex(wire::GridDigest(grid)); }

TEST(MapDigest, EqualsServerDigestOnBenchmarkMaps) {
  for (const char* name : {"map_1000.yaml", "map_1003.yaml"}) {
    const OccupancyGrid grid =
        io::LoadMapServerMap(std::string(DENSIK_TEST_DATA_DIR) + "/bench/" + name);
    EXPECT_EQ(GridDigestHex(grid), ServerId(grid)) << name;
    EXPECT_EQ(GridDigestHex(ToProtoGrid(grid)), ServerId(grid)) << name;
  }
}

TEST(MapDigest, EqualsServerDigestOnRandomGrids) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 50), h = 1 + static_cast<int>(rng() % 50);
    std::vector<uint8_t> cells(static_cast<size_t>(w * h));
    for (uint8_t& c : cells) c = static_cast<uint8_t>(rng() % 4 == 0 ? rng() % 256 : 0);
    const double ox = static_cast<double>(rng() % 1000) / 37.0 - 10.0;
    const double oy = -static_cast<double>(rng() % 1000) / 41.0;
    const double res = 0.01 + static_cast<double>(rng() % 100) / 200.0;
    const OccupancyGrid grid({ox, oy}, res, w, h, cells);
    EXPECT_EQ(GridDigestHex(grid), ServerId(grid));
    // The wire grid with raw (non-0/1) cell bytes names the same map.
    v1::OccupancyGrid wire = ToProtoGrid(grid);
    wire.set_cells(std::string(cells.begin(), cells.end()));
    EXPECT_EQ(GridDigestHex(wire), ServerId(grid));
  }
}

TEST(MapDigest, NegativeZeroIsZeroAndOutsideIsNotPartOfIt) {
  const std::vector<uint8_t> cells = {0, 1, 0, 1};
  const OccupancyGrid plus({0.0, 0.0}, 0.1, 2, 2, cells);
  const OccupancyGrid minus({-0.0, -0.0}, 0.1, 2, 2, cells, /*outside_occupied=*/true);
  EXPECT_EQ(GridDigestHex(plus), GridDigestHex(minus));
  EXPECT_EQ(GridDigestHex(minus), ServerId(minus));
}

TEST(MapDigest, DiffersWhenContentDiffers) {
  const OccupancyGrid a({0.0, 0.0}, 0.1, 2, 2, {0, 1, 0, 1});
  const OccupancyGrid b({0.0, 0.0}, 0.1, 2, 2, {0, 1, 1, 1});
  const OccupancyGrid c({0.0, 0.0}, 0.1, 4, 1, {0, 1, 0, 1});
  const OccupancyGrid d({0.1, 0.0}, 0.1, 2, 2, {0, 1, 0, 1});
  EXPECT_NE(GridDigestHex(a), GridDigestHex(b));
  EXPECT_NE(GridDigestHex(a), GridDigestHex(c));
  EXPECT_NE(GridDigestHex(a), GridDigestHex(d));
  EXPECT_EQ(GridDigestHex(a).size(), 64u);
}

TEST(MapDigest, ObstacleMapCarriesTheDigest) {
  const OccupancyGrid grid = tools::CircleFieldGrid(10, 1001);
  const ObstacleMap map(grid);
  EXPECT_EQ(map.id(), ServerId(grid));
  const v1::SolveRequest by_id = MakeSolveRequest(Pose2(1, 2, 0), map, {});
  EXPECT_EQ(by_id.map_id(), map.id());
  const v1::SolveRequest inline_grid =
      MakeSolveRequest(Pose2(1, 2, 0), map.WithTransfer(MapTransfer::kInline), {});
  EXPECT_TRUE(inline_grid.has_grid());
  EXPECT_EQ(inline_grid.grid().cells().size(), grid.cells().size());
}

TEST(ServiceConfig, RoundRobinAndRetryOnUnavailable) {
  const std::string json = ServiceConfigJson(ClientOptions{});
  EXPECT_NE(json.find("\"round_robin\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"retryableStatusCodes\":[\"UNAVAILABLE\",\"CANCELLED\"]"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"maxAttempts\":5"), std::string::npos) << json;
  EXPECT_NE(json.find("\"initialBackoff\":\"0.100s\""), std::string::npos) << json;
  ClientOptions no_retry;
  no_retry.retry.max_attempts = 1;
  no_retry.load_balancing = "pick_first";
  EXPECT_EQ(ServiceConfigJson(no_retry), "{\"loadBalancingConfig\":[{\"pick_first\":{}}]}");
}

}  // namespace
}  // namespace densik

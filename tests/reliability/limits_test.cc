// Every limit of the server, each gone over by exactly one: the answer is RESOURCE_EXHAUSTED
// with a message that names the limit, the request just within it succeeds, and the server
// stays healthy (health SERVING, a Solve answers). Each test runs its own server with small
// limits (densities from the suite's cache).
#include "densik/sectors.h"
#include "densik/wire/digest.h"
#include "reliability_support.h"

namespace densik::test {
namespace {

void ExpectExhausted(const grpc::Status& s, const std::vector<std::string>& named) {
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  for (const std::string& word : named) {
    EXPECT_NE(s.error_message().find(word), std::string::npos)
        << "message '" << s.error_message() << "' does not name " << word;
  }
}

// A w x h grid at `resolution`, all free but cell `marker` (so that grids of one size differ).
v1::OccupancyGrid Grid(uint32_t w, uint32_t h, double resolution = 0.1, size_t marker = 0) {
  v1::OccupancyGrid grid;
  grid.mutable_origin()->set_x(-1.0);
  grid.mutable_origin()->set_y(-1.0);
  grid.set_resolution(resolution);
  grid.set_width(w);
  grid.set_height(h);
  std::string cells(size_t{w} * h, '\0');
  if (!cells.empty()) cells[marker % cells.size()] = 1;
  grid.set_cells(std::move(cells));
  return grid;
}

grpc::Status Put(v1::InverseKinematics::Stub& stub, const v1::OccupancyGrid& grid,
                 std::string* id = nullptr) {
  v1::PutObstacleMapRequest request;
  *request.mutable_grid() = grid;
  v1::PutObstacleMapResponse response;
  const grpc::Status s = stub.PutObstacleMap(Context().get(), request, &response);
  if (id != nullptr) *id = response.map_id();
  return s;
}

grpc::Status SolveInline(v1::InverseKinematics::Stub& stub, const v1::OccupancyGrid& grid) {
  v1::SolveRequest request = GoodSolveRequest();
  *request.mutable_grid() = grid;
  v1::SolveResponse response;
  return stub.Solve(Context().get(), request, &response);
}

TEST(LimitsTest, MaxStreams) {
  server::ServerConfig config = CachedConfig();
  config.limits.max_streams = 4;
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  using Stream = grpc::ClientReaderWriter<v1::SolveRequest, v1::SolveResponse>;
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<Stream>> streams;
  auto open = [&] {
    contexts.push_back(Context());
    streams.push_back(stub->SolveStream(contexts.back().get()));
    v1::SolveResponse response;
    return streams.back()->Write(GoodSolveRequest()) && streams.back()->Read(&response) &&
           response.states_size() == 17;
  };
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(open()) << "stream " << k << " within the limit";
  EXPECT_EQ(server->open_streams(), 4);
  // One over: refused at once, the four open ones unaffected.
  EXPECT_FALSE(open());
  ExpectExhausted(streams.back()->Finish(), {"--max-streams", "4"});
  streams.pop_back();
  contexts.pop_back();
  v1::SolveResponse response;
  ASSERT_TRUE(streams[0]->Write(GoodSolveRequest()));
  ASSERT_TRUE(streams[0]->Read(&response));
  // Closing one frees its slot.
  streams[3]->WritesDone();
  EXPECT_TRUE(streams[3]->Finish().ok());
  ASSERT_TRUE(Eventually([&] { return server->open_streams() == 3; }));
  streams.pop_back();
  contexts.pop_back();
  EXPECT_TRUE(open());
  for (auto& stream : streams) {
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
  }
  EXPECT_TRUE(Eventually([&] { return server->open_streams() == 0; }));
  ExpectHealthy(server->port());
}

TEST(LimitsTest, MaxMessageBytes) {
  constexpr int kLimit = 1 << 17;
  server::ServerConfig config = CachedConfig();
  config.max_message_bytes = kLimit;
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  // A PutObstacleMap request of exactly kLimit bytes: an n x 1 grid, n adjusted byte for byte
  // (the length prefixes keep their size over this range).
  auto request_of = [](uint32_t n) {
    v1::PutObstacleMapRequest request;
    *request.mutable_grid() = Grid(n, 1, 0.5);
    return request;
  };
  const uint32_t probe = kLimit - 100;
  const uint32_t n =
      probe + static_cast<uint32_t>(kLimit - static_cast<int>(request_of(probe).ByteSizeLong()));
  const v1::PutObstacleMapRequest at_limit = request_of(n);
  const v1::PutObstacleMapRequest one_over = request_of(n + 1);
  ASSERT_EQ(at_limit.ByteSizeLong(), size_t{kLimit});
  ASSERT_EQ(one_over.ByteSizeLong(), size_t{kLimit} + 1);
  v1::PutObstacleMapResponse response;
  const grpc::Status ok = stub->PutObstacleMap(Context().get(), at_limit, &response);
  EXPECT_TRUE(ok.ok()) << ok.error_message();
  ExpectExhausted(stub->PutObstacleMap(Context().get(), one_over, &response),
                  {std::to_string(kLimit)});
  ExpectHealthy(server->port());
}

TEST(LimitsTest, MaxBatch) {
  server::ServerConfig config = CachedConfig();
  config.limits.max_batch = 50;
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  v1::SolveBatchRequest batch;
  for (int k = 0; k < 50; ++k) *batch.add_targets() = GoodSolveRequest().target();
  v1::SolveBatchResponse response;
  const grpc::Status ok = stub->SolveBatch(Context().get(), batch, &response);
  EXPECT_TRUE(ok.ok()) << ok.error_message();
  EXPECT_EQ(response.results_size(), 50);
  *batch.add_targets() = GoodSolveRequest().target();
  ExpectExhausted(stub->SolveBatch(Context().get(), batch, &response), {"--max-batch", "50"});
  ExpectHealthy(server->port());
}

TEST(LimitsTest, MaxGridCells) {
  // The limit is one cell short of what a 100 x 100 grid at 0.1 takes once padded by the sector
  // arms: that grid is one over, one a column narrower fits.
  constexpr uint32_t kSide = 100;
  const int pad = ObstacleField::PadCells(SectorSpec{}, 0.1);
  const int64_t padded = int64_t{kSide + 2 * pad + 2} * int64_t{kSide + 2 * pad + 2};
  server::ServerConfig config = CachedConfig();
  config.limits.max_grid_cells = padded - 1;
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  const std::string limit = std::to_string(padded - 1);

  const v1::OccupancyGrid fits = Grid(kSide - 1, kSide);
  EXPECT_TRUE(Put(*stub, fits).ok());
  EXPECT_TRUE(SolveInline(*stub, fits).ok());
  const v1::OccupancyGrid padded_over = Grid(kSide, kSide);
  ExpectExhausted(Put(*stub, padded_over), {"--max-grid-cells", limit, "pads"});
  ExpectExhausted(SolveInline(*stub, padded_over), {"--max-grid-cells", limit});
  // The raw cell count one over (checked before the cells are: none are sent).
  v1::OccupancyGrid cells_over = Grid(0, 0);
  cells_over.set_width(static_cast<uint32_t>(padded));
  cells_over.set_height(1);
  ExpectExhausted(Put(*stub, cells_over), {"--max-grid-cells", limit, "cells"});
  ExpectHealthy(server->port());
}

TEST(LimitsTest, MapCacheBytesEvictsLeastRecentlyUsedAndRefusesALargerMap) {
  constexpr size_t kCapacity = 10000;
  server::ServerConfig config = CachedConfig();
  config.map_cache_bytes = kCapacity;
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  const server::MapRegistry& maps = server->engine().maps();
  auto held = [&](const std::string& id) { return maps.Contains(*wire::ParseHexDigest(id)); };

  // Three maps of 4,000 cells in a cache of 10,000: the least recently used one goes.
  std::string a, b, c;
  ASSERT_TRUE(Put(*stub, Grid(80, 50, 0.1, 1), &a).ok());
  ASSERT_TRUE(Put(*stub, Grid(80, 50, 0.1, 2), &b).ok());
  ASSERT_TRUE(Put(*stub, Grid(80, 50, 0.1, 1)).ok());  // a again: now the most recent
  ASSERT_TRUE(Put(*stub, Grid(80, 50, 0.1, 3), &c).ok());
  EXPECT_TRUE(held(a));
  EXPECT_FALSE(held(b));
  EXPECT_TRUE(held(c));
  EXPECT_EQ(maps.stats().evictions, 1u);
  v1::SolveRequest by_id = GoodSolveRequest();
  by_id.set_map_id(b);
  v1::SolveResponse response;
  const grpc::Status evicted = stub->Solve(Context().get(), by_id, &response);
  EXPECT_EQ(evicted.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(evicted.error_message().find("PutObstacleMap"), std::string::npos);

  // A map of exactly the capacity is held (alone); one cell more is refused.
  std::string whole;
  ASSERT_TRUE(Put(*stub, Grid(100, 100, 0.1, 4), &whole).ok());
  EXPECT_TRUE(held(whole));
  EXPECT_FALSE(held(a));
  ExpectExhausted(Put(*stub, Grid(137, 73)),  // 10,001 cells
                  {"--map-cache-bytes", std::to_string(kCapacity), "10001"});
  EXPECT_TRUE(held(whole));
  by_id.set_map_id(whole);
  EXPECT_TRUE(stub->Solve(Context().get(), by_id, &response).ok());
  ExpectHealthy(server->port());
}

// With a map store the memory bound is a first tier: a map evicted from memory is read back
// from its file by the next solve that names it, with no upload.
TEST(LimitsTest, WithAMapStoreAMapEvictedFromMemoryIsReadBackFromDisk) {
  SeededCacheDir cache("densik-limits-map-store");
  server::ServerConfig config = CachedConfig();
  config.cache_dir = cache.path().string();
  config.map_disk_bytes = size_t{1} << 20;
  config.map_cache_bytes = 10000;
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  const server::MapRegistry& maps = server->engine().maps();
  std::string a, b, c;
  ASSERT_TRUE(Put(*stub, Grid(80, 50, 0.1, 1), &a).ok());
  ASSERT_TRUE(Put(*stub, Grid(80, 50, 0.1, 2), &b).ok());
  ASSERT_TRUE(Put(*stub, Grid(80, 50, 0.1, 3), &c).ok());  // a leaves memory
  EXPECT_FALSE(maps.Contains(*wire::ParseHexDigest(a)));
  EXPECT_EQ(server->engine().map_store()->stats().files, 3u);

  v1::SolveRequest by_id = GoodSolveRequest();
  by_id.set_map_id(a);
  v1::SolveResponse response;
  const grpc::Status s = stub->Solve(Context().get(), by_id, &response);
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_TRUE(maps.Contains(*wire::ParseHexDigest(a)));
  EXPECT_EQ(server->engine().map_store()->stats().loaded, 1u);
  EXPECT_EQ(MetricValue(server->MetricsExposition(), "densik_maps_loaded_from_disk_total"), 1.0);
  // The same answer as with the grid inline.
  v1::SolveRequest inline_grid = GoodSolveRequest();
  *inline_grid.mutable_grid() = Grid(80, 50, 0.1, 1);
  v1::SolveResponse expected;
  ASSERT_TRUE(stub->Solve(Context().get(), inline_grid, &expected).ok());
  EXPECT_TRUE(SameAnswer(response, expected));
  ExpectHealthy(server->port());
}

}  // namespace
}  // namespace densik::test

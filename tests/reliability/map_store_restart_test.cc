// Registered maps across a kill -9 of the densik-server binary: a map registered with
// PutObstacleMap on a server with --cache-dir is answered by id after a restart with the same
// folder, without a new upload (the restarted server reads it from <cache-dir>/maps/); a file
// that no longer hashes to its name is refused, removed and logged, and the solve answers
// MAP_NOT_FOUND as for a map never registered. Only the child processes the tests spawned are
// signalled, by their pid.
#include <sys/wait.h>

#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "../common/file_bytes.h"
#include "densik/wire/digest.h"
#include "densik/wire/error_reason.h"
#include "reliability_support.h"

namespace densik::test {
namespace {

using densik::testing::ServerProcess;

std::vector<std::string> ServerArgs(const std::filesystem::path& cache_dir) {
  // The paper's pass, so that answers compare with the in-process Solver.
  return {"--cache-dir", cache_dir.string(), "--threads", "2", "--log-level",
          "info",        "--default-preset", "fast"};
}

v1::SolveRequest SolveById(const std::string& map_id, const Pose2& target) {
  v1::SolveRequest request;
  *request.mutable_target() = ToWire(target);
  request.set_map_id(map_id);
  return request;
}

class MapStoreRestartTest : public ::testing::Test {
 protected:
  // Registers the map with a plain stub (no client library: nothing uploads behind the test's
  // back) and checks that the answer by id is the in-process solver's.
  std::string Register(int port) {
    auto stub = v1::InverseKinematics::NewStub(Connect(port));
    v1::PutObstacleMapRequest put;
    *put.mutable_grid() = ToWire(grid_);
    v1::PutObstacleMapResponse registered;
    const grpc::Status s = stub->PutObstacleMap(Context().get(), put, &registered);
    EXPECT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(registered.map_id(), wire::GridDigestHex(grid_));  // recomputed here
    return registered.map_id();
  }
  grpc::Status SolveAfterRestart(int port, const std::string& map_id, v1::SolveResponse* response) {
    auto stub = v1::InverseKinematics::NewStub(Connect(port));
    return stub->Solve(Context().get(), SolveById(map_id, target_), response);
  }

  const Reference reference_{};
  const OccupancyGrid grid_ = BenchMap(1);
  const Pose2 target_ = BenchTargets()[7];
};

TEST_F(MapStoreRestartTest, AMapRegisteredBeforeAKill9IsAnsweredByIdAfterTheRestart) {
  SeededCacheDir cache("densik-map-store-restart");
  ServerProcess server(DENSIK_SERVER_BINARY,
                       std::filesystem::path(DENSIK_TEST_LOG_DIR) / "map-store-restart.log");
  server.Start(ServerArgs(cache.path()));
  const std::string map_id = Register(server.port());
  const std::filesystem::path file = cache.path() / "maps" / (map_id + ".map");
  EXPECT_TRUE(std::filesystem::exists(file)) << "PutObstacleMap answered before the file existed";
  EXPECT_EQ(MetricValue(server.Metrics(), "densik_map_store_files"), 1.0);

  const int status = server.Stop(SIGKILL);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  server.Start(ServerArgs(cache.path()), server.port());

  // The first solves after the restart, several at once (as a load's): each answered, the file
  // read once.
  constexpr int kConcurrent = 8;
  std::vector<v1::SolveResponse> responses(kConcurrent);
  std::vector<grpc::Status> statuses(kConcurrent);
  {
    std::vector<std::thread> callers;
    for (int k = 0; k < kConcurrent; ++k) {
      callers.emplace_back(
          [&, k] { statuses[k] = SolveAfterRestart(server.port(), map_id, &responses[k]); });
    }
    for (std::thread& t : callers) t.join();
  }
  const ObstacleField field(reference_.arm, grid_);
  const Solution expected = reference_.solver.Solve(target_, &field, {});
  for (int k = 0; k < kConcurrent; ++k) {
    SCOPED_TRACE(k);
    ASSERT_TRUE(statuses[k].ok()) << statuses[k].error_message() << "\n" << server.Log();
    ExpectSameAsCore(responses[k], expected);
  }
  const std::string metrics = server.Metrics();
  EXPECT_EQ(MetricValue(metrics, "densik_maps_loaded_from_disk_total"), 1.0) << metrics;
  EXPECT_EQ(MetricValue(metrics, "densik_maps_cached"), 1.0);
  EXPECT_EQ(RequestCount(metrics, "PutObstacleMap", "OK"), 0u) << "the map was uploaded again";
  EXPECT_NE(server.Log().find("map " + map_id + " loaded from"), std::string::npos);

  // Later solves are answered from memory: the file is read once.
  v1::SolveResponse response;
  ASSERT_TRUE(SolveAfterRestart(server.port(), map_id, &response).ok());
  EXPECT_EQ(MetricValue(server.Metrics(), "densik_maps_loaded_from_disk_total"), 1.0);
  server.Stop(SIGTERM);
}

TEST_F(MapStoreRestartTest, AFileThatNoLongerHashesToItsNameIsRefusedAndRemoved) {
  SeededCacheDir cache("densik-map-store-corrupt");
  ServerProcess server(DENSIK_SERVER_BINARY,
                       std::filesystem::path(DENSIK_TEST_LOG_DIR) / "map-store-corrupt.log");
  server.Start(ServerArgs(cache.path()));
  const std::string map_id = Register(server.port());
  server.Stop(SIGKILL);
  const std::filesystem::path file = cache.path() / "maps" / (map_id + ".map");
  std::string bytes = ReadFileBytes(file);
  ASSERT_GT(bytes.size(), 100u);
  bytes[bytes.size() / 2] ^= 1;  // a cell: 0 <-> 1
  WriteFileBytes(file, bytes);

  server.Start(ServerArgs(cache.path()), server.port());
  v1::SolveResponse response;
  const grpc::Status s = SolveAfterRestart(server.port(), map_id, &response);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND) << s.error_message();
  EXPECT_EQ(wire::ReasonOf(s), wire::ErrorReason::kMapNotFound);
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_NE(server.Log().find("map store: refused " + file.string()), std::string::npos)
      << server.Log();
  const std::string metrics = server.Metrics();
  EXPECT_EQ(MetricValue(metrics, "densik_map_store_refused_total"), 1.0) << metrics;
  EXPECT_EQ(MetricValue(metrics, "densik_maps_loaded_from_disk_total"), 0.0);

  // An upload registers (and writes) the map again.
  EXPECT_EQ(Register(server.port()), map_id);
  EXPECT_TRUE(std::filesystem::exists(file));
  EXPECT_TRUE(SolveAfterRestart(server.port(), map_id, &response).ok());
  server.Stop(SIGTERM);
}

}  // namespace
}  // namespace densik::test

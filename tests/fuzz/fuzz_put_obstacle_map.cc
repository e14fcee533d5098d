// libFuzzer target: a PutObstacleMapRequest from arbitrary bytes, then Engine::PutObstacleMap
// (validation, conversion, digest, LRU registry bounded in bytes). An accepted map must get the
// id the client library computes for the same grid (densik/wire/digest.h), be present on a second
// put, and solve by that id with a verdict equal to the exact test.
#include <cstddef>
#include <cstdint>

#include "densik/map_digest.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"
#include "fuzz_support.h"

namespace server = densik::server;
namespace wire = densik::wire;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  densik::fuzz::FuzzEngine();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  densik::v1::PutObstacleMapRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  server::Engine& engine = densik::fuzz::FuzzEngine();

  densik::v1::PutObstacleMapResponse response;
  const grpc::Status status = engine.PutObstacleMap(request, &response);
  densik::OccupancyGrid grid;
  const grpc::Status converted =
      request.has_grid() ? wire::ToGrid(request.grid(), "grid", engine.limits(), false, &grid)
                         : grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "grid: required");
  if (!converted.ok()) {
    DENSIK_FUZZ_CHECK(status.error_code() == converted.error_code());
    DENSIK_FUZZ_CHECK(!status.error_message().empty());
    return 0;
  }
  // The fuzz limits keep every valid grid far below the 4 MiB map cache.
  DENSIK_FUZZ_CHECK(status.ok());
  DENSIK_FUZZ_CHECK(response.map_id() == densik::GridDigestHex(request.grid()));
  DENSIK_FUZZ_CHECK(response.map_id() == densik::GridDigestHex(grid));
  DENSIK_FUZZ_CHECK(engine.maps().stats().bytes <= engine.maps().stats().capacity_bytes);

  densik::v1::PutObstacleMapResponse again;
  DENSIK_FUZZ_CHECK(engine.PutObstacleMap(request, &again).ok());
  DENSIK_FUZZ_CHECK(again.map_id() == response.map_id() && again.already_present());

  // One solve by id on the default manipulator, at a target inside the grid.
  densik::v1::SolveRequest solve;
  solve.set_map_id(response.map_id());
  const Eigen::Vector2d centre = grid.CellCenter(grid.width() / 2, grid.height() / 2);
  solve.mutable_target()->set_x(centre.x());
  solve.mutable_target()->set_y(centre.y());
  densik::v1::SolveResponse answer;
  const grpc::Status solved = engine.Solve(solve, &answer);
  if (!std::isfinite(centre.x()) || !std::isfinite(centre.y())) {
    DENSIK_FUZZ_CHECK(solved.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
    return 0;
  }
  DENSIK_FUZZ_CHECK(solved.ok());
  densik::fuzz::CheckResponse(*engine.catalog()->Find(""), &grid, answer);
  return 0;
}

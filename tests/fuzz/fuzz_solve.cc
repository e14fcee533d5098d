// libFuzzer target: a SolveRequest from arbitrary bytes (protobuf's ParseFromArray), then the
// path a real Solve call takes: validation and conversion (wire/request_validation), the
// manipulator lookup, obstacle preparation (inline grid or a registered map id) and the solve. A
// request the engine accepts must give a well-formed answer whose collision verdict matches the
// exact test; one it rejects must say why.
#include <cstddef>
#include <cstdint>
#include <optional>

#include "densik/wire/geometry.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"
#include "fuzz_support.h"

namespace {

using densik::OccupancyGrid;
namespace server = densik::server;
namespace wire = densik::wire;

using densik::fuzz::KnownGrid;
wire::Digest known_id;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  server::Engine& engine = densik::fuzz::FuzzEngine();
  densik::v1::PutObstacleMapRequest put;
  *put.mutable_grid() = densik::wire::ToWire(KnownGrid(false));
  densik::v1::PutObstacleMapResponse response;
  DENSIK_FUZZ_CHECK(engine.PutObstacleMap(put, &response).ok());
  DENSIK_FUZZ_CHECK(wire::ToMapId(response.map_id(), "map_id", &known_id).ok());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  densik::v1::SolveRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  server::Engine& engine = densik::fuzz::FuzzEngine();

  densik::v1::SolveResponse response;
  const grpc::Status status = engine.Solve(request, &response);

  // The conversion alone must agree with the engine on what it rejects.
  wire::SolveQuery query;
  const grpc::Status converted = wire::ToSolveQuery(request, engine.limits(), &query);
  if (!converted.ok()) {
    DENSIK_FUZZ_CHECK(!status.ok());
    DENSIK_FUZZ_CHECK(status.error_code() == converted.error_code());
    DENSIK_FUZZ_CHECK(!status.error_message().empty());
    return 0;
  }
  const server::LoadedManipulator* manipulator = engine.catalog()->Find(query.manipulator);
  if (manipulator == nullptr) {
    DENSIK_FUZZ_CHECK(status.error_code() == grpc::StatusCode::NOT_FOUND);
    return 0;
  }
  // current_states is checked against the manipulator once it is known.
  const grpc::Status present =
      wire::CheckCurrentStates(query.current_states, manipulator->manipulator);
  if (!present.ok()) {
    DENSIK_FUZZ_CHECK(status.error_code() == grpc::StatusCode::INVALID_ARGUMENT);
    DENSIK_FUZZ_CHECK(status.error_message() == present.error_message());
    return 0;
  }
  std::optional<OccupancyGrid> grid;
  switch (query.obstacles.kind) {
    case wire::ObstacleSpec::Kind::kFreeSpace:
      break;
    case wire::ObstacleSpec::Kind::kInlineGrid:
      grid = std::move(query.obstacles.grid);
      break;
    case wire::ObstacleSpec::Kind::kMapId:
      if (query.obstacles.map_id != known_id) {
        DENSIK_FUZZ_CHECK(status.error_code() == grpc::StatusCode::NOT_FOUND);
        return 0;
      }
      grid = KnownGrid(query.outside_occupied);
      break;
  }
  // Everything the conversion accepts, the engine must solve.
  DENSIK_FUZZ_CHECK(status.ok());
  densik::fuzz::CheckResponse(*manipulator, grid ? &*grid : nullptr, response,
                              query.options.solve.base);
  return 0;
}

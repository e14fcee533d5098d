// libFuzzer target: a SolveBatchRequest from arbitrary bytes, then the engine's batch path:
// PrepareBatch (validation, conversion, lookup, obstacle preparation) and RunBatch on the
// worker thread, waited for with a bounded wait. Every result of an accepted batch is checked
// as a single solve's.
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>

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
  densik::v1::SolveBatchRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  server::Engine& engine = densik::fuzz::FuzzEngine();

  server::Engine::BatchJob job;
  const grpc::Status prepared = engine.PrepareBatch(request, &job);
  wire::BatchQuery query;
  const grpc::Status converted = wire::ToBatchQuery(request, engine.limits(), &query);
  if (!converted.ok()) {
    DENSIK_FUZZ_CHECK(prepared.error_code() == converted.error_code());
    DENSIK_FUZZ_CHECK(!prepared.error_message().empty());
    return 0;
  }
  if (!prepared.ok()) {
    // No map is registered in this process, and an unknown manipulator is NOT_FOUND too; the
    // present states are checked against the manipulator once it is known.
    const server::LoadedManipulator* arm = engine.catalog()->Find(query.manipulator);
    const bool bad_present =
        arm != nullptr && !wire::CheckCurrentStates(query.current_states, arm->manipulator).ok();
    DENSIK_FUZZ_CHECK(prepared.error_code() == (bad_present ? grpc::StatusCode::INVALID_ARGUMENT
                                                            : grpc::StatusCode::NOT_FOUND));
    return 0;
  }
  DENSIK_FUZZ_CHECK(query.obstacles.kind != wire::ObstacleSpec::Kind::kMapId);
  DENSIK_FUZZ_CHECK(job.query.targets.size() == query.targets.size());

  densik::v1::SolveBatchResponse response;
  std::mutex mutex;
  std::condition_variable cv;
  std::optional<grpc::Status> result;
  engine.RunBatch(
      job, &response, std::chrono::system_clock::time_point::max(), [] { return false; },
      [&](grpc::Status s) {
        std::lock_guard<std::mutex> lock(mutex);
        result = std::move(s);
        cv.notify_one();
      });
  {
    std::unique_lock<std::mutex> lock(mutex);
    // 64 targets on paper-6 take well under a second even under ASan; a hang is a finding.
    DENSIK_FUZZ_CHECK(
        cv.wait_for(lock, std::chrono::seconds(60), [&] { return result.has_value(); }));
  }
  DENSIK_FUZZ_CHECK(result->ok());
  DENSIK_FUZZ_CHECK(response.results_size() == static_cast<int>(query.targets.size()));
  const densik::OccupancyGrid* grid = nullptr;
  if (query.obstacles.kind == wire::ObstacleSpec::Kind::kInlineGrid) grid = &*query.obstacles.grid;
  for (const densik::v1::SolveResponse& r : response.results()) {
    densik::fuzz::CheckResponse(*job.manipulator, grid, r, job.query.options.solve.base);
  }
  return 0;
}

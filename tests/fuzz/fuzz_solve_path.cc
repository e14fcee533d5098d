// libFuzzer target: a SolvePathRequest from arbitrary bytes through Engine::SolvePath
// (validation, conversion, lookup, obstacle preparation, the path search and transitions) with
// a bounded deadline. An accepted path's answers are checked one by one as a single solve's,
// its switches recounted from step to step and every SAFE transition replayed.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "densik/fewest_switches.h"
#include "densik/wire/request_validation.h"
#include "fuzz_support.h"

namespace server = densik::server;
namespace wire = densik::wire;

namespace {

// The switches take `arm` to the answer's states, each module once.
void CheckTransition(const std::vector<int>& arm, const densik::v1::SolveResponse& r) {
  std::vector<int> config = arm;
  std::vector<bool> switched(arm.size(), false);
  for (const densik::v1::Switch& s : r.transition()) {
    DENSIK_FUZZ_CHECK(s.module() >= 0 && s.module() < static_cast<int>(arm.size()));
    const size_t m = static_cast<size_t>(s.module());
    DENSIK_FUZZ_CHECK(!switched[m] && config[m] == s.from_state());
    switched[m] = true;
    config[m] = s.to_state();
  }
  DENSIK_FUZZ_CHECK(config == std::vector<int>(r.states().begin(), r.states().end()));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  densik::fuzz::FuzzEngine();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  densik::v1::SolvePathRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  server::Engine& engine = densik::fuzz::FuzzEngine();
  densik::v1::SolvePathResponse response;
  const grpc::Status status = engine.SolvePath(
      request, &response, std::chrono::system_clock::now() + std::chrono::seconds(20));
  wire::PathQuery query;
  const grpc::Status converted = wire::ToPathQuery(request, engine.limits(), &query);
  if (!converted.ok()) {
    DENSIK_FUZZ_CHECK(status.error_code() == converted.error_code());
    DENSIK_FUZZ_CHECK(!status.error_message().empty());
    return 0;
  }
  if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) return 0;
  if (!status.ok()) {
    // No map is registered here; an unknown manipulator is NOT_FOUND too; the start is checked
    // against the manipulator once it is known.
    const server::LoadedManipulator* arm = engine.catalog()->Find(query.manipulator);
    const bool bad_start =
        arm != nullptr && !wire::CheckCurrentStates(query.current_states, arm->manipulator).ok();
    DENSIK_FUZZ_CHECK(status.error_code() == (bad_start ? grpc::StatusCode::INVALID_ARGUMENT
                                                        : grpc::StatusCode::NOT_FOUND));
    return 0;
  }
  DENSIK_FUZZ_CHECK(response.waypoints_size() == static_cast<int>(query.targets.size()));
  const server::LoadedManipulator& arm = *engine.catalog()->Find(query.manipulator);
  const densik::OccupancyGrid* grid = nullptr;
  if (query.obstacles.kind == wire::ObstacleSpec::Kind::kInlineGrid) grid = &*query.obstacles.grid;
  std::vector<int> present = query.current_states;
  int moved = 0, total = 0;
  for (const densik::v1::SolveResponse& r : response.waypoints()) {
    densik::fuzz::CheckResponse(arm, grid, r, query.options.solve.base);
    const int switches =
        densik::CountSwitches(present, std::vector<int>(r.states().begin(), r.states().end()));
    DENSIK_FUZZ_CHECK(r.has_switches() && r.switches() == switches);
    const bool safe = r.transition_status() == densik::v1::TRANSITION_SAFE;
    if (safe) CheckTransition(present, r);
    if (!r.converged() || (query.plan_transition && !safe)) continue;
    ++moved;
    total += switches;
    present.assign(r.states().begin(), r.states().end());
  }
  DENSIK_FUZZ_CHECK(response.converged_waypoints() == moved);
  DENSIK_FUZZ_CHECK(response.total_switches() == total);
  return 0;
}

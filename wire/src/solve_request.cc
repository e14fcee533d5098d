#include "densik/wire/solve_request.h"

#include "densik/wire/enums.h"
#include "densik/wire/geometry.h"

namespace densik::wire {

namespace {

template <typename Request>
void FillMap(const ObstacleMap& map, Request* request) {
  if (map.free_space()) return;
  if (map.transfer() == MapTransfer::kInline) {
    *request->mutable_grid() = map.grid();
  } else {
    request->set_map_id(map.id());
  }
}

}  // namespace

void FillOptions(const SolveSettings& settings, v1::SolveOptions* out) {
  out->set_avoidance(ToWire(settings.avoidance));
  if (settings.tolerance) out->set_tolerance(*settings.tolerance);
  out->set_outside_occupied(settings.outside_occupied);
  out->set_preset(settings.preset);
  out->set_search_mode(settings.search_mode);
  if (settings.beam_width) out->set_beam_width(*settings.beam_width);
  if (settings.node_budget) out->set_node_budget(*settings.node_budget);
  if (settings.time_budget_ms) out->set_time_budget_ms(*settings.time_budget_ms);
  out->set_objective(settings.objective);
  out->set_plan_transition(settings.plan_transition);
}

void FillObstacles(const ObstacleMap& map, v1::SolveRequest* request) { FillMap(map, request); }

void FillObstacles(const ObstacleMap& map, v1::SolveBatchRequest* request) {
  FillMap(map, request);
}

void FillObstacles(const ObstacleMap& map, v1::SolvePathRequest* request) { FillMap(map, request); }

v1::SolvePathRequest MakeSolvePathRequest(std::span<const Pose2> waypoints, const ObstacleMap& map,
                                          const SolveSettings& settings,
                                          std::optional<int> candidates) {
  v1::SolvePathRequest request;
  request.set_manipulator(settings.manipulator);
  request.mutable_waypoints()->Reserve(static_cast<int>(waypoints.size()));
  for (const Pose2& waypoint : waypoints) ToWire(waypoint, request.add_waypoints());
  FillObstacles(map, &request);
  FillOptions(settings, request.mutable_options());
  if (settings.base) ToWire(*settings.base, request.mutable_base());
  request.mutable_current_states()->Add(settings.current_states.begin(),
                                        settings.current_states.end());
  if (candidates) request.set_candidates(*candidates);
  return request;
}

v1::SolveRequest MakeSolveRequest(const Pose2& target, const ObstacleMap& map,
                                  const SolveSettings& settings) {
  v1::SolveRequest request;
  request.set_manipulator(settings.manipulator);
  ToWire(target, request.mutable_target());
  FillObstacles(map, &request);
  FillOptions(settings, request.mutable_options());
  if (settings.base) ToWire(*settings.base, request.mutable_base());
  request.mutable_current_states()->Add(settings.current_states.begin(),
                                        settings.current_states.end());
  return request;
}

v1::SolveBatchRequest MakeSolveBatchRequest(std::span<const Pose2> targets, const ObstacleMap& map,
                                            const SolveSettings& settings) {
  v1::SolveBatchRequest request;
  request.set_manipulator(settings.manipulator);
  request.mutable_targets()->Reserve(static_cast<int>(targets.size()));
  for (const Pose2& target : targets) ToWire(target, request.add_targets());
  FillObstacles(map, &request);
  FillOptions(settings, request.mutable_options());
  if (settings.base) ToWire(*settings.base, request.mutable_base());
  request.mutable_current_states()->Add(settings.current_states.begin(),
                                        settings.current_states.end());
  return request;
}

}  // namespace densik::wire

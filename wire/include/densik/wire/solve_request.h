// The requests a client builds from a target (or targets), an obstacle map and its settings.
#pragma once

#include <optional>
#include <span>

#include "densik/se2.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "densik/wire/obstacle_map.h"
#include "densik/wire/solve_settings.h"

namespace densik::wire {

/// A request for a target, map and settings (map_id or inline grid by the map's transfer).
v1::SolveRequest MakeSolveRequest(const Pose2& target, const ObstacleMap& map,
                                  const SolveSettings& settings);
v1::SolveBatchRequest MakeSolveBatchRequest(std::span<const Pose2> targets, const ObstacleMap& map,
                                            const SolveSettings& settings);

/// A path from settings.current_states (the start) through the waypoints; `candidates` unset =
/// the server's default.
v1::SolvePathRequest MakeSolvePathRequest(std::span<const Pose2> waypoints, const ObstacleMap& map,
                                          const SolveSettings& settings,
                                          std::optional<int> candidates = std::nullopt);

/// The settings as request options.
void FillOptions(const SolveSettings& settings, v1::SolveOptions* out);

/// Puts the map into a request: nothing for free space, else its id or its grid by its
/// transfer.
void FillObstacles(const ObstacleMap& map, v1::SolveRequest* request);
void FillObstacles(const ObstacleMap& map, v1::SolveBatchRequest* request);
void FillObstacles(const ObstacleMap& map, v1::SolvePathRequest* request);

}  // namespace densik::wire

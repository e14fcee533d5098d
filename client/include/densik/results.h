// What densik::Client's calls answer: the call's status and, when it is OK, its result; and
// what a solve sends (settings and obstacles, densik_wire's types).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <grpcpp/support/status.h>

#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/solver.h"
#include "densik/transition.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "densik/wire/enums.h"
#include "densik/wire/geometry.h"
#include "densik/wire/obstacle_map.h"
#include "densik/wire/solve_request.h"
#include "densik/wire/solve_settings.h"
#include "densik/wire/status_names.h"

namespace densik {

/// An absolute deadline. Every call takes one; unset means now + ClientOptions::timeout.
using Deadline = std::chrono::system_clock::time_point;

using wire::MapTransfer;
using wire::ObstacleMap;
using wire::SolveSettings;

/// What one call did to recover before its answer: map uploads after MAP_NOT_FOUND, a fallback
/// to the inline grid, and the client's own retries of UNAVAILABLE (RetryPolicy::until_deadline;
/// gRPC's own attempts are not seen here).
struct CallRecovery {
  int map_uploads = 0;
  bool map_inline = false;
  int retries = 0;
  /// Whether the call needed any recovery.
  bool any() const { return map_uploads > 0 || map_inline || retries > 0; }
};

/// The answer to one query: the call's status and, when it is OK, the solution.
struct SolveResult {
  grpc::Status status;
  /// States, frames, end pose, error, collision_free, first_colliding_module, converged and
  /// solve_time (the server's solver time) as the server sent them.
  Solution solution;
  v1::Outcome outcome = v1::OUTCOME_UNSPECIFIED;
  /// Whether the client uploaded the map (or fell back to inline) to answer this call.
  bool map_uploaded = false;
  /// What the server's search proved (converged, not found, unreachable, blocked).
  v1::Verdict verdict = v1::VERDICT_UNSPECIFIED;
  int64_t search_nodes = 0;  ///< Partial chains the search expanded after its greedy pass.
  /// With SolveSettings::current_states: the modules the answer changes from them.
  std::optional<int> switches = std::nullopt;
  /// The fewest-switches search proved that no converged configuration changes fewer.
  bool switches_minimal = false;
  /// SolveSettings::plan_transition: what the planner established, and (TRANSITION_SAFE) the
  /// switches in order.
  v1::TransitionStatus transition_status = v1::TRANSITION_STATUS_UNSPECIFIED;
  std::vector<Switch> transition = {};
  bool ok() const { return status.ok(); }
};

/// The answer to a SolveBatch: one result per target, in request order.
struct BatchResult {
  grpc::Status status;
  std::vector<SolveResult> results;
  double server_wall_time_us = 0.0;
  bool map_uploaded = false;
  bool ok() const { return status.ok(); }
};

/// The answer to a SolvePath: one result per waypoint, in order, each with its switches (and
/// transition) from the arm's configuration before it.
struct PathAnswer {
  grpc::Status status;
  std::vector<SolveResult> waypoints;
  int converged_waypoints = 0;  ///< Waypoints the arm moves to.
  int total_switches = 0;
  double server_wall_time_us = 0.0;
  bool map_uploaded = false;
  bool ok() const { return status.ok(); }
};

struct PutMapResult {
  grpc::Status status;
  std::string map_id;  ///< As computed by the server.
  bool already_present = false;
  uint64_t bytes = 0;
  bool ok() const { return status.ok(); }
};

struct ManipulatorResult {
  grpc::Status status;
  v1::Manipulator manipulator;
  bool ok() const { return status.ok(); }
};

struct ManipulatorListResult {
  grpc::Status status;
  std::vector<v1::Manipulator> manipulators;  ///< The default first.
  bool ok() const { return status.ok(); }
};

struct HealthResult {
  grpc::Status status;
  bool serving = false;
  std::string state;  ///< "SERVING", "NOT_SERVING", "UNKNOWN", "SERVICE_UNKNOWN".
  bool ok() const { return status.ok(); }
};

/// Converts a response (and the call's status) into a SolveResult.
SolveResult ToSolveResult(grpc::Status status, const v1::SolveResponse& response);
/// One SolveResult per answer of an OK batch.
BatchResult ToBatchResult(grpc::Status status, const v1::SolveBatchResponse& response);
PathAnswer ToPathAnswer(grpc::Status status, const v1::SolvePathResponse& response);

/// A proto request for a target, map and settings (map_id or inline grid by the map's
/// transfer).
using wire::MakeSolveBatchRequest;
using wire::MakeSolvePathRequest;
using wire::MakeSolveRequest;
/// A wire grid from a core grid.
inline v1::OccupancyGrid ToProtoGrid(const OccupancyGrid& grid) { return wire::ToWire(grid); }
/// The name of an outcome ("CONVERGED", "NOT_CONVERGED", "COLLISION", "UNREACHABLE").
using wire::OutcomeName;
/// The name of a status code ("OK", "UNAVAILABLE", ...).
using wire::StatusCodeName;

}  // namespace densik

// Requests read into core types. Every field of a request is validated here; a bad field gives
// INVALID_ARGUMENT (or RESOURCE_EXHAUSTED past a limit) with a message that names it, e.g.
// "targets[3].theta: must be finite, got nan", and details (error_reason.h) whose reason is
// INVALID_FIELD (LIMIT_EXCEEDED) with a BadRequest field violation of that path.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include <grpcpp/support/status.h>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/search.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "densik/wire/digest.h"
#include "densik/wire/query.h"
#include "densik/wire/request_limits.h"

namespace densik::wire {

/// @param field the field's path in the request, used in error messages.
grpc::Status ToPose(const v1::Pose2D& pose, std::string_view field, Pose2* out);

/// Validates and converts a grid: finite origin, finite resolution > 0, width * height within
/// the cell limit, and so the grid padded by the limits' widest sector arms
/// (RESOURCE_EXHAUSTED), and equal to
/// the number of cell bytes.
grpc::Status ToGrid(const v1::OccupancyGrid& grid, const std::string& field,
                    const RequestLimits& limits, bool outside_occupied, OccupancyGrid* out);

/// Validates options: known enum values, a finite tolerance >= 0 (unset = 0.2), search
/// parameters in range (a time budget above the limit: RESOURCE_EXHAUSTED). The preset (unset:
/// the limits' default) gives the search options; explicit parameters override them.
grpc::Status ToSearchOptions(const v1::SolveOptions& options, const RequestLimits& limits,
                             SearchOptions* out, bool* outside_occupied);

/// Parses a map id: 64 lowercase hexadecimal digits.
grpc::Status ToMapId(const std::string& map_id, const std::string& field, Digest* out);

/// The request's fields, its base (optional, finite: "base.theta: must be finite") in
/// out->options.solve.base. An unset tolerance leaves the paper's 0.2 with
/// out->tolerance_set false: the manipulator's default is the caller's to apply.
grpc::Status ToSolveQuery(const v1::SolveRequest& request, const RequestLimits& limits,
                          SolveQuery* out);

/// As ToSolveQuery, plus: at least one target (INVALID_ARGUMENT), at most max_batch
/// (RESOURCE_EXHAUSTED).
grpc::Status ToBatchQuery(const v1::SolveBatchRequest& request, const RequestLimits& limits,
                          BatchQuery* out);

/// Most configurations SolvePath keeps per waypoint.
inline constexpr int kMaxPathCandidates = 16;

/// A SolvePathRequest as core types (waypoints in PathQuery::targets), or INVALID_ARGUMENT /
/// RESOURCE_EXHAUSTED as ToBatchQuery; current_states is required.
grpc::Status ToPathQuery(const v1::SolvePathRequest& request, const RequestLimits& limits,
                         PathQuery* out);

/// The request's current_states against the manipulator it names: one state per module, each
/// in the module's range (INVALID_ARGUMENT naming "current_states" or "current_states[i]").
/// Empty is valid (no present configuration).
grpc::Status CheckCurrentStates(std::span<const int> current, const Manipulator& manipulator);

/// The grid of a PutObstacleMap (required), validated as ToGrid; its outside_occupied is false
/// (each request says its own).
grpc::Status ToUploadedGrid(const v1::PutObstacleMapRequest& request, const RequestLimits& limits,
                            OccupancyGrid* out);

}  // namespace densik::wire

// The one place where proto messages become core types and back. Every field of a request is
// validated here; a bad field gives INVALID_ARGUMENT (or RESOURCE_EXHAUSTED past a limit) with
// a message that names it, e.g. "targets[3].theta: must be finite, got nan".
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <grpcpp/support/status.h>

#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "sha256.h"

namespace densik::server {

/// Limits a request must stay within.
struct RequestLimits {
  /// Largest width * height of a grid (inline or uploaded).
  int64_t max_grid_cells = int64_t{1} << 24;
  /// Most targets in one SolveBatch.
  int max_batch = 10000;
  /// The search preset of requests that name none.
  SearchPreset default_preset = SearchPreset::kBalanced;
  /// Time budget of a search whose request sets none, in milliseconds (> 0).
  double default_time_budget_ms = 20.0;
  /// Largest time budget a request may ask for, in milliseconds.
  double max_time_budget_ms = 1000.0;
  /// Widest beam a request may ask for.
  int max_beam_width = 1024;
  /// Most SolveStream calls open at once (over all clients); one more is refused with
  /// RESOURCE_EXHAUSTED.
  int max_streams = 256;
};

/// The obstacles a request names.
struct ObstacleSpec {
  enum class Kind { kFreeSpace, kInlineGrid, kMapId };
  Kind kind = Kind::kFreeSpace;
  std::optional<OccupancyGrid> grid;  ///< kInlineGrid: with the request's outside_occupied.
  Digest map_id{};                    ///< kMapId.
};

/// A validated SolveRequest.
struct SolveQuery {
  std::string manipulator;  ///< Empty = the default.
  Pose2 target;
  ObstacleSpec obstacles;
  SearchOptions options;  ///< The preset resolved, explicit parameters applied.
  bool outside_occupied = false;
};

/// A validated SolveBatchRequest.
struct BatchQuery {
  std::string manipulator;
  std::vector<Pose2> targets;
  ObstacleSpec obstacles;
  SearchOptions options;
  bool outside_occupied = false;
};

/// @param field the field's path in the request, used in error messages.
grpc::Status ToPose(const v1::Pose2D& pose, std::string_view field, Pose2* out);

/// Validates and converts a grid: finite origin, finite resolution > 0, width * height within
/// the cell limit, and so the grid padded by the sector arms (RESOURCE_EXHAUSTED), and equal to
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

grpc::Status ToSolveQuery(const v1::SolveRequest& request, const RequestLimits& limits,
                          SolveQuery* out);

/// As ToSolveQuery, plus: at least one target (INVALID_ARGUMENT), at most max_batch
/// (RESOURCE_EXHAUSTED).
grpc::Status ToBatchQuery(const v1::SolveBatchRequest& request, const RequestLimits& limits,
                          BatchQuery* out);

/// Fills a response from a solution and its outcome.
void FromSolution(const Solution& solution, v1::Outcome outcome, v1::SolveResponse* out);

/// The wire value of a verdict.
v1::Verdict ToProtoVerdict(Verdict verdict);

/// Describes a manipulator and its densities.
void FromManipulator(const Manipulator& manipulator, const SectionDensities& densities,
                     bool is_default, v1::Manipulator* out);

}  // namespace densik::server

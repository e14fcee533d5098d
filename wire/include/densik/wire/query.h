// A Solve or SolveBatch request as core types, once validated (request_validation.h).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/search.h"
#include "densik/wire/digest.h"

namespace densik::wire {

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
  /// The preset resolved, explicit parameters applied; options.solve.base the request's base.
  SearchOptions options;
  bool outside_occupied = false;
  /// Whether the request set a tolerance; if not, the manipulator's default applies
  /// (options.solve.tolerance holds the paper's until then).
  bool tolerance_set = false;
  /// The arm's present configuration (empty = unknown); checked against the manipulator by
  /// CheckCurrentStates once it is known.
  std::vector<int> current_states;
  /// OBJECTIVE_FEWEST_SWITCHES (current_states is then not empty).
  bool fewest_switches = false;
  /// SolveOptions.plan_transition (current_states is then not empty).
  bool plan_transition = false;
};

/// A validated SolveBatchRequest.
struct BatchQuery {
  std::string manipulator;
  std::vector<Pose2> targets;
  ObstacleSpec obstacles;
  SearchOptions options;
  bool outside_occupied = false;
  bool tolerance_set = false;
  std::vector<int> current_states;
  bool fewest_switches = false;
  bool plan_transition = false;
};

/// A validated SolvePathRequest: the waypoints in `targets`, the start in `current_states`.
struct PathQuery : BatchQuery {
  int candidates = 4;
};

}  // namespace densik::wire

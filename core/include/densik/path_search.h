// A controller's whole path at once: one configuration per waypoint such that as many waypoints
// as can converge do, with the fewest switches in all from the start configuration. Candidates
// per waypoint come from fewest-switches searches (from the kept configurations of the previous
// waypoint, and several distinct ones from the cheapest of them); a shortest path over the
// candidates (dynamic programming, a switch costing one) picks the configurations.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/transition.h"

namespace densik {

struct PathOptions {
  /// The search of every candidate (preset, tolerance, base, time budget per search).
  SearchOptions search;
  /// Configurations kept per waypoint (>= 1); 1 follows the path greedily.
  int candidates = 4;
  /// Every step's switches ordered safely (PlanTransition); steps without a safe order are
  /// not taken when another candidate has one.
  bool plan_transitions = false;
  TransitionOptions transition;
  /// The whole path's deadline.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

/// The answer for one waypoint.
struct PathWaypoint {
  /// The configuration chosen (converged), or, when no candidate converged (or, planning, none
  /// had a safe transition), the best effort of the search from the arm's configuration.
  SearchResult search;
  /// The arm moves to `search`'s configuration; otherwise it stays where it was.
  bool moved = false;
  /// The arm's configuration before this waypoint.
  std::vector<int> previous;
  /// With PathOptions::plan_transitions and a converged answer: the plan from `previous`
  /// (kSafe when moved).
  std::optional<Transition> transition;
};

struct PathResult {
  std::vector<PathWaypoint> waypoints;
  /// Waypoints the arm moves to.
  int converged = 0;
  /// Switches of those steps, in all.
  int total_switches = 0;
  /// False when the deadline stopped the search before the last waypoint (`waypoints` then
  /// holds the answers of those before it).
  bool complete = true;
};

/// @throws std::invalid_argument on an invalid start configuration, options or waypoint (as
///         SearchFewestSwitches) or candidates < 1.
PathResult SearchPath(const Searcher& searcher, std::span<const Pose2> waypoints,
                      const ObstacleField* obstacles, std::span<const int> start,
                      const PathOptions& options);

}  // namespace densik

// densik-sim --paths: a controller's use. Each path's waypoints are solved in turn, the arm
// moving to every converged answer; with the fewest-switches objective each query starts from
// the arm's present configuration. Reports convergence, switches per step and time per
// waypoint for each preset and objective.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "densik/search.h"
#include "densik/sectors.h"

namespace densik::sim {

/// One row of the report: a preset with an objective.
struct PathReport {
  std::string name;
  int waypoints = 0;
  int converged = 0;
  /// Steps (waypoints after a path's first) whose answer converged from a present
  /// configuration, the switches they made in all, and how many made none.
  int converged_steps = 0;
  long long switches = 0;
  int zero_switch_steps = 0;
  /// Fewest-switches steps whose minimum was proved.
  int minimal_steps = 0;
  /// With transitions: converged steps whose switches have a safe order (PlanTransition).
  int safe_transitions = 0;
  double median_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
};

/// Solves every path with `preset`, independently (fewest_switches false) or with the
/// fewest-switches objective. Path k runs over fields[k % fields.size()]. With `transitions`
/// every converged step's switches are planned (the fewest-switches search then prefers
/// answers with a safe order, as the server's plan_transition does); the time includes it.
PathReport RunPaths(const Searcher& searcher, const std::vector<std::vector<Pose2>>& paths,
                    const std::vector<const ObstacleField*>& fields, SearchPreset preset,
                    bool fewest_switches, std::chrono::nanoseconds time_budget,
                    bool transitions = false);

/// SolvePath's search (SearchPath) over every path from the preset's answer to its first
/// waypoint: the report's times are per path, not per waypoint.
PathReport RunWholePaths(const Searcher& searcher, const std::vector<std::vector<Pose2>>& paths,
                         const std::vector<const ObstacleField*>& fields, SearchPreset preset,
                         int candidates, std::chrono::nanoseconds time_budget, bool transitions);

/// The SolvePath reports as a table on stdout.
void PrintWholePathReports(const std::vector<PathReport>& reports);

/// The report as a table on stdout.
void PrintPathReports(const std::vector<PathReport>& reports, size_t paths, size_t maps);

nlohmann::json PathReportsJson(const std::vector<PathReport>& reports);

}  // namespace densik::sim

#include "sim_paths.h"

#include <algorithm>
#include <cstdio>
#include <optional>

#include "densik/fewest_switches.h"
#include "densik/path_search.h"
#include "densik/transition.h"

namespace densik::sim {
namespace {

using Clock = std::chrono::steady_clock;

double NearestRank(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(p * static_cast<double>(values.size())));
  return values[std::min(values.size(), std::max<size_t>(rank, 1)) - 1];
}

// A plan's bounds as the server's: 4,096 motions, within the query's time budget.
TransitionOptions PlanOptions(const SearchOptions& options) {
  TransitionOptions t;
  t.max_motions = 4096;
  t.time_budget = options.time_budget;
  return t;
}

struct Answer {
  std::vector<int> states;
  bool converged = false;
  bool minimal = false;
};

Answer SolveWaypoint(const Searcher& searcher, const Pose2& target, const ObstacleField* field,
                     const SearchOptions& options, const std::optional<std::vector<int>>& present,
                     bool fewest_switches, bool transitions) {
  if (fewest_switches && present) {
    ConfigurationFilter safe;
    if (transitions && field != nullptr) {
      safe = [&](std::span<const int> s) {
        return PlanTransition(field, searcher.solver().manipulator(), *present, s,
                              searcher.solver().manipulator().base(), PlanOptions(options))
                   .status == TransitionStatus::kSafe;
      };
    }
    const SwitchSearchResult r =
        SearchFewestSwitches(searcher, target, field, options, *present, safe);
    return {r.search.solution.states, r.search.solution.converged, r.minimal};
  }
  const SearchResult r = searcher.Search(target, field, options);
  return {r.solution.states, r.solution.converged, false};
}

}  // namespace

PathReport RunPaths(const Searcher& searcher, const std::vector<std::vector<Pose2>>& paths,
                    const std::vector<const ObstacleField*>& fields, SearchPreset preset,
                    bool fewest_switches, std::chrono::nanoseconds time_budget, bool transitions) {
  PathReport report;
  report.name = std::string(PresetName(preset)) + (fewest_switches ? " FEWEST_SWITCHES" : "") +
                (transitions ? " +plan" : "");
  SearchOptions options = PresetOptions(preset);
  options.time_budget = time_budget;
  std::vector<double> times_us;
  for (size_t k = 0; k < paths.size(); ++k) {
    const ObstacleField* field = fields[k % fields.size()];
    std::optional<std::vector<int>> present;  // the arm's configuration; none before the first
    for (const Pose2& target : paths[k]) {
      const auto start = Clock::now();
      const Answer answer =
          SolveWaypoint(searcher, target, field, options, present, fewest_switches, transitions);
      bool safe = false;
      if (transitions && field != nullptr && present && answer.converged) {
        safe = PlanTransition(field, searcher.solver().manipulator(), *present, answer.states,
                              searcher.solver().manipulator().base(), PlanOptions(options))
                   .status == TransitionStatus::kSafe;
      }
      times_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
      ++report.waypoints;
      if (!answer.converged) continue;  // the arm stays where it is
      ++report.converged;
      if (present) {
        const int switches = CountSwitches(*present, answer.states);
        ++report.converged_steps;
        report.switches += switches;
        report.zero_switch_steps += switches == 0;
        report.minimal_steps += answer.minimal;
        report.safe_transitions += safe;
      }
      present = answer.states;
    }
  }
  report.median_us = NearestRank(times_us, 0.5);
  report.p99_us = NearestRank(times_us, 0.99);
  report.max_us = NearestRank(times_us, 1.0);
  return report;
}

void PrintPathReports(const std::vector<PathReport>& reports, size_t paths, size_t maps) {
  std::printf(
      "\n%zu paths over %zu maps (tolerance 0.2): each waypoint in turn, the arm moving "
      "to every converged answer\n",
      paths, maps);
  std::printf("%-32s %10s %14s %12s %10s %11s %10s %10s %10s\n", "preset / objective", "converged",
              "switches/step", "zero-switch", "proved min", "safe plans", "median us", "p99 us",
              "max us");
  for (const PathReport& r : reports) {
    const double steps = std::max(1, r.converged_steps);
    std::printf("%-32s %9.2f%% %14.2f %11.1f%% %9.1f%% %10.1f%% %10.1f %10.1f %10.1f\n",
                r.name.c_str(), 100.0 * r.converged / std::max(1, r.waypoints), r.switches / steps,
                100.0 * r.zero_switch_steps / steps, 100.0 * r.minimal_steps / steps,
                100.0 * r.safe_transitions / steps, r.median_us, r.p99_us, r.max_us);
  }
}

PathReport RunWholePaths(const Searcher& searcher, const std::vector<std::vector<Pose2>>& paths,
                         const std::vector<const ObstacleField*>& fields, SearchPreset preset,
                         int candidates, std::chrono::nanoseconds time_budget, bool transitions) {
  PathReport report;
  report.name = std::string(PresetName(preset)) + " SolvePath c=" + std::to_string(candidates) +
                (transitions ? " +plan" : "");
  PathOptions options;
  options.search = PresetOptions(preset);
  options.search.time_budget = time_budget;
  options.candidates = candidates;
  options.plan_transitions = transitions;
  options.transition = PlanOptions(options.search);
  options.transition.max_motions = 512;  // as the server's SolvePath
  std::vector<double> times_us;
  for (size_t k = 0; k < paths.size(); ++k) {
    const ObstacleField* field = fields[k % fields.size()];
    const SearchResult first = searcher.Search(paths[k].front(), field, options.search);
    if (!first.solution.converged) continue;  // no start configuration for this path
    const auto start = Clock::now();
    const PathResult r = SearchPath(searcher, paths[k], field, first.solution.states, options);
    times_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
    report.waypoints += static_cast<int>(paths[k].size());
    report.converged += r.converged;
    report.converged_steps += r.converged;
    report.switches += r.total_switches;
    for (const PathWaypoint& w : r.waypoints) {
      if (!w.moved) continue;
      report.zero_switch_steps += w.previous == w.search.solution.states;
      report.safe_transitions += w.transition && w.transition->status == TransitionStatus::kSafe;
    }
  }
  report.median_us = NearestRank(times_us, 0.5);
  report.p99_us = NearestRank(times_us, 0.99);
  report.max_us = NearestRank(times_us, 1.0);
  return report;
}

void PrintWholePathReports(const std::vector<PathReport>& reports) {
  std::printf(
      "\nSolvePath's search, each path at once from the preset's answer to its first "
      "waypoint (times per path)\n");
  std::printf("%-34s %10s %14s %12s %12s %10s %10s %10s\n", "preset / candidates", "moved",
              "switches/step", "zero-switch", "safe plans", "median ms", "p99 ms", "max ms");
  for (const PathReport& r : reports) {
    const double steps = std::max(1, r.converged_steps);
    std::printf("%-34s %9.2f%% %14.2f %11.1f%% %11.1f%% %10.2f %10.2f %10.2f\n", r.name.c_str(),
                100.0 * r.converged / std::max(1, r.waypoints), r.switches / steps,
                100.0 * r.zero_switch_steps / steps, 100.0 * r.safe_transitions / steps,
                r.median_us / 1000, r.p99_us / 1000, r.max_us / 1000);
  }
}

nlohmann::json PathReportsJson(const std::vector<PathReport>& reports) {
  nlohmann::json out = nlohmann::json::array();
  for (const PathReport& r : reports) {
    out.push_back({{"name", r.name},
                   {"waypoints", r.waypoints},
                   {"converged", r.converged},
                   {"converged_steps", r.converged_steps},
                   {"switches", r.switches},
                   {"zero_switch_steps", r.zero_switch_steps},
                   {"minimal_steps", r.minimal_steps},
                   {"safe_transitions", r.safe_transitions},
                   {"median_us", r.median_us},
                   {"p99_us", r.p99_us},
                   {"max_us", r.max_us}});
  }
  return out;
}

}  // namespace densik::sim

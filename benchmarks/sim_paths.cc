#include "sim_paths.h"

#include <algorithm>
#include <cstdio>
#include <optional>

#include "densik/fewest_switches.h"

namespace densik::sim {
namespace {

using Clock = std::chrono::steady_clock;

double NearestRank(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(p * static_cast<double>(values.size())));
  return values[std::min(values.size(), std::max<size_t>(rank, 1)) - 1];
}

struct Answer {
  std::vector<int> states;
  bool converged = false;
  bool minimal = false;
};

Answer SolveWaypoint(const Searcher& searcher, const Pose2& target, const ObstacleField* field,
                     const SearchOptions& options, const std::optional<std::vector<int>>& present,
                     bool fewest_switches) {
  if (fewest_switches && present) {
    const SwitchSearchResult r = SearchFewestSwitches(searcher, target, field, options, *present);
    return {r.search.solution.states, r.search.solution.converged, r.minimal};
  }
  const SearchResult r = searcher.Search(target, field, options);
  return {r.solution.states, r.solution.converged, false};
}

}  // namespace

PathReport RunPaths(const Searcher& searcher, const std::vector<std::vector<Pose2>>& paths,
                    const std::vector<const ObstacleField*>& fields, SearchPreset preset,
                    bool fewest_switches, std::chrono::nanoseconds time_budget) {
  PathReport report;
  report.name = std::string(PresetName(preset)) + (fewest_switches ? " FEWEST_SWITCHES" : "");
  SearchOptions options = PresetOptions(preset);
  options.time_budget = time_budget;
  std::vector<double> times_us;
  for (size_t k = 0; k < paths.size(); ++k) {
    const ObstacleField* field = fields[k % fields.size()];
    std::optional<std::vector<int>> present;  // the arm's configuration; none before the first
    for (const Pose2& target : paths[k]) {
      const auto start = Clock::now();
      const Answer answer =
          SolveWaypoint(searcher, target, field, options, present, fewest_switches);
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
  std::printf("%-26s %10s %14s %12s %10s %10s %10s %10s\n", "preset / objective", "converged",
              "switches/step", "zero-switch", "proved min", "median us", "p99 us", "max us");
  for (const PathReport& r : reports) {
    const double steps = std::max(1, r.converged_steps);
    std::printf("%-26s %9.2f%% %14.2f %11.1f%% %9.1f%% %10.1f %10.1f %10.1f\n", r.name.c_str(),
                100.0 * r.converged / std::max(1, r.waypoints), r.switches / steps,
                100.0 * r.zero_switch_steps / steps, 100.0 * r.minimal_steps / steps, r.median_us,
                r.p99_us, r.max_us);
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
                   {"median_us", r.median_us},
                   {"p99_us", r.p99_us},
                   {"max_us", r.max_us}});
  }
  return out;
}

}  // namespace densik::sim

// What a run over paths measured (densik-loadtest --paths): convergence, the switches the
// answers make, recounted from the states the server returned, and the time per waypoint.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

#include "densik/client.h"
#include "stats.h"

namespace densik::loadtest {

struct PathReport {
  int64_t paths = 0;      ///< Paths started.
  int64_t waypoints = 0;  ///< Waypoints answered (OK).
  int64_t converged = 0;
  /// Converged answers from a known present configuration (a path's waypoints after its first
  /// converged one, or every waypoint with --current), their switches in all, how many made
  /// none and how many the server proved minimal (switches_minimal).
  int64_t converged_steps = 0;
  int64_t switches = 0;
  int64_t zero_switch_steps = 0;
  int64_t minimal_steps = 0;
  /// Answers whose `switches` differs from the recount (or is missing, or present without a
  /// present configuration): errors.
  int64_t switch_mismatches = 0;
  LatencySummary time_us;  ///< Per answered waypoint, as the client saw it.
};

// Collects PathReport from any thread.
class PathTally {
 public:
  void StartPath();
  /// One waypoint's answer. @param present the arm's configuration when it was asked (none
  /// before a path's first converged answer without --current).
  void Add(const std::optional<std::vector<int>>& present, const SolveResult& result,
           double latency_us);
  bool used() const;
  PathReport Finish();

 private:
  mutable std::mutex mutex_;
  PathReport report_;
  std::vector<double> times_us_;
};

}  // namespace densik::loadtest

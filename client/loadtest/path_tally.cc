#include "path_tally.h"

#include <algorithm>

#include "densik/fewest_switches.h"

namespace densik::loadtest {

void PathTally::StartPath() {
  std::lock_guard lock(mutex_);
  ++report_.paths;
}

void PathTally::Add(const std::optional<std::vector<int>>& present, const SolveResult& result,
                    double latency_us) {
  if (!result.ok()) return;
  std::lock_guard lock(mutex_);
  ++report_.waypoints;
  times_us_.push_back(latency_us);
  if (!present) {
    report_.switch_mismatches += result.switches.has_value();
  } else if (present->size() != result.solution.states.size()) {
    ++report_.switch_mismatches;  // no answer of the arm's modules to recount
  } else {
    const int recount = CountSwitches(*present, result.solution.states);
    report_.switch_mismatches += result.switches != recount;
    if (result.solution.converged) {
      ++report_.converged_steps;
      report_.switches += recount;
      report_.zero_switch_steps += recount == 0;
      report_.minimal_steps += result.switches_minimal;
    }
  }
  report_.converged += result.solution.converged;
}

bool PathTally::used() const {
  std::lock_guard lock(mutex_);
  return report_.paths > 0;
}

PathReport PathTally::Finish() {
  std::lock_guard lock(mutex_);
  std::sort(times_us_.begin(), times_us_.end());
  report_.time_us = Summarize(times_us_);
  return report_;
}

}  // namespace densik::loadtest

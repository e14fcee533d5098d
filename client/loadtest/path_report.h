// densik-loadtest's report of a run over paths (PathReport) as text and as JSON.
#pragma once

#include <nlohmann/json.hpp>

#include "path_tally.h"

namespace densik::loadtest {

/// Counts, the ratios (switches per converged step, shares of zero-switch and minimal steps)
/// and the time per waypoint in microseconds.
nlohmann::json PathJson(const PathReport& r);

void PrintPaths(const PathReport& r);

}  // namespace densik::loadtest

#include "path_report.h"

#include <algorithm>
#include <cstdio>

namespace densik::loadtest {
namespace {

double Share(int64_t part, int64_t whole) {
  return whole > 0 ? static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

}  // namespace

nlohmann::json PathJson(const PathReport& r) {
  const LatencySummary& t = r.time_us;
  return {{"paths", r.paths},
          {"waypoints", r.waypoints},
          {"converged", r.converged},
          {"converged_share", Share(r.converged, r.waypoints)},
          {"converged_steps", r.converged_steps},
          {"switches", r.switches},
          {"switches_per_step", Share(r.switches, r.converged_steps)},
          {"zero_switch_steps", r.zero_switch_steps},
          {"zero_switch_share", Share(r.zero_switch_steps, r.converged_steps)},
          {"minimal_steps", r.minimal_steps},
          {"minimal_share", Share(r.minimal_steps, r.converged_steps)},
          {"switch_mismatches", r.switch_mismatches},
          {"waypoint_us", {{"p50", t.p50}, {"p99", t.p99}, {"max", t.max}, {"mean", t.mean}}}};
}

void PrintPaths(const PathReport& r) {
  std::printf("  Paths:        %lld paths, %lld waypoints answered, %lld converged (%.2f%%)\n",
              static_cast<long long>(r.paths), static_cast<long long>(r.waypoints),
              static_cast<long long>(r.converged), 100.0 * Share(r.converged, r.waypoints));
  std::printf(
      "  Steps:        %lld converged from a present configuration: %.3f switches per step, "
      "%.1f%% with none, %.1f%% proved minimal\n",
      static_cast<long long>(r.converged_steps), Share(r.switches, r.converged_steps),
      100.0 * Share(r.zero_switch_steps, r.converged_steps),
      100.0 * Share(r.minimal_steps, r.converged_steps));
  std::printf("  Per waypoint: p50 %.1f us  p99 %.1f us  max %.1f us (client-observed)\n",
              r.time_us.p50, r.time_us.p99, r.time_us.max);
  std::printf("  Switches:     %lld answers whose `switches` differs from the recount%s\n",
              static_cast<long long>(r.switch_mismatches),
              r.switch_mismatches > 0 ? " (errors)" : "");
}

}  // namespace densik::loadtest

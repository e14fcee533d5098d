// densik-loadtest's report: a phase as text and as JSON, the comparison with Ping, and the
// latency figure (the percentile curves of the phases).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "recorder.h"

namespace densik::loadtest {

nlohmann::json PhaseJson(const PhaseResult& r);

void PrintPhase(const PhaseResult& r, const std::string& title);

/// The method's latency against another phase's (p50, p90, p99, mean) and its share of that
/// phase's throughput (rps), printed in one line.
nlohmann::json PrintRatios(const PhaseResult& method, const PhaseResult& reference,
                           const std::string& reference_name);
/// PrintRatios against Ping.
nlohmann::json PrintPingRatios(const PhaseResult& method, const PhaseResult& ping);

/// Every phase's latency by percentile on one log-scale axis, with p50, p90, p99 and p99.9
/// marked.
std::string LatencyFigureSvg(const std::vector<const PhaseResult*>& phases);

}  // namespace densik::loadtest

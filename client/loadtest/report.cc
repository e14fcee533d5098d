#include "report.h"

#include <algorithm>
#include <cstdio>

#include "densik/viz/latency_plot.h"
#include "path_report.h"

namespace densik::loadtest {

using nlohmann::json;

namespace {

json SummaryJson(const LatencySummary& s) {
  return {{"min", s.min}, {"mean", s.mean}, {"p50", s.p50}, {"p90", s.p90},
          {"p99", s.p99}, {"p999", s.p999}, {"max", s.max}};
}

}  // namespace

json PhaseJson(const PhaseResult& r) {
  json histogram = json::array();
  for (const HistogramBin& b : r.histogram) {
    histogram.push_back({{"lower_us", b.lower}, {"upper_us", b.upper}, {"count", b.count}});
  }
  json out = {{"method", r.method},
              {"count", r.count},
              {"errors", r.errors},
              {"codes", r.codes},
              {"duration_s", r.duration_s},
              {"rps", r.rps},
              {"latency_us", SummaryJson(r.latency)},
              {"histogram", histogram}};
  if (r.method != "ping") {
    out["server_mean_us"] = r.server_mean_us;
    out["targets"] = r.targets;
    out["targets_per_s"] = r.targets_per_s;
    out["recoveries"] = {{"calls", r.recoveries.calls},
                         {"map_uploads", r.recoveries.map_uploads},
                         {"map_inline", r.recoveries.map_inline},
                         {"retries", r.recoveries.retries}};
  }
  if (r.paths) out["paths"] = PathJson(*r.paths);
  return out;
}

void PrintPhase(const PhaseResult& r, const std::string& title) {
  std::printf("\n%s\n", title.c_str());
  std::printf("  Count:        %lld\n", static_cast<long long>(r.count));
  std::printf("  Total:        %.3f s\n", r.duration_s);
  std::printf("  Requests/sec: %.1f\n", r.rps);
  if (r.method == "batch" || r.method == "stream" || r.method == "solve") {
    std::printf("  Targets/sec:  %.1f\n", r.targets_per_s);
  }
  const LatencySummary& s = r.latency;
  std::printf(
      "  Latency (us): min %.1f  mean %.1f  p50 %.1f  p90 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n",
      s.min, s.mean, s.p50, s.p90, s.p99, s.p999, s.max);
  if (r.method != "ping") {
    std::printf("  Server time:  %.1f us per call (%s)\n", r.server_mean_us,
                r.method == "batch" ? "batch wall time" : "solver");
    const Recoveries& rec = r.recoveries;
    std::printf(
        "  Recovered:    %lld calls (%lld map uploads, %lld sent inline, %lld retries of "
        "UNAVAILABLE)\n",
        static_cast<long long>(rec.calls), static_cast<long long>(rec.map_uploads),
        static_cast<long long>(rec.map_inline), static_cast<long long>(rec.retries));
  }
  if (r.paths) PrintPaths(*r.paths);
  std::printf("  Histogram (us, upper edge):\n");
  size_t peak = 1;
  for (const HistogramBin& b : r.histogram) peak = std::max(peak, b.count);
  for (const HistogramBin& b : r.histogram) {
    const int bar =
        static_cast<int>(40.0 * static_cast<double>(b.count) / static_cast<double>(peak));
    std::printf("    %10.1f [%8zu] |%s\n", b.upper, b.count, std::string(bar, '#').c_str());
  }
  std::printf("  Status codes:\n");
  for (const auto& [code, n] : r.codes) {
    std::printf("    [%s] %lld responses\n", code.c_str(), static_cast<long long>(n));
  }
}

json PrintRatios(const PhaseResult& method, const PhaseResult& reference,
                 const std::string& reference_name) {
  auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
  const json ratios = {{"p50", ratio(method.latency.p50, reference.latency.p50)},
                       {"p90", ratio(method.latency.p90, reference.latency.p90)},
                       {"p99", ratio(method.latency.p99, reference.latency.p99)},
                       {"mean", ratio(method.latency.mean, reference.latency.mean)},
                       {"rps", ratio(method.rps, reference.rps)}};
  std::printf("\n%s/%s: p50 %.3fx, p90 %.3fx, p99 %.3fx latency; %.3f of %s's throughput\n",
              method.method.c_str(), reference_name.c_str(), ratios["p50"].get<double>(),
              ratios["p90"].get<double>(), ratios["p99"].get<double>(), ratios["rps"].get<double>(),
              reference_name.c_str());
  return ratios;
}

json PrintPingRatios(const PhaseResult& method, const PhaseResult& ping) {
  return PrintRatios(method, ping, "Ping");
}

namespace {

viz::LatencyCurve CurveOf(const PhaseResult& r) {
  char label[256];
  std::snprintf(label, sizeof(label), "%s: %lld calls, p50 %.1f us, p99 %.1f us, %.0f rps",
                r.method.c_str(), static_cast<long long>(r.count), r.latency.p50, r.latency.p99,
                r.rps);
  viz::LatencyCurve curve{label, {}, {}};
  for (const PercentileValue& p : r.curve) curve.points.push_back({p.percentile, p.value});
  if (r.curve.empty()) return curve;
  const double deepest = r.curve.back().percentile;
  for (const auto& [percentile, value] : {std::pair{50.0, r.latency.p50},
                                          {90.0, r.latency.p90},
                                          {99.0, r.latency.p99},
                                          {99.9, r.latency.p999}}) {
    if (percentile <= deepest) curve.marks.push_back({percentile, value});
  }
  return curve;
}

}  // namespace

std::string LatencyFigureSvg(const std::vector<const PhaseResult*>& phases) {
  std::vector<viz::LatencyCurve> curves;
  for (const PhaseResult* p : phases) curves.push_back(CurveOf(*p));
  return viz::LatencyPercentilePlotSvg(curves, "densik-loadtest: latency by percentile");
}

}  // namespace densik::loadtest

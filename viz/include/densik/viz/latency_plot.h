// Latency by percentile as HdrHistogram plots it: across, the percentile on a log axis of
// 1 / (1 - p) (0 %, 90 %, 99 %, 99.9 % ... evenly spaced), up, the latency; the tail is what
// the figure shows.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace densik::viz {

struct PercentilePoint {
  double percentile = 0.0;  ///< 0 <= percentile < 100
  double value_us = 0.0;
};

struct LatencyCurve {
  std::string label;                    ///< The legend's line.
  std::vector<PercentilePoint> points;  ///< The curve, by ascending percentile.
  std::vector<PercentilePoint> marks;   ///< Dots with their values (e.g. p50, p99).
};

/// Every curve on one pair of axes, the percentile axis long enough for the deepest point and
/// at least to 99.9 %.
std::string LatencyPercentilePlotSvg(std::span<const LatencyCurve> curves,
                                     const std::string& title);

/// A percentile's label as the axis writes it: "0%", "90%", "99.9%".
std::string PercentileLabel(double percentile);

}  // namespace densik::viz

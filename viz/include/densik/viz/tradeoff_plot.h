// The trade-off of search variants: convergence against the median time per query (log
// scale), the p99 as a whisker to the right, each variant labelled.
#pragma once

#include <span>
#include <string>

namespace densik::viz {

struct TradeoffPoint {
  std::string name;
  double converged_pct = 0.0;
  double median_us = 0.0;
  double p99_us = 0.0;
};

/// @param tolerance the convergence tolerance the percentages are at, as written on the axis.
std::string TradeoffPlotSvg(std::span<const TradeoffPoint> points, const std::string& title,
                            const std::string& tolerance);

}  // namespace densik::viz

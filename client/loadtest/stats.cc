#include "stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace densik::loadtest {

double Percentile(std::span<const double> sorted, double p) {
  if (sorted.empty()) return 0.0;
  const double n = static_cast<double>(sorted.size());
  // Rank 1..n; the tiny slack keeps p * n / 100 = 50.000000001 from rounding up a rank.
  const double rank = std::ceil(p / 100.0 * n - 1e-9);
  const size_t index = static_cast<size_t>(std::clamp(rank, 1.0, n)) - 1;
  return sorted[index];
}

LatencySummary Summarize(std::span<const double> sorted) {
  LatencySummary s;
  s.count = sorted.size();
  if (sorted.empty()) return s;
  s.min = sorted.front();
  s.max = sorted.back();
  s.mean = std::accumulate(sorted.begin(), sorted.end(), 0.0) / static_cast<double>(s.count);
  s.p50 = Percentile(sorted, 50);
  s.p90 = Percentile(sorted, 90);
  s.p99 = Percentile(sorted, 99);
  s.p999 = Percentile(sorted, 99.9);
  return s;
}

std::vector<HistogramBin> Histogram(std::span<const double> sorted, int bins) {
  std::vector<HistogramBin> out;
  if (sorted.empty() || bins < 1) return out;
  const double lo = sorted.front();
  const double hi = sorted.back();
  if (!(hi > lo)) return {HistogramBin{lo, hi, sorted.size()}};
  const double width = (hi - lo) / bins;
  out.resize(static_cast<size_t>(bins));
  for (int b = 0; b < bins; ++b) {
    out[static_cast<size_t>(b)].lower = lo + b * width;
    out[static_cast<size_t>(b)].upper = b + 1 == bins ? hi : lo + (b + 1) * width;
  }
  for (double v : sorted) {
    const int b = std::min(bins - 1, static_cast<int>((v - lo) / width));
    ++out[static_cast<size_t>(b)].count;
  }
  return out;
}

std::vector<PercentileValue> PercentileCurve(std::span<const double> sorted) {
  std::vector<PercentileValue> curve;
  if (sorted.empty()) return curve;
  const double n = static_cast<double>(sorted.size());
  constexpr int kPerDecade = 20;
  for (int k = 0;; ++k) {
    const double tail = std::pow(10.0, -static_cast<double>(k) / kPerDecade);  // 1 - p
    if (tail * n <= 1.0 + 1e-9) break;  // the samples resolve no deeper than 1 - 1/n
    const double p = 100.0 * (1.0 - tail);
    curve.push_back({p, Percentile(sorted, p)});
  }
  curve.push_back({100.0 * (1.0 - 1.0 / n), sorted.back()});
  return curve;
}

}  // namespace densik::loadtest

// Latency statistics of densik-loadtest: percentiles by nearest rank and a linear histogram,
// as ghz reports them.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace densik::loadtest {

/// The p-th percentile (0 <= p <= 100) of sorted samples by nearest rank: the smallest sample
/// with at least p percent of the samples at or below it (p = 0 gives the minimum). 0 when
/// there is no sample.
double Percentile(std::span<const double> sorted, double p);

/// Summary of a set of latencies (any unit; the tool uses microseconds).
struct LatencySummary {
  size_t count = 0;
  double min = 0, mean = 0, p50 = 0, p90 = 0, p99 = 0, p999 = 0, max = 0;
};

/// @param sorted samples in ascending order.
LatencySummary Summarize(std::span<const double> sorted);

/// One bar of a histogram: samples in [lower, upper) (the last bar includes its upper edge).
struct HistogramBin {
  double lower = 0;
  double upper = 0;
  size_t count = 0;
};

/// `bins` equal-width bars from the minimum to the maximum of sorted samples; a single bar when
/// all samples are equal, none when there is no sample.
std::vector<HistogramBin> Histogram(std::span<const double> sorted, int bins);

/// A latency at a percentile (0 <= percentile < 100).
struct PercentileValue {
  double percentile = 0;
  double value = 0;
};

/// The percentile curve of sorted samples as HdrHistogram plots it: points evenly spaced on a
/// log axis of 1 / (1 - p) (twenty a decade: 0 %, 10.9 %, ... 90 %, ... 99 %), by nearest rank,
/// then the maximum at the deepest percentile the samples resolve (1 - 1 / n). Empty when there
/// is no sample.
std::vector<PercentileValue> PercentileCurve(std::span<const double> sorted);

}  // namespace densik::loadtest

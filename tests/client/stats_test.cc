// The load tester's statistics on samples whose answers are known by hand.
#include "stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

namespace densik::loadtest {
namespace {

std::vector<double> OneToN(int n) {
  std::vector<double> v(static_cast<size_t>(n));
  std::iota(v.begin(), v.end(), 1.0);
  return v;
}

TEST(Percentile, NearestRankOnOneToHundred) {
  const std::vector<double> v = OneToN(100);
  EXPECT_EQ(Percentile(v, 0), 1);
  EXPECT_EQ(Percentile(v, 1), 1);
  EXPECT_EQ(Percentile(v, 50), 50);
  EXPECT_EQ(Percentile(v, 90), 90);
  EXPECT_EQ(Percentile(v, 99), 99);
  EXPECT_EQ(Percentile(v, 99.9), 100);
  EXPECT_EQ(Percentile(v, 100), 100);
}

TEST(Percentile, NearestRankOnOneToThousand) {
  const std::vector<double> v = OneToN(1000);
  EXPECT_EQ(Percentile(v, 50), 500);
  EXPECT_EQ(Percentile(v, 99), 990);
  EXPECT_EQ(Percentile(v, 99.9), 999);
}

TEST(Percentile, SmallSamples) {
  EXPECT_EQ(Percentile(std::vector<double>{}, 50), 0);
  EXPECT_EQ(Percentile(std::vector<double>{7}, 50), 7);
  EXPECT_EQ(Percentile(std::vector<double>{7}, 99.9), 7);
  // Nearest rank of the 50th percentile of 4 samples is the 2nd; of 5 samples the 3rd.
  EXPECT_EQ(Percentile(std::vector<double>{1, 2, 3, 4}, 50), 2);
  EXPECT_EQ(Percentile(std::vector<double>{1, 2, 3, 4, 5}, 50), 3);
  EXPECT_EQ(Percentile(std::vector<double>{1, 2, 3, 4, 5}, 90), 5);
}

TEST(Summarize, KnownSample) {
  std::vector<double> v = {10, 20, 30, 40, 1000};
  const LatencySummary s = Summarize(v);
  EXPECT_EQ(s.count, 5u);
  EXPECT_EQ(s.min, 10);
  EXPECT_EQ(s.max, 1000);
  EXPECT_DOUBLE_EQ(s.mean, 220);
  EXPECT_EQ(s.p50, 30);
  EXPECT_EQ(s.p90, 1000);
  EXPECT_EQ(s.p99, 1000);
}

TEST(Summarize, Empty) {
  const LatencySummary s = Summarize(std::vector<double>{});
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.p50, 0);
}

TEST(Histogram, EqualWidthBinsCountEverySample) {
  const std::vector<double> v = OneToN(100);  // 1..100
  const std::vector<HistogramBin> h = Histogram(v, 10);
  ASSERT_EQ(h.size(), 10u);
  EXPECT_DOUBLE_EQ(h.front().lower, 1);
  EXPECT_DOUBLE_EQ(h.back().upper, 100);
  size_t total = 0;
  for (const HistogramBin& b : h) {
    EXPECT_NEAR(b.upper - b.lower, 9.9, 1e-9);
    total += b.count;
  }
  EXPECT_EQ(total, 100u);
  // Width 9.9: [1, 10.9) holds 1..10, [10.9, 20.8) holds 11..20, the last bin [90.1, 100]
  // holds 91..100.
  EXPECT_EQ(h[0].count, 10u);
  EXPECT_EQ(h[1].count, 10u);
  EXPECT_DOUBLE_EQ(h.back().lower, 90.1);
  EXPECT_EQ(h.back().count, 10u);
}

TEST(Histogram, MaximumFallsInLastBin) {
  const std::vector<HistogramBin> h = Histogram(std::vector<double>{0, 0, 0, 10}, 2);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].count, 3u);
  EXPECT_EQ(h[1].count, 1u);
}

TEST(Histogram, DegenerateSamples) {
  EXPECT_TRUE(Histogram(std::vector<double>{}, 10).empty());
  const std::vector<HistogramBin> h = Histogram(std::vector<double>{5, 5, 5}, 10);
  ASSERT_EQ(h.size(), 1u);
  EXPECT_EQ(h[0].count, 3u);
}

// The percentile curve runs from the minimum at 0 % to the maximum at 1 - 1/n, twenty points a
// decade of 1/(1-p), each the nearest-rank percentile of the samples.
TEST(PercentileCurve, LogSpacedNearestRankPointsToTheMaximum) {
  std::vector<double> v;
  for (int k = 1; k <= 1000; ++k) v.push_back(k);
  const std::vector<PercentileValue> curve = PercentileCurve(v);
  ASSERT_EQ(curve.size(), 61u);  // decades 0..3, twenty points each, and 1 - 1/1000 itself
  EXPECT_EQ(curve.front().percentile, 0.0);
  EXPECT_EQ(curve.front().value, 1.0);
  EXPECT_NEAR(curve[20].percentile, 90.0, 1e-9);
  EXPECT_EQ(curve[20].value, Percentile(v, 90.0));
  EXPECT_NEAR(curve[40].percentile, 99.0, 1e-9);
  EXPECT_EQ(curve[40].value, Percentile(v, 99.0));
  EXPECT_NEAR(curve.back().percentile, 99.9, 1e-9);
  EXPECT_EQ(curve.back().value, 1000.0);
  for (size_t k = 1; k < curve.size(); ++k) {
    EXPECT_GT(curve[k].percentile, curve[k - 1].percentile);
    EXPECT_GE(curve[k].value, curve[k - 1].value);
  }
  EXPECT_TRUE(PercentileCurve(std::vector<double>{}).empty());
}

}  // namespace
}  // namespace densik::loadtest

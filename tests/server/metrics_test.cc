// The metrics exposition of densik-server on prometheus-cpp: every family's name, help and type,
// the labels of the service's counters, a histogram's cumulative buckets, and the gauges that a
// collection refreshes from the server's state.
#include <gtest/gtest.h>
#include <prometheus/counter.h>
#include <prometheus/gauge.h>

#include <atomic>
#include <chrono>
#include <string>

#include "../common/metrics_text.h"
#include "metrics.h"
#include "server.h"
#include "service.h"

namespace densik::test {
namespace {

using densik::testing::MetricValue;

bool Has(const std::string& text, const std::string& line) {
  return text.find(line) != std::string::npos;
}

TEST(MetricsExpositionTest, ServerDeclaresEveryFamilyWithItsHelpAndType) {
  server::ServerConfig config;
  config.metrics_listen.clear();
  // Not started: every family with a child from construction is there. A family whose children
  // come later (requests by code, densities by manipulator) appears with its first child.
  server::Server s(config);
  const std::string text = s.MetricsExposition();
  const struct {
    const char* name;
    const char* type;
    const char* help;
  } kFamilies[] = {
      {"densik_request_duration_seconds", "histogram",
       "Server-side latency from request arrival to response (SolveStream: per message)"},
      {"densik_solves_total", "counter", "Solves by outcome"},
      {"densik_build_info", "gauge", "densik, gRPC and protobuf versions (value 1)"},
      {"densik_serving", "gauge", "1 once the densities are resident"},
      {"densik_maps_cached", "gauge", "Obstacle maps held"},
      {"densik_map_cache_bytes", "gauge", "Bytes held by obstacle maps and their fields"},
      {"densik_map_cache_capacity_bytes", "gauge", "Bound of the map cache"},
      {"densik_map_cache_evictions_total", "counter", "Maps evicted from the map cache"},
      {"densik_inflight_calls", "gauge", "Calls in progress (a stream counts once)"},
      {"densik_streams_open", "gauge", "SolveStream calls open"},
  };
  for (const auto& f : kFamilies) {
    EXPECT_TRUE(Has(text, std::string("# HELP ") + f.name + " " + f.help + "\n")) << f.name;
    EXPECT_TRUE(Has(text, std::string("# TYPE ") + f.name + " " + f.type + "\n")) << f.name;
  }
  for (const char* outcome : {"converged", "not_converged", "collision", "unreachable"}) {
    EXPECT_TRUE(Has(text, std::string("densik_solves_total{outcome=\"") + outcome + "\"} 0\n"))
        << outcome << "\n"
        << text;
  }
  EXPECT_TRUE(Has(text, "densik_serving 0\n")) << text;  // no densities yet
  EXPECT_FALSE(Has(text, "densik_density_bytes")) << text;
  EXPECT_EQ(MetricValue(text, "densik_map_cache_capacity_bytes"),
            static_cast<double>(config.map_cache_bytes));
  EXPECT_EQ(MetricValue(text, "densik_build_info", {"version=\"" DENSIK_VERSION "\""}), 1.0);
}

TEST(MetricsExpositionTest, RequestsCountByMethodAndCodeLabels) {
  prometheus::Registry registry;
  server::ServiceMetrics metrics(registry);
  const auto now = std::chrono::steady_clock::now();
  metrics.Record(server::ServiceMetrics::kPing, grpc::Status::OK, now, "ipv4:127.0.0.1:1");
  metrics.Record(server::ServiceMetrics::kSolve,
                 grpc::Status(grpc::StatusCode::NOT_FOUND, "no such map"), now, "ipv4:127.0.0.1:1");
  const std::string text = server::TextExposition(registry);
  EXPECT_TRUE(Has(text,
                  "# HELP densik_requests_total Requests by method and status code (SolveStream: "
                  "messages)\n# TYPE densik_requests_total counter\n"))
      << text;
  EXPECT_TRUE(Has(text, "densik_requests_total{code=\"OK\",method=\"Ping\"} 1\n")) << text;
  EXPECT_TRUE(Has(text, "densik_requests_total{code=\"NOT_FOUND\",method=\"Solve\"} 1\n")) << text;
  EXPECT_FALSE(Has(text, "code=\"OK\",method=\"Solve\"")) << text;  // children on first use
}

TEST(MetricsExpositionTest, LatencyHistogramHasCumulativeBucketsOfEveryMethod) {
  prometheus::Registry registry;
  server::ServiceMetrics metrics(registry);
  // A call that started 20 ms ago lands above the 10 ms bound and at or below 25 ms.
  const auto start = std::chrono::steady_clock::now() - std::chrono::milliseconds(20);
  metrics.Record(server::ServiceMetrics::kSolve, grpc::Status::OK, start, "ipv4:127.0.0.1:1");
  const std::string text = server::TextExposition(registry);
  const auto bucket = [&](const std::string& method, const std::string& le) {
    return MetricValue(text, "densik_request_duration_seconds_bucket",
                       {"method=\"" + method + "\"", "le=\"" + le + "\""});
  };
  const prometheus::Histogram::BucketBoundaries bounds = server::DefaultLatencyBuckets();
  ASSERT_EQ(bounds.size(), 19u);
  EXPECT_EQ(bounds.front(), 5e-6);
  EXPECT_EQ(bounds.back(), 10.0);
  EXPECT_EQ(bucket("Solve", "0.01"), 0.0) << text;
  EXPECT_EQ(bucket("Solve", "0.025"), 1.0) << text;
  EXPECT_EQ(bucket("Solve", "10"), 1.0) << text;
  EXPECT_EQ(bucket("Solve", "+Inf"), 1.0) << text;
  EXPECT_EQ(MetricValue(text, "densik_request_duration_seconds_count", {"method=\"Solve\""}), 1.0);
  EXPECT_GE(MetricValue(text, "densik_request_duration_seconds_sum", {"method=\"Solve\""}), 0.02);
  // Every method has its histogram from the start, all 19 bounds and +Inf.
  for (const char* method : {"Solve", "SolveBatch", "SolveStream", "PutObstacleMap",
                             "GetManipulator", "ListManipulators", "Ping"}) {
    EXPECT_TRUE(Has(text, std::string("densik_request_duration_seconds_bucket{method=\"") + method +
                              "\",le=\"5e-06\"}"))
        << method << "\n"
        << text;
    EXPECT_TRUE(
        Has(text, std::string("densik_request_duration_seconds_count{method=\"") + method + "\"}"))
        << method;
  }
}

TEST(MetricsExpositionTest, RefreshesRunBeforeEveryCollection) {
  server::RefreshedRegistry metrics;
  prometheus::Gauge& gauge = prometheus::BuildGauge()
                                 .Name("test_mirror")
                                 .Help("mirrors a value")
                                 .Register(metrics.registry())
                                 .Add({});
  std::atomic<int> source{3};
  metrics.AddRefresh([&] { gauge.Set(source.load()); });
  EXPECT_EQ(MetricValue(server::TextExposition(metrics), "test_mirror"), 3.0);
  source = 7;
  EXPECT_EQ(MetricValue(server::TextExposition(metrics), "test_mirror"), 7.0);
}

}  // namespace
}  // namespace densik::test

// The server's metrics on prometheus-cpp: the collectable the endpoint and
// Server::MetricsExposition read (a registry plus the refreshes of the gauges that mirror other
// state), the latency buckets, and the address rule of --metrics.
#pragma once

#include <prometheus/collectable.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace densik::server {

/// Latency buckets in seconds, 5 us to 10 s: solves take microseconds, batches up to seconds.
prometheus::Histogram::BucketBoundaries DefaultLatencyBuckets();

/// A registry whose collection first runs the refreshes added to it, e.g. to set gauges that
/// mirror other state (the map cache, open streams) at scrape time rather than on every change.
class RefreshedRegistry final : public prometheus::Collectable {
 public:
  RefreshedRegistry() : registry_(std::make_shared<prometheus::Registry>()) {}

  prometheus::Registry& registry() { return *registry_; }
  /// Runs before every collection, one collection at a time.
  void AddRefresh(std::function<void()> refresh);
  std::vector<prometheus::MetricFamily> Collect() const override;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  mutable std::mutex mutex_;
  std::vector<std::function<void()>> refreshes_;
};

/// The Prometheus text exposition (version 0.0.4) of everything `metrics` collects.
std::string TextExposition(const prometheus::Collectable& metrics);

/// The address the metrics endpoint binds for a --metrics value: a bare port, ":PORT" or
/// "localhost:PORT" give "127.0.0.1:PORT" (loopback only); "A.B.C.D:PORT" and "[V6]:PORT" are
/// kept, so that listening on every interface takes an explicit "0.0.0.0:PORT" or "[::]:PORT".
/// @throws std::invalid_argument on anything else (host names, lists, civetweb's suffixes).
std::string MetricsListenAddress(const std::string& listen);

}  // namespace densik::server

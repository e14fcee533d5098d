// A small Prometheus metrics registry (counters, gauges, histograms with labels) and its text
// exposition over HTTP. prometheus-cpp is not packaged in Debian 12; this covers what the
// server exports and serves it with civetweb, the HTTP library prometheus-cpp itself uses.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

struct mg_context;
struct mg_connection;

namespace densik::server {

/// A monotonically increasing count. Thread-safe, lock-free.
class Counter {
 public:
  void Increment(uint64_t by = 1) { value_.fetch_add(by, std::memory_order_relaxed); }
  uint64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<uint64_t> value_{0};
};

/// A value that goes up and down. Thread-safe, lock-free.
class Gauge {
 public:
  void Set(double value) { value_.store(value, std::memory_order_relaxed); }
  double value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<double> value_{0.0};
};

/// Counts of observations in cumulative buckets (Prometheus histogram). Thread-safe, lock-free.
class Histogram {
 public:
  /// @param upper_bounds ascending bucket bounds; +Inf is implicit.
  explicit Histogram(std::vector<double> upper_bounds);
  void Observe(double value);

  const std::vector<double>& upper_bounds() const { return upper_bounds_; }
  /// Non-cumulative count of bucket k (k == upper_bounds().size(): above the last bound).
  uint64_t bucket_count(size_t k) const { return counts_[k].load(std::memory_order_relaxed); }
  uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  double sum() const { return sum_.load(std::memory_order_relaxed); }

 private:
  std::vector<double> upper_bounds_;
  std::unique_ptr<std::atomic<uint64_t>[]> counts_;
  std::atomic<uint64_t> count_{0};
  std::atomic<double> sum_{0.0};
};

/// Label values, in the order of the family's label names.
using LabelValues = std::vector<std::string>;

/// A named metric with one child per combination of label values. Children have stable
/// addresses: look one up once and keep the reference.
template <typename Metric>
class Family {
 public:
  Family(std::string name, std::string help, std::vector<std::string> label_names,
         std::function<std::unique_ptr<Metric>()> make)
      : name_(std::move(name)),
        help_(std::move(help)),
        label_names_(std::move(label_names)),
        make_(std::move(make)) {}

  /// The child for these label values, created on first use.
  /// @throws std::invalid_argument when the number of values differs from the label names.
  Metric& With(const LabelValues& values);

  const std::string& name() const { return name_; }
  const std::string& help() const { return help_; }
  const std::vector<std::string>& label_names() const { return label_names_; }
  /// Calls `visit(labels, metric)` for every child, in label order.
  void ForEach(const std::function<void(const LabelValues&, const Metric&)>& visit) const;

 private:
  std::string name_;
  std::string help_;
  std::vector<std::string> label_names_;
  std::function<std::unique_ptr<Metric>()> make_;
  mutable std::mutex mutex_;
  std::map<LabelValues, std::unique_ptr<Metric>> children_;
};

/// Latency buckets in seconds, 5 us to 10 s: solves take microseconds, batches up to seconds.
std::vector<double> DefaultLatencyBuckets();

/// The registry: families by name, exposed in the Prometheus text format (version 0.0.4).
class MetricsRegistry {
 public:
  Family<Counter>& AddCounter(const std::string& name, const std::string& help,
                              std::vector<std::string> label_names = {});
  Family<Gauge>& AddGauge(const std::string& name, const std::string& help,
                          std::vector<std::string> label_names = {});
  Family<Histogram>& AddHistogram(const std::string& name, const std::string& help,
                                  std::vector<std::string> label_names,
                                  std::vector<double> upper_bounds);
  /// Runs before every exposition, e.g. to refresh gauges that mirror other state.
  void AddCollector(std::function<void()> collect);

  /// The text exposition of every family.
  std::string Expose() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<Family<Counter>>> counters_;
  std::vector<std::unique_ptr<Family<Gauge>>> gauges_;
  std::vector<std::unique_ptr<Family<Histogram>>> histograms_;
  std::vector<std::function<void()>> collectors_;
};

/// Serves GET /metrics from a registry over HTTP (civetweb, two threads).
/// The address the metrics endpoint binds for a --metrics value: a bare port, ":PORT" or
/// "localhost:PORT" give "127.0.0.1:PORT" (loopback only); "A.B.C.D:PORT" and "[V6]:PORT" are
/// kept, so that listening on every interface takes an explicit "0.0.0.0:PORT" or "[::]:PORT".
/// @throws std::invalid_argument on anything else (host names, lists, civetweb's suffixes).
std::string MetricsListenAddress(const std::string& listen);

class MetricsHttpServer {
 public:
  /// @param listen "HOST:PORT" (port 0 picks a free one); IPv6 hosts in brackets.
  /// @throws std::runtime_error when the address cannot be bound.
  MetricsHttpServer(const MetricsRegistry& registry, const std::string& listen);
  ~MetricsHttpServer();
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  /// The bound port.
  int port() const { return port_; }

 private:
  static int Handle(mg_connection* connection, void* self);

  const MetricsRegistry& registry_;
  mg_context* context_ = nullptr;
  int port_ = 0;
};

}  // namespace densik::server

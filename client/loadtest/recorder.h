// What a phase measured, and the recorder that collects it from any thread.
#pragma once

#include <grpcpp/support/status.h>

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "densik/client.h"
#include "path_tally.h"
#include "stats.h"

namespace densik::loadtest {

// What the calls of a phase did to recover (densik::CallRecovery summed): a recovered call
// that ends OK counts as OK.
struct Recoveries {
  int64_t calls = 0;        // calls that needed any recovery
  int64_t map_uploads = 0;  // PutObstacleMap after MAP_NOT_FOUND
  int64_t map_inline = 0;   // calls that fell back to the inline grid
  int64_t retries = 0;      // the client's own retries of UNAVAILABLE
};

// Everything a phase measured.
struct PhaseResult {
  std::string method;
  int64_t count = 0;  // completed calls, any status
  int64_t errors = 0;
  std::map<std::string, int64_t> codes;
  double duration_s = 0;
  double rps = 0;
  LatencySummary latency;     // of OK calls, microseconds
  double server_mean_us = 0;  // mean time the server reports per OK call (solver, batch wall)
  std::vector<HistogramBin> histogram;
  std::vector<PercentileValue> curve;  // of the OK calls' latencies
  int64_t targets = 0;                 // solved targets (SolveBatch: count * batch size)
  double targets_per_s = 0;
  Recoveries recoveries;
  std::optional<PathReport> paths;  // --paths: the paths' figures (mismatches count as errors)
};

// Collects latencies and status codes from any thread.
class Recorder {
 public:
  /// @param server_us the time the server reports for the call (solver or batch wall time),
  ///        0 when it reports none.
  void Record(grpc::StatusCode code, double latency_us, double server_us,
              const CallRecovery& recovery = {}) {
    std::lock_guard lock(mutex_);
    ++codes_[code];
    if (recovery.any()) {
      ++recoveries_.calls;
      recoveries_.map_uploads += recovery.map_uploads;
      recoveries_.map_inline += recovery.map_inline ? 1 : 0;
      recoveries_.retries += recovery.retries;
    }
    if (code == grpc::StatusCode::OK) {
      latencies_.push_back(latency_us);
      server_us_ += server_us;
    }
    completed_.fetch_add(1, std::memory_order_relaxed);
    if (code != grpc::StatusCode::OK) errors_.fetch_add(1, std::memory_order_relaxed);
  }
  int64_t completed() const { return completed_.load(std::memory_order_relaxed); }
  int64_t errors() const { return errors_.load(std::memory_order_relaxed); }
  /// What the waypoints of --paths did (used by RunPathStreams only).
  PathTally& paths() { return paths_; }

  PhaseResult Finish(const std::string& method, double duration_s, int bins) {
    std::lock_guard lock(mutex_);
    PhaseResult r;
    r.method = method;
    r.count = completed();
    r.errors = errors();
    for (auto [code, n] : codes_) r.codes[densik::StatusCodeName(code)] = n;
    r.duration_s = duration_s;
    r.rps = duration_s > 0 ? static_cast<double>(r.count) / duration_s : 0;
    std::sort(latencies_.begin(), latencies_.end());
    r.latency = Summarize(latencies_);
    r.server_mean_us = latencies_.empty() ? 0 : server_us_ / static_cast<double>(latencies_.size());
    r.histogram = loadtest::Histogram(latencies_, bins);
    r.curve = PercentileCurve(latencies_);
    r.recoveries = recoveries_;
    if (paths_.used()) {
      r.paths = paths_.Finish();
      r.errors += r.paths->switch_mismatches;
    }
    return r;
  }

 private:
  std::mutex mutex_;
  std::map<grpc::StatusCode, int64_t> codes_;
  std::vector<double> latencies_;
  double server_us_ = 0;
  Recoveries recoveries_;
  PathTally paths_;
  std::atomic<int64_t> completed_{0};
  std::atomic<int64_t> errors_{0};
};

}  // namespace densik::loadtest

// densik-loadtest: measures densik-server like ghz (DESIGN.md sections 8 and 9).
//
// Closed loop: --concurrency N calls in flight, each completion issuing the next. Open loop
// (--rate QPS): calls are due at fixed intervals and each latency runs from the time the call
// was due, not from when it was sent, so that a stalled server cannot hide behind a stalled
// client (coordinated omission); --concurrency then caps the calls in flight. Warm-up calls
// are made first and not counted. Every run is bounded in count and in time.
#include <absl/synchronization/mutex.h>
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "densik/client.h"
#include "densik/map_io.h"
#include "densik/wire/option_names.h"
#include "grid_source.h"
#include "stats.h"
#include "tls_flags.h"

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
using densik::loadtest::HistogramBin;
using densik::loadtest::LatencySummary;

struct Config {
  std::string server = "127.0.0.1:50051";
  std::string method = "solve";
  int concurrency = 1;
  int connections = 1;
  int64_t requests = 0;
  double duration_s = 0;
  double rate = 0;
  std::string map_file;
  std::string map_inline_file;
  int circles = -1;
  uint64_t seed = 1000;
  std::string targets_file;
  int64_t warmup = 100;
  std::string json_file;
  std::string svg_file;
  bool compare_ping = false;
  int batch_size = 1000;
  std::string avoidance = "ABC";
  std::string preset = "fast";
  double timeout_s = 10;
  double time_limit_s = 600;
  int64_t max_requests = 50'000'000;
  int bins = 20;
  int rounds = 10;
  bool quiet = false;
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
  int64_t targets = 0;  // solved targets (SolveBatch: count * batch size)
  double targets_per_s = 0;
};

// Collects latencies and status codes from any thread.
class Recorder {
 public:
  /// @param server_us the time the server reports for the call (solver or batch wall time),
  ///        0 when it reports none.
  void Record(grpc::StatusCode code, double latency_us, double server_us) {
    std::lock_guard lock(mutex_);
    ++codes_[code];
    if (code == grpc::StatusCode::OK) {
      latencies_.push_back(latency_us);
      server_us_ += server_us;
    }
    completed_.fetch_add(1, std::memory_order_relaxed);
    if (code != grpc::StatusCode::OK) errors_.fetch_add(1, std::memory_order_relaxed);
  }
  int64_t completed() const { return completed_.load(std::memory_order_relaxed); }
  int64_t errors() const { return errors_.load(std::memory_order_relaxed); }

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
    r.latency = densik::loadtest::Summarize(latencies_);
    r.server_mean_us = latencies_.empty() ? 0 : server_us_ / static_cast<double>(latencies_.size());
    r.histogram = densik::loadtest::Histogram(latencies_, bins);
    return r;
  }

 private:
  std::mutex mutex_;
  std::map<grpc::StatusCode, int64_t> codes_;
  std::vector<double> latencies_;
  double server_us_ = 0;
  std::atomic<int64_t> completed_{0};
  std::atomic<int64_t> errors_{0};
};

// Starts call `index`; calls `done` once with its status, from any thread.
using Completion = std::function<void(grpc::StatusCode, double server_us)>;
using Issuer = std::function<void(int64_t index, Completion done)>;

double MicrosSince(Clock::time_point t) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t).count();
}

// Prints a progress line every second once a measurement has run for two seconds.
class Progress {
 public:
  using Counter = std::function<int64_t()>;
  Progress(const std::string& label, Counter completed, Counter errors, bool quiet)
      : label_(label), completed_(std::move(completed)), errors_(std::move(errors)) {
    if (!quiet) thread_ = std::thread([this] { Run(); });
  }
  ~Progress() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (printed_) std::fprintf(stderr, "\n");
  }

 private:
  void Run() {
    const Clock::time_point start = Clock::now();
    const bool tty = isatty(2);
    int64_t last = 0;
    std::unique_lock lock(mutex_);
    for (int second = 1;; ++second) {
      if (cv_.wait_until(lock, start + std::chrono::seconds(second), [this] { return stop_; })) {
        return;
      }
      const int64_t done = completed_();
      if (second >= 2) {
        std::fprintf(stderr, "%s[%s %3d s] %lld calls, %lld/s, %lld errors%s", tty ? "\r" : "",
                     label_.c_str(), second, static_cast<long long>(done),
                     static_cast<long long>(done - last), static_cast<long long>(errors_()),
                     tty ? "" : "\n");
        printed_ = tty;
      }
      last = done;
    }
  }

  std::string label_;
  Counter completed_;
  Counter errors_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  bool printed_ = false;
};

// Limits of one phase: at most `count` calls, none started after `end`.
struct Limits {
  int64_t count;
  Clock::time_point end;
};

// Closed loop: `concurrency` chains of calls; a completion starts the chain's next call.
// Completions that run inline (on the issuing thread) are deferred to the loop on that thread
// instead of recursing, so a server failing fast cannot grow the stack.
class ClosedLoop {
 public:
  ClosedLoop(Issuer issue, Limits limits, Recorder& recorder)
      : issue_(std::move(issue)), limits_(limits), recorder_(recorder) {}

  void Run(int concurrency) {
    active_ = concurrency;
    for (int c = 0; c < concurrency; ++c) Step();
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [this] { return active_ == 0; });
  }

 private:
  void Step() {
    thread_local int* deferred = nullptr;
    if (deferred != nullptr) {
      ++*deferred;
      return;
    }
    int steps = 1;
    deferred = &steps;
    while (steps > 0) {
      --steps;
      IssueOne();
    }
    deferred = nullptr;
  }

  void IssueOne() {
    const int64_t index = next_.fetch_add(1);
    if (index >= limits_.count || Clock::now() >= limits_.end) {
      std::lock_guard lock(mutex_);
      if (--active_ == 0) cv_.notify_all();
      return;
    }
    const Clock::time_point start = Clock::now();
    issue_(index, [this, start](grpc::StatusCode code, double server_us) {
      recorder_.Record(code, MicrosSince(start), server_us);
      Step();
    });
  }

  Issuer issue_;
  Limits limits_;
  Recorder& recorder_;
  std::atomic<int64_t> next_{0};
  std::mutex mutex_;
  std::condition_variable cv_;
  int active_ = 0;
};

// Open loop: call i is due at start + i / rate; at most `max_in_flight` calls outstanding (a
// call waiting for a slot keeps its due time, so the wait shows in its latency).
void RunOpenLoop(const Issuer& issue, Limits limits, double rate, int max_in_flight,
                 Recorder& recorder) {
  std::mutex mutex;
  std::condition_variable cv;
  int in_flight = 0;
  const Clock::time_point start = Clock::now();
  const auto period = std::chrono::duration<double>(1.0 / rate);
  for (int64_t i = 0; i < limits.count; ++i) {
    const Clock::time_point due =
        start + std::chrono::duration_cast<Clock::duration>(period * static_cast<double>(i));
    if (due >= limits.end) break;
    std::this_thread::sleep_until(due);
    {
      std::unique_lock lock(mutex);
      cv.wait(lock, [&] { return in_flight < max_in_flight; });
      ++in_flight;
    }
    issue(i, [&, due](grpc::StatusCode code, double server_us) {
      recorder.Record(code, MicrosSince(due), server_us);
      std::lock_guard lock(mutex);
      --in_flight;
      cv.notify_all();
    });
  }
  std::unique_lock lock(mutex);
  cv.wait(lock, [&] { return in_flight == 0; });
}

// The workload shared by every phase.
struct Workload {
  // One client per connection; call i goes over clients[i % size].
  std::vector<std::unique_ptr<densik::Client>> clients;
  densik::Client& ClientOf(int64_t i) const {
    return *clients[static_cast<size_t>(i) % clients.size()];
  }
  densik::ObstacleMap map;
  densik::SolveSettings settings;
  std::vector<densik::Pose2> targets;
  int batch_size = 1000;
  std::chrono::duration<double> timeout{10};

  densik::Deadline Deadline() const {
    return std::chrono::system_clock::now() +
           std::chrono::duration_cast<std::chrono::system_clock::duration>(timeout);
  }
  const densik::Pose2& Target(int64_t i) const {
    return targets[static_cast<size_t>(i) % targets.size()];
  }

  // Requests built once, so that the load generator takes little CPU from a server on the same
  // machine: one Solve per target, and consecutive slices of the targets for SolveBatch.
  std::vector<std::shared_ptr<const densik::v1::SolveRequest>> solve_requests;
  std::vector<std::shared_ptr<const densik::v1::SolveBatchRequest>> batch_requests;

  void BuildRequests(const std::string& method) {
    if (method == "solve") {
      // An inline grid makes every request as large as the map: keep 64 of them, with targets
      // spread over the list.
      const bool inline_grid = !map.free_space() && map.transfer() == densik::MapTransfer::kInline;
      const size_t n = inline_grid ? std::min<size_t>(targets.size(), 64) : targets.size();
      for (size_t k = 0; k < n; ++k) {
        solve_requests.push_back(std::make_shared<const densik::v1::SolveRequest>(
            densik::MakeSolveRequest(targets[k * targets.size() / n], map, settings)));
      }
    }
    if (method == "batch") {
      // Enough distinct batches to cover the targets once (at most 64).
      const size_t n = std::clamp<size_t>(
          (targets.size() + static_cast<size_t>(batch_size) - 1) / static_cast<size_t>(batch_size),
          1, 64);
      for (size_t b = 0; b < n; ++b) {
        std::vector<densik::Pose2> slice;
        for (int k = 0; k < batch_size; ++k) {
          slice.push_back(Target(static_cast<int64_t>(b) * batch_size + k));
        }
        batch_requests.push_back(std::make_shared<const densik::v1::SolveBatchRequest>(
            densik::MakeSolveBatchRequest(slice, map, settings)));
      }
    }
  }
};

Issuer MakeIssuer(const std::string& method, const Workload& w) {
  if (method == "ping") {
    return [&w](int64_t i, Completion done) {
      w.ClientOf(i).PingAsync([done = std::move(done)](grpc::Status s) { done(s.error_code(), 0); },
                              w.Deadline());
    };
  }
  if (method == "solve") {
    return [&w](int64_t i, Completion done) {
      w.ClientOf(i).SolveAsync(
          w.solve_requests[static_cast<size_t>(i) % w.solve_requests.size()],
          [done = std::move(done)](grpc::Status s, const densik::v1::SolveResponse& r) {
            done(s.error_code(), r.solve_time_us());
          },
          w.Deadline());
    };
  }
  return [&w](int64_t i, Completion done) {
    w.ClientOf(i).SolveBatchAsync(
        w.batch_requests[static_cast<size_t>(i) % w.batch_requests.size()],
        [done = std::move(done)](grpc::Status s, const densik::v1::SolveBatchResponse& r) {
          done(s.error_code(), r.wall_time_us());
        },
        w.Deadline());
  };
}

// SolveStream: one session per concurrent caller, each a thread sending a target and waiting
// for its answer. Open loop: caller c sends the calls due at start + (k * N + c) / rate.
void RunStream(const Workload& w, const Config& config, Limits limits, bool open_loop,
               Recorder& recorder) {
  std::atomic<int64_t> next{0};
  const Clock::time_point start = Clock::now();
  std::vector<std::thread> callers;
  for (int c = 0; c < config.concurrency; ++c) {
    callers.emplace_back([&, c] {
      densik::Client& client = w.ClientOf(c);
      auto session = client.OpenSession(w.map, w.settings);
      for (int64_t k = 0;; ++k) {
        int64_t index;
        Clock::time_point due;
        if (open_loop) {
          index = k * config.concurrency + c;
          due = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                            static_cast<double>(index) / config.rate));
          if (index >= limits.count || due >= limits.end) break;
          std::this_thread::sleep_until(due);
        } else {
          index = next.fetch_add(1);
          if (index >= limits.count || Clock::now() >= limits.end) break;
          due = Clock::now();
        }
        const densik::SolveResult r = session->Solve(w.Target(index));
        recorder.Record(r.status.error_code(), MicrosSince(due),
                        std::chrono::duration<double, std::micro>(r.solution.solve_time).count());
        if (!r.ok()) session = client.OpenSession(w.map, w.settings);
      }
      session->Close();
    });
  }
  for (std::thread& t : callers) t.join();
}

// Runs one slice of a phase into `recorder`: at most `count` calls, none started after
// `seconds`. Returns its wall time in seconds.
double RunSlice(const std::string& method, const Workload& w, const Config& config, int64_t count,
                double seconds, Recorder& recorder) {
  const Clock::time_point start = Clock::now();
  const Limits limits{count, start + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(seconds))};
  if (method == "stream") {
    RunStream(w, config, limits, config.rate > 0, recorder);
  } else if (config.rate > 0) {
    RunOpenLoop(MakeIssuer(method, w), limits, config.rate, config.concurrency, recorder);
  } else {
    ClosedLoop(MakeIssuer(method, w), limits, recorder).Run(config.concurrency);
  }
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Measures each method (the load and, with --compare-ping, Ping) after its warm-up. With more
// than one method the measurement alternates between them in --rounds slices, so that both see
// the same background load on a shared machine.
std::vector<PhaseResult> Measure(const std::vector<std::string>& methods, const Workload& w,
                                 const Config& config) {
  for (const std::string& method : methods) {
    if (config.warmup <= 0) continue;
    Config warm = config;
    warm.rate = 0;  // warm up as fast as the server allows
    Recorder discard;
    RunSlice(method, w, warm, config.warmup, config.time_limit_s, discard);
  }
  const int rounds = methods.size() > 1 ? config.rounds : 1;
  const int64_t count = config.requests > 0 ? config.requests : config.max_requests;
  const double seconds = (config.duration_s > 0 ? std::min(config.duration_s, config.time_limit_s)
                                                : config.time_limit_s) /
                         rounds;
  std::vector<Recorder> recorders(methods.size());
  std::vector<double> elapsed(methods.size(), 0.0);
  {
    Progress progress(
        methods.front(),
        [&] {
          int64_t n = 0;
          for (const Recorder& r : recorders) n += r.completed();
          return n;
        },
        [&] {
          int64_t n = 0;
          for (const Recorder& r : recorders) n += r.errors();
          return n;
        },
        config.quiet);
    for (int round = 0; round < rounds; ++round) {
      // Requests split evenly, the remainder to the first rounds.
      const int64_t slice = count / rounds + (round < count % rounds ? 1 : 0);
      for (size_t m = 0; m < methods.size(); ++m) {
        elapsed[m] += RunSlice(methods[m], w, config, slice, seconds, recorders[m]);
      }
    }
  }
  std::vector<PhaseResult> results;
  for (size_t m = 0; m < methods.size(); ++m) {
    PhaseResult r = recorders[m].Finish(methods[m], elapsed[m], config.bins);
    r.targets = methods[m] == "batch"  ? (r.count - r.errors) * w.batch_size
                : methods[m] == "ping" ? 0
                                       : r.count - r.errors;
    r.targets_per_s = elapsed[m] > 0 ? static_cast<double>(r.targets) / elapsed[m] : 0;
    results.push_back(std::move(r));
  }
  return results;
}

json SummaryJson(const LatencySummary& s) {
  return {{"min", s.min}, {"mean", s.mean}, {"p50", s.p50}, {"p90", s.p90},
          {"p99", s.p99}, {"p999", s.p999}, {"max", s.max}};
}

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
  }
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
  }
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

std::string HistogramSvg(const std::vector<const PhaseResult*>& phases) {
  constexpr double kWidth = 720, kPanel = 220, kLeft = 60, kBottom = 40;
  const double height = kPanel * static_cast<double>(phases.size()) + 10;
  std::string svg;
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%%\" "
                "height=\"100%%\" fill=\"white\"/>\n",
                kWidth, height);
  svg += buf;
  const char* colors[] = {"#1f77b4", "#ff7f0e"};
  for (size_t p = 0; p < phases.size(); ++p) {
    const PhaseResult& r = *phases[p];
    const double top = kPanel * static_cast<double>(p) + 10;
    const double plot_h = kPanel - kBottom - 30;
    const double plot_w = kWidth - kLeft - 20;
    size_t peak = 1;
    for (const HistogramBin& b : r.histogram) peak = std::max(peak, b.count);
    std::snprintf(buf, sizeof(buf),
                  "<text x=\"%.0f\" y=\"%.0f\">%s: %lld calls, p50 %.1f us, p99 %.1f us, "
                  "%.0f rps</text>\n",
                  kLeft, top + 14, r.method.c_str(), static_cast<long long>(r.count), r.latency.p50,
                  r.latency.p99, r.rps);
    svg += buf;
    const double base_y = top + 24 + plot_h;
    const size_t n = std::max<size_t>(1, r.histogram.size());
    const double bar_w = plot_w / static_cast<double>(n);
    for (size_t k = 0; k < r.histogram.size(); ++k) {
      const HistogramBin& b = r.histogram[k];
      const double h = plot_h * static_cast<double>(b.count) / static_cast<double>(peak);
      std::snprintf(buf, sizeof(buf),
                    "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
                    "fill=\"%s\"><title>%.1f-%.1f us: %zu</title></rect>\n",
                    kLeft + bar_w * static_cast<double>(k) + 1, base_y - h, bar_w - 2, h,
                    colors[p % 2], b.lower, b.upper, b.count);
      svg += buf;
      if (k % 4 == 0 || k + 1 == r.histogram.size()) {
        std::snprintf(buf, sizeof(buf), "<text x=\"%.1f\" y=\"%.1f\">%.0f</text>\n",
                      kLeft + bar_w * static_cast<double>(k), base_y + 14, b.lower);
        svg += buf;
      }
    }
    std::snprintf(buf, sizeof(buf),
                  "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"black\"/>\n"
                  "<text x=\"%.0f\" y=\"%.1f\">latency (us)</text>\n"
                  "<text x=\"4\" y=\"%.1f\">%zu</text>\n",
                  kLeft, base_y, kLeft + plot_w, base_y, kLeft + plot_w / 2 - 30, base_y + 30,
                  base_y - plot_h + 4, peak);
    svg += buf;
  }
  return svg + "</svg>\n";
}

}  // namespace

int main(int argc, char** argv) {
  // As in densik-server: Debian's Abseil keeps absl::Mutex's deadlock detector on, a cost on
  // every lock gRPC takes that would load this machine's cores beside the server under test.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  Config config;
  CLI::App app{"densik-loadtest: latency and throughput of densik-server"};
  app.add_option("--server", config.server, "gRPC target")->capture_default_str();
  app.add_option("--method", config.method, "the call to load")
      ->capture_default_str()
      ->check(CLI::IsMember({"solve", "ping", "batch", "stream"}));
  app.add_option("--connections", config.connections,
                 "connections the calls are spread over, one client each (as from that many "
                 "controllers)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--concurrency", config.concurrency,
                 "calls in flight (closed loop) or at most in flight (open loop)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  auto* requests =
      app.add_option("--requests", config.requests, "measured calls")->check(CLI::PositiveNumber);
  auto* duration = app.add_option("--duration", config.duration_s, "measured seconds")
                       ->check(CLI::PositiveNumber);
  requests->excludes(duration);
  app.add_option("--rate", config.rate, "open loop: calls per second (0: closed loop)")
      ->check(CLI::NonNegativeNumber);
  auto* map = app.add_option("--map", config.map_file, "obstacles by map_id (map_server YAML)")
                  ->check(CLI::ExistingFile);
  auto* map_inline =
      app.add_option("--map-inline", config.map_inline_file, "obstacles sent inline (YAML)")
          ->check(CLI::ExistingFile);
  auto* circles = app.add_option("--circles", config.circles,
                                 "obstacles by map_id: a random field of N circles")
                      ->check(CLI::NonNegativeNumber);
  map->excludes(map_inline)->excludes(circles);
  map_inline->excludes(circles);
  app.add_option("--seed", config.seed, "seed of the circle field")->capture_default_str();
  app.add_option("--targets", config.targets_file,
                 "targets CSV x,y,theta (default: the paper's 20 x 14 x 30 grid)")
      ->check(CLI::ExistingFile);
  app.add_option("--warmup", config.warmup, "unmeasured calls before each phase")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--batch-size", config.batch_size, "targets per SolveBatch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--preset", config.preset,
                 "search preset of every solve: fast (the paper's greedy pass), balanced, exact "
                 "or server (the server's default)")
      ->capture_default_str()
      ->check(CLI::IsMember([] {
        std::vector<std::string> names = densik::wire::SearchPresetNames();
        names.push_back("server");
        return names;
      }()));
  app.add_option("--avoidance", config.avoidance, "NONE, A, AB or ABC")
      ->capture_default_str()
      ->check(CLI::IsMember(densik::wire::AvoidanceNames()));
  app.add_option("--timeout", config.timeout_s, "deadline of each call, seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--time-limit", config.time_limit_s, "hard bound on each phase, seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-requests", config.max_requests, "hard bound on calls with --duration")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--bins", config.bins, "histogram bars")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--json", config.json_file, "write every figure as JSON");
  app.add_option("--svg", config.svg_file, "write the latency histogram(s) as SVG");
  app.add_flag("--compare-ping", config.compare_ping,
               "measure Ping the same way in the same run and report the ratios");
  app.add_option("--rounds", config.rounds,
                 "with --compare-ping: alternate between the method and Ping in this many slices")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_flag("--quiet", config.quiet, "no progress line");
  densik::tools::TlsFlags tls;
  densik::tools::AddTlsFlags(app, tls);
  try {
    app.parse(argc, argv);
    if (config.requests == 0 && config.duration_s == 0) {
      throw CLI::ValidationError("--requests or --duration", "one of them is required");
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  Workload w;
  densik::ClientOptions client_options;
  client_options.timeout = std::chrono::milliseconds(static_cast<int64_t>(config.timeout_s * 1e3));
  try {
    client_options.tls = tls.Load();
  } catch (const std::exception& e) {
    std::cerr << "densik-loadtest: " << e.what() << "\n";
    return 1;
  }
  // Clients of one target share a connection unless each keeps its own.
  client_options.own_connections = config.connections > 1;
  for (int k = 0; k < config.connections; ++k) {
    w.clients.push_back(std::make_unique<densik::Client>(config.server, client_options));
  }
  densik::Client& client = *w.clients.front();
  w.batch_size = config.batch_size;
  w.timeout = std::chrono::duration<double>(config.timeout_s);
  w.settings.avoidance = densik::wire::AvoidanceFromName(config.avoidance);
  w.settings.preset = densik::wire::SearchPresetFromName(config.preset);
  std::optional<densik::OccupancyGrid> grid;
  try {
    if (!config.map_file.empty()) grid = densik::LoadMapServerMap(config.map_file);
    if (!config.map_inline_file.empty()) grid = densik::LoadMapServerMap(config.map_inline_file);
    if (config.circles >= 0) grid = densik::tools::CircleFieldGrid(config.circles, config.seed);
    w.targets = config.targets_file.empty() ? densik::tools::PaperTargets()
                                            : densik::LoadTargetsCsv(config.targets_file);
  } catch (const std::exception& e) {
    std::cerr << "densik-loadtest: " << e.what() << "\n";
    return 1;
  }
  if (grid) {
    w.map =
        densik::ObstacleMap(*grid, config.map_inline_file.empty() ? densik::MapTransfer::kById
                                                                  : densik::MapTransfer::kInline);
    w.targets = densik::tools::FreeTargets(w.targets, *grid);
  }
  if (w.targets.empty()) {
    std::cerr << "densik-loadtest: no target (all lie in occupied cells?)\n";
    return 1;
  }

  w.BuildRequests(config.method);

  // Fail early and clearly when there is no server, and register the map so that no measured
  // call pays for the upload.
  const densik::Deadline ready = std::chrono::system_clock::now() +
                                 std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                     std::chrono::duration<double>(config.timeout_s));
  for (const auto& c : w.clients) {
    if (!c->WaitUntilServing(ready)) {
      std::cerr << "densik-loadtest: " << config.server << " is not SERVING\n";
      return 3;
    }
  }
  if (grid && w.map.transfer() == densik::MapTransfer::kById) {
    const densik::PutMapResult put = client.PutObstacleMap(w.map);
    if (!put.ok()) {
      std::cerr << "densik-loadtest: PutObstacleMap failed: " << put.status.error_message() << "\n";
      return 4;
    }
    // Behind round_robin the upload reached one backend only. A few solves through the
    // client's own path (which uploads on NOT_FOUND) stock every backend it cycles through,
    // so that the measured prebuilt requests find the map wherever they land.
    constexpr int kStockingSolves = 32;
    for (int k = 0; k < kStockingSolves; ++k) {
      const densik::SolveResult r = client.Solve(densik::Pose2(1.0, 0.0, 0.0), w.map);
      if (!r.status.ok()) {
        std::cerr << "densik-loadtest: Solve while registering the map failed: "
                  << r.status.error_message() << "\n";
        return 4;
      }
    }
  }

  const std::string loop =
      config.rate > 0 ? "open loop at " + std::to_string(config.rate) + " calls/s, at most " +
                            std::to_string(config.concurrency) + " in flight"
                      : "closed loop, " + std::to_string(config.concurrency) + " in flight";
  const std::string over =
      config.connections > 1 ? ", over " + std::to_string(config.connections) + " connections" : "";
  std::vector<std::string> methods{config.method};
  if (config.compare_ping && config.method != "ping") methods.push_back("ping");
  std::vector<PhaseResult> phases = Measure(methods, w, config);
  const PhaseResult main_phase = phases[0];
  std::optional<PhaseResult> ping;
  if (phases.size() > 1) ping = phases[1];

  PrintPhase(main_phase,
             "Summary: " + config.method + " on " + config.server + " (" + loop + over + ")");
  json out = PhaseJson(main_phase);
  out["server"] = config.server;
  out["concurrency"] = config.concurrency;
  out["connections"] = config.connections;
  out["rate"] = config.rate;
  out["loop"] = config.rate > 0 ? "open" : "closed";
  out["warmup"] = config.warmup;
  if (ping) out["rounds"] = config.rounds;
  if (config.method == "batch") out["batch_size"] = config.batch_size;
  if (grid) {
    out["map_id"] = w.map.id();
    out["map_transfer"] = w.map.transfer() == densik::MapTransfer::kById ? "map_id" : "inline";
  }
  if (ping) {
    PrintPhase(*ping, "Ping, same run, same load (alternating in " + std::to_string(config.rounds) +
                          " rounds)");
    auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
    const json ratios = {{"p50", ratio(main_phase.latency.p50, ping->latency.p50)},
                         {"p90", ratio(main_phase.latency.p90, ping->latency.p90)},
                         {"p99", ratio(main_phase.latency.p99, ping->latency.p99)},
                         {"mean", ratio(main_phase.latency.mean, ping->latency.mean)},
                         {"rps", ratio(main_phase.rps, ping->rps)}};
    std::printf("\n%s/Ping: p50 %.3fx, p90 %.3fx, p99 %.3fx latency; %.3f of Ping's throughput\n",
                config.method.c_str(), ratios["p50"].get<double>(), ratios["p90"].get<double>(),
                ratios["p99"].get<double>(), ratios["rps"].get<double>());
    out["ping"] = PhaseJson(*ping);
    out["ratio"] = ratios;
  }
  std::fflush(stdout);
  if (!config.json_file.empty()) {
    std::ofstream file(config.json_file);
    file << out.dump(2) << "\n";
    if (!file) {
      std::cerr << "densik-loadtest: cannot write " << config.json_file << "\n";
      return 1;
    }
  }
  if (!config.svg_file.empty()) {
    std::vector<const PhaseResult*> phases{&main_phase};
    if (ping) phases.push_back(&*ping);
    std::ofstream file(config.svg_file);
    file << HistogramSvg(phases);
    if (!file) {
      std::cerr << "densik-loadtest: cannot write " << config.svg_file << "\n";
      return 1;
    }
  }
  return main_phase.errors == 0 && (!ping || ping->errors == 0) ? 0 : 4;
}

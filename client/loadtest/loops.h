// The loops that issue a phase's calls: closed (a completion starts the next call) and open
// (calls due at fixed intervals), with their limits and the progress line.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include <grpcpp/support/status.h>

#include "recorder.h"

namespace densik::loadtest {

using Clock = std::chrono::steady_clock;

// Starts call `index`; calls `done` once with its status and what it did to recover, from any
// thread.
using Completion =
    std::function<void(grpc::StatusCode, double server_us, const CallRecovery& recovery)>;
using Issuer = std::function<void(int64_t index, Completion done)>;

inline double MicrosSince(Clock::time_point t) {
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
  void Run();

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
    issue_(index,
           [this, start](grpc::StatusCode code, double server_us, const CallRecovery& recovery) {
             recorder_.Record(code, MicrosSince(start), server_us, recovery);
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
                 Recorder& recorder);

}  // namespace densik::loadtest

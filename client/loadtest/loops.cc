#include "loops.h"

#include <unistd.h>

#include <cstdio>

namespace densik::loadtest {

void Progress::Run() {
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
    issue(i, [&, due](grpc::StatusCode code, double server_us, const CallRecovery& recovery) {
      recorder.Record(code, MicrosSince(due), server_us, recovery);
      std::lock_guard lock(mutex);
      --in_flight;
      cv.notify_all();
    });
  }
  std::unique_lock lock(mutex);
  cv.wait(lock, [&] { return in_flight == 0; });
}

}  // namespace densik::loadtest

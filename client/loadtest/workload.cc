#include "workload.h"

#include <algorithm>
#include <thread>

namespace densik::loadtest {

std::string MethodOf(const std::string& phase) {
  const std::string suffix = kUnrecoveredSuffix;
  return phase.size() > suffix.size() && phase.ends_with(suffix)
             ? phase.substr(0, phase.size() - suffix.size())
             : phase;
}

void Workload::BuildRequests(const std::string& method) {
  shared_map = std::make_shared<const densik::ObstacleMap>(map);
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
        (targets.size() + static_cast<size_t>(batch_size) - 1) / static_cast<size_t>(batch_size), 1,
        64);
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

namespace {

// Today's prebuilt path (no map recovery), for --compare-recovery.
Issuer UnrecoveredIssuer(const std::string& method, const Workload& w) {
  if (method == "solve") {
    return [&w](int64_t i, Completion done) {
      w.ClientOf(i).SolveAsync(
          w.solve_requests[static_cast<size_t>(i) % w.solve_requests.size()],
          [done = std::move(done)](grpc::Status s, const densik::v1::SolveResponse& r) {
            done(s.error_code(), r.solve_time_us(), {});
          },
          w.Deadline());
    };
  }
  return [&w](int64_t i, Completion done) {
    w.ClientOf(i).SolveBatchAsync(
        w.batch_requests[static_cast<size_t>(i) % w.batch_requests.size()],
        [done = std::move(done)](grpc::Status s, const densik::v1::SolveBatchResponse& r) {
          done(s.error_code(), r.wall_time_us(), {});
        },
        w.Deadline());
  };
}

}  // namespace

Issuer MakeIssuer(const std::string& phase, const Workload& w) {
  const std::string method = MethodOf(phase);
  if (method == "ping") {
    return [&w](int64_t i, Completion done) {
      w.ClientOf(i).PingAsync(
          [done = std::move(done)](grpc::Status s) { done(s.error_code(), 0, {}); }, w.Deadline());
    };
  }
  if (method != phase) return UnrecoveredIssuer(method, w);
  // The library's recovering prebuilt path: a MAP_NOT_FOUND uploads the map, UNAVAILABLE is
  // retried within the deadline.
  if (method == "solve") {
    return [&w](int64_t i, Completion done) {
      w.ClientOf(i).SolveAsync(
          w.solve_requests[static_cast<size_t>(i) % w.solve_requests.size()], w.shared_map,
          [done = std::move(done)](grpc::Status s, const densik::v1::SolveResponse& r,
                                   const CallRecovery& recovery) {
            done(s.error_code(), r.solve_time_us(), recovery);
          },
          w.Deadline());
    };
  }
  return [&w](int64_t i, Completion done) {
    w.ClientOf(i).SolveBatchAsync(
        w.batch_requests[static_cast<size_t>(i) % w.batch_requests.size()], w.shared_map,
        [done = std::move(done)](grpc::Status s, const densik::v1::SolveBatchResponse& r,
                                 const CallRecovery& recovery) {
          done(s.error_code(), r.wall_time_us(), recovery);
        },
        w.Deadline());
  };
}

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

}  // namespace densik::loadtest

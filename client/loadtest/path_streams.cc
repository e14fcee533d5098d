#include "path_streams.h"

#include <atomic>
#include <thread>
#include <vector>

#include "path_follower.h"

namespace densik::loadtest {
namespace {

// What the streams share: the waypoint count against the limits.
struct Budget {
  Limits limits;
  std::atomic<int64_t> next{0};
  bool Take() { return next.fetch_add(1) < limits.count && Clock::now() < limits.end; }
};

// Plays one path on a new stream. @return false when the budget ran out.
bool PlayPath(const Workload& w, densik::Client& client, const std::vector<Pose2>& path,
              PathFollower& follower, Budget& budget, Recorder& recorder) {
  auto session = client.OpenSession(w.map, w.settings);
  follower.StartPath();
  bool more = true;
  for (const Pose2& target : path) {
    if (!(more = budget.Take())) break;
    if (&target == &path.front()) recorder.paths().StartPath();
    const Clock::time_point start = Clock::now();
    const densik::SolveResult r = session->Solve(follower.Request(target));
    const double latency_us = MicrosSince(start);
    recorder.Record(r.status.error_code(), latency_us,
                    std::chrono::duration<double, std::micro>(r.solution.solve_time).count());
    follower.Answer(r, latency_us, recorder.paths());
    if (!r.ok()) break;  // the stream has ended
  }
  session->Close();
  return more;
}

}  // namespace

void RunPathStreams(const Workload& w, const Config& config, Limits limits, Recorder& recorder) {
  Budget budget{limits};
  const size_t streams = static_cast<size_t>(config.concurrency);
  std::vector<std::thread> callers;
  for (size_t c = 0; c < streams; ++c) {
    callers.emplace_back([&, c] {
      PathFollower follower(w.settings, config.follow);
      for (size_t p = c; p < w.paths.size(); p += streams) {
        if (!PlayPath(w, w.ClientOf(static_cast<int64_t>(c)), w.paths[p], follower, budget,
                      recorder)) {
          break;
        }
      }
    });
  }
  for (std::thread& t : callers) t.join();
}

}  // namespace densik::loadtest

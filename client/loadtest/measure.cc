#include "measure.h"

#include <algorithm>

#include "path_streams.h"

namespace densik::loadtest {

// Runs one slice of a phase into `recorder`: at most `count` calls, none started after
// `seconds`. Returns its wall time in seconds.
namespace {

double RunSlice(const std::string& method, const Workload& w, const Config& config, int64_t count,
                double seconds, Recorder& recorder) {
  const Clock::time_point start = Clock::now();
  const Limits limits{count, start + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(seconds))};
  if (method == "stream" && !w.paths.empty()) {
    RunPathStreams(w, config, limits, recorder);
  } else if (method == "stream") {
    RunStream(w, config, limits, config.rate > 0, recorder);
  } else if (config.rate > 0) {
    RunOpenLoop(MakeIssuer(method, w), limits, config.rate, config.concurrency, recorder);
  } else {
    ClosedLoop(MakeIssuer(method, w), limits, recorder).Run(config.concurrency);
  }
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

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
    const std::string method = MethodOf(methods[m]);
    r.targets = method == "batch"  ? (r.count - r.errors) * w.batch_size
                : method == "ping" ? 0
                                   : r.count - r.errors;
    r.targets_per_s = elapsed[m] > 0 ? static_cast<double>(r.targets) / elapsed[m] : 0;
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace densik::loadtest

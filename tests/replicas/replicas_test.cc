// Horizontal scale: three densik-server processes on local ports behind one densik::Client with
// round_robin over all three (issue 5).
//
//   - every replica serves a share of the calls (each server's densik_requests_total on its
//     /metrics endpoint), and the answers equal those of one server alone;
//   - SIGKILL of one replica in the middle of a load run fails no call (gRPC's retries on
//     UNAVAILABLE and the other replicas absorb it), then SIGTERM of another drains it (exit 0)
//     and fails no call either;
//   - rolling restarts (issue 24): each replica replaced in turn (SIGTERM drain, or SIGKILL;
//     then a start on the same port with the same --cache-dir, until SERVING) while prebuilt
//     requests run through the client library's recovering path: zero failed calls, and the
//     recoveries (map uploads, retries) reported.
//
// The servers are real processes (the binary the image ships), sharing one density cache so
// that only the first one builds the densities. Every load loop is bounded in calls and time.
#include <signal.h>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "../common/sanitizers.h"
#include "../common/server_process.h"
#include "densik/client.h"
#include "densik/io/map_file.h"
#include "densik/map_io.h"

// How long a SIGTERM may take beyond --drain-seconds 5: gRPC's shutdown and the process's
// exit, several times slower under sanitizers, TSan the most. (A reachability-table build
// still running is cancelled, not waited for.)
constexpr double kExitAllowanceS =
    densik::sanitizer::kThread ? 15.0 : (densik::sanitizer::kActive ? 5.0 : 1.0);

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr int kReplicas = 3;

// The densik-server to run: DENSIK_REPLICA_SERVER from the environment (another build of it),
// else the one built with this test.
std::string ServerBinary() {
  const char* other = std::getenv("DENSIK_REPLICA_SERVER");
  return other != nullptr && *other != '\0' ? other : DENSIK_SERVER_BINARY;
}

// One replica: a densik-server process sharing the replicas' density cache.
class Replica {
 public:
  Replica(int index, const std::filesystem::path& log_dir)
      : process_(ServerBinary(), log_dir / ("replica-" + std::to_string(index) + ".log")) {}

  // Starts the server on fresh free ports (or on `port`, where it ran before) and waits until
  // it is SERVING (bounded).
  void Start(int port = 0) {
    process_.Start(
        // The paper's pass: replicas must answer alike from their first call on, and a
        // search preset's answers differ while a replica's reachability table is not yet
        // attached (docs/API.md, Start-up).
        {"--cache-dir", DENSIK_REPLICA_CACHE_DIR, "--threads", "1", "--drain-seconds", "5",
         "--default-preset", "fast"},
        port);
  }
  // A replacement: the same port and --cache-dir, until SERVING.
  void Restart() { Start(process_.port()); }
  // Sends `signal` and reaps the process (bounded). @return its wait status.
  int Stop(int signal) { return process_.Stop(signal); }
  std::string address() const { return process_.address(); }
  uint64_t Solves() const { return densik::testing::RequestCount(process_.Metrics(), "Solve"); }
  std::string Log() const { return process_.Log(); }

 private:
  densik::testing::ServerProcess process_;
};

class ReplicaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::create_directories(DENSIK_REPLICA_LOG_DIR);
    std::filesystem::create_directories(DENSIK_REPLICA_CACHE_DIR);
    // The first replica fills the cache when it is empty (it writes the file just after turning
    // SERVING); the others then load it.
    for (int i = 0; i < kReplicas; ++i) {
      replicas_.push_back(std::make_unique<Replica>(i, DENSIK_REPLICA_LOG_DIR));
      replicas_.back()->Start();
      if (i == 0) WaitForCacheFile(30s);
    }
    map_ = densik::ObstacleMap(
        densik::io::LoadMapServerMap(std::string(DENSIK_TEST_DATA_DIR) + "/bench/map_1000.yaml"));
    const std::vector<densik::Pose2> all =
        densik::LoadTargetsCsv(std::string(DENSIK_TEST_DATA_DIR) + "/bench/targets.csv");
    for (size_t i = 0; i < all.size(); i += 97) targets_.push_back(all[i]);
  }

  void KillMidLoad(bool then_sigterm);
  void RollingRestart(int signal);

  static void WaitForCacheFile(std::chrono::seconds bound) {
    const auto give_up = Clock::now() + bound;
    while (Clock::now() < give_up) {
      for (const auto& entry : std::filesystem::directory_iterator(DENSIK_REPLICA_CACHE_DIR)) {
        if (entry.path().extension() == ".densities") return;
      }
      std::this_thread::sleep_for(20ms);
    }
  }

  std::string RoundRobinTarget() const {
    std::string target = "ipv4:";
    for (size_t i = 0; i < replicas_.size(); ++i) {
      if (i > 0) target += ",";
      target += replicas_[i]->address();
    }
    return target;
  }

  std::vector<std::unique_ptr<Replica>> replicas_;
  densik::ObstacleMap map_;
  std::vector<densik::Pose2> targets_;
};

void ExpectSameSolution(const densik::Solution& a, const densik::Solution& b, size_t i) {
  EXPECT_EQ(a.states, b.states) << "target " << i;
  EXPECT_EQ(a.error, b.error) << "target " << i;
  EXPECT_EQ(a.converged, b.converged) << "target " << i;
  EXPECT_EQ(a.collision_free, b.collision_free) << "target " << i;
  EXPECT_EQ(a.end_effector.x(), b.end_effector.x()) << "target " << i;
  EXPECT_EQ(a.end_effector.y(), b.end_effector.y()) << "target " << i;
  EXPECT_EQ(a.end_effector.theta(), b.end_effector.theta()) << "target " << i;
}

TEST_F(ReplicaTest, EveryReplicaServesAndAnswersEqualOneServers) {
  ASSERT_GE(targets_.size(), 50u);
  std::vector<uint64_t> before;
  for (const auto& r : replicas_) before.push_back(r->Solves());

  densik::Client spread(RoundRobinTarget());
  densik::ClientOptions single_options;
  single_options.load_balancing = "pick_first";
  densik::Client single(replicas_[0]->address(), single_options);

  // Three passes over the targets, with obstacles (by map_id: each replica gets the map on its
  // first NOT_FOUND) and without.
  size_t calls = 0;
  for (int pass = 0; pass < 3; ++pass) {
    for (size_t i = 0; i < targets_.size(); ++i) {
      const densik::ObstacleMap map = pass == 1 ? densik::ObstacleMap() : map_;
      const densik::SolveResult mine = spread.Solve(targets_[i], map);
      const densik::SolveResult reference = single.Solve(targets_[i], map);
      ASSERT_TRUE(mine.ok()) << mine.status.error_message();
      ASSERT_TRUE(reference.ok()) << reference.status.error_message();
      ExpectSameSolution(mine.solution, reference.solution, i);
      ++calls;
    }
  }

  // Replica 0 also answered every reference call; the round_robin share is what is left.
  uint64_t spread_total = 0;
  std::vector<uint64_t> served;
  for (size_t r = 0; r < replicas_.size(); ++r) {
    served.push_back(replicas_[r]->Solves() - before[r] - (r == 0 ? calls : 0));
    spread_total += served.back();
  }
  // Solves that answered NOT_FOUND for the map are not counted as OK; the retries are.
  EXPECT_EQ(spread_total, calls);
  for (size_t r = 0; r < replicas_.size(); ++r) {
    // round_robin: about a third each; at least a sixth leaves room for start-up ordering.
    EXPECT_GE(served[r], calls / 6)
        << "replica " << r << " served " << served[r] << " of " << calls;
  }
}

// A closed-loop load of Solve from `threads` threads through one Client; bounded by
// `max_calls` and the stop flag (and each call by the client's deadline).
class Load {
 public:
  Load(densik::Client& client, const std::vector<densik::Pose2>& targets,
       const densik::ObstacleMap& map, int threads, int64_t max_calls)
      : max_calls_(max_calls), start_(Clock::now()) {
    for (int t = 0; t < threads; ++t) {
      workers_.emplace_back([this, &client, &targets, &map, t] {
        size_t i = static_cast<size_t>(t);
        while (!stop_.load() && started_.fetch_add(1) < max_calls_) {
          const densik::SolveResult r = client.Solve(targets[i % targets.size()], map);
          i += 7;
          if (r.ok()) {
            ok_.fetch_add(1);
          } else {
            std::lock_guard lock(mutex_);
            const double at = std::chrono::duration<double>(Clock::now() - start_).count();
            ++failures_[densik::StatusCodeName(r.status.error_code()) + std::string(": ") +
                        r.status.error_message() + " (" + std::to_string(at) + " s)"];
          }
        }
      });
    }
  }
  ~Load() { Stop(); }
  void Stop() {
    stop_.store(true);
    for (auto& w : workers_) {
      if (w.joinable()) w.join();
    }
  }
  int64_t ok() const { return ok_.load(); }
  std::map<std::string, int64_t> failures() {
    std::lock_guard lock(mutex_);
    return failures_;
  }
  int64_t failed() {
    int64_t n = 0;
    for (const auto& [what, count] : failures()) n += count;
    return n;
  }

 private:
  int64_t max_calls_;
  Clock::time_point start_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> started_{0};
  std::atomic<int64_t> ok_{0};
  std::mutex mutex_;
  std::map<std::string, int64_t> failures_;
  std::vector<std::thread> workers_;
};

std::string Describe(const std::map<std::string, int64_t>& failures) {
  std::string text;
  for (const auto& [what, count] : failures) text += "\n  " + std::to_string(count) + " x " + what;
  return text;
}

// SIGKILL of replica 0 in the middle of a closed-loop load; then, with `then_sigterm`, SIGTERM
// of replica 1 (drain). Every call must succeed.
void ReplicaTest::KillMidLoad(bool then_sigterm) {
  densik::Client client(RoundRobinTarget());
  // Every replica holds the map before the load, as in steady state (uploads are tested above).
  for (int i = 0; i < 3 * kReplicas; ++i) ASSERT_TRUE(client.Solve(targets_[0], map_).ok());

  const auto load_start = Clock::now();
  const auto since_start = [&] {
    return std::chrono::duration<double>(Clock::now() - load_start).count();
  };
  Load load(client, targets_, map_, /*threads=*/4, /*max_calls=*/2'000'000);
  const auto wait_for_progress = [&](int64_t at_least, std::chrono::milliseconds bound) {
    const auto give_up = Clock::now() + bound;
    while (load.ok() < at_least && Clock::now() < give_up) std::this_thread::sleep_for(5ms);
  };

  std::this_thread::sleep_for(700ms);
  const int64_t before_kill = load.ok();
  ASSERT_GT(before_kill, 0) << "no call succeeded before the kill";
  const double kill_at = since_start();
  const int killed = replicas_[0]->Stop(SIGKILL);
  EXPECT_TRUE(WIFSIGNALED(killed) && WTERMSIG(killed) == SIGKILL);
  std::this_thread::sleep_for(700ms);
  const int64_t after_kill = load.ok();
  EXPECT_GT(after_kill, before_kill) << "the load stalled after the SIGKILL";

  // SIGTERM: health NOT_SERVING, in-flight calls finish, new ones go elsewhere; exit 0.
  const size_t last = then_sigterm ? 2 : 1;
  const uint64_t survivor_before = replicas_[last]->Solves();
  double term_at = -1.0, drain_s = 0.0;
  if (then_sigterm) {
    term_at = since_start();
    const auto term_start = Clock::now();
    const int terminated = replicas_[1]->Stop(SIGTERM);
    drain_s = std::chrono::duration<double>(Clock::now() - term_start).count();
    EXPECT_TRUE(WIFEXITED(terminated) && WEXITSTATUS(terminated) == 0)
        << "SIGTERM: wait status " << terminated << "\n"
        << replicas_[1]->Log();
    EXPECT_NE(replicas_[1]->Log().find("stopped after draining"), std::string::npos);
    // --drain-seconds 5 bounds the drain; a reachability-table build the replica may still be
    // running is cancelled by the SIGTERM.
    EXPECT_LT(drain_s, 5.0 + kExitAllowanceS);
  }

  wait_for_progress(load.ok() + 1000, 5s);
  load.Stop();
  const uint64_t survivor_after = replicas_[last]->Solves();

  std::printf("load: %lld calls OK (%lld before the SIGKILL, %lld 0.7 s after it), %lld failed",
              static_cast<long long>(load.ok()), static_cast<long long>(before_kill),
              static_cast<long long>(after_kill), static_cast<long long>(load.failed()));
  if (then_sigterm) std::printf("; SIGTERM drained in %.3f s", drain_s);
  std::printf("; replica %zu served %llu at the end\n", last,
              static_cast<unsigned long long>(survivor_after - survivor_before));
  EXPECT_EQ(load.failed(), 0) << "SIGKILL at " << kill_at << " s, SIGTERM at " << term_at
                              << " s; failures:" << Describe(load.failures());
  // Of the last 1000 calls, round_robin gave it about half (two replicas left) or all (one).
  EXPECT_GT(survivor_after, survivor_before + (then_sigterm ? 500 : 250))
      << "the surviving replica took over no load";
}

// A closed-loop load of prebuilt Solve requests through the client library's recovering path
// (Client::SolveAsync with the map), `in_flight` calls at a time; bounded by `max_calls` and
// the stop flag (and each call by its deadline). Sums what the calls did to recover.
class RecoveringLoad {
 public:
  RecoveringLoad(densik::Client& client, const std::vector<densik::Pose2>& targets,
                 const densik::ObstacleMap& map, int in_flight, int64_t max_calls)
      : client_(client),
        map_(std::make_shared<const densik::ObstacleMap>(map)),
        max_calls_(max_calls),
        start_(Clock::now()) {
    for (const densik::Pose2& t : targets) {
      requests_.push_back(
          std::make_shared<const densik::v1::SolveRequest>(densik::MakeSolveRequest(t, map, {})));
    }
    for (int c = 0; c < in_flight; ++c) Next();
  }
  ~RecoveringLoad() { Stop(); }
  // Stops issuing and waits (bounded by the calls' deadlines) for the calls in flight.
  void Stop() {
    stop_.store(true);
    std::unique_lock lock(mutex_);
    idle_.wait_for(lock, 30s, [this] { return in_flight_ == 0; });
  }
  int64_t ok() const { return ok_.load(); }
  int64_t failed() {
    std::lock_guard lock(mutex_);
    int64_t n = 0;
    for (const auto& [what, count] : failures_) n += count;
    return n;
  }
  std::map<std::string, int64_t> failures() {
    std::lock_guard lock(mutex_);
    return failures_;
  }
  int64_t uploads() const { return uploads_.load(); }
  int64_t inline_sent() const { return inline_.load(); }
  int64_t retries() const { return retries_.load(); }

 private:
  void Next() {
    const int64_t i = started_.fetch_add(1);
    if (stop_.load() || i >= max_calls_) return;
    {
      std::lock_guard lock(mutex_);
      ++in_flight_;
    }
    client_.SolveAsync(requests_[static_cast<size_t>(i) % requests_.size()], map_,
                       [this](grpc::Status status, const densik::v1::SolveResponse&,
                              const densik::CallRecovery& recovery) { Done(status, recovery); });
  }
  // On a gRPC thread: records the call, then issues the next one.
  void Done(const grpc::Status& status, const densik::CallRecovery& recovery) {
    uploads_.fetch_add(recovery.map_uploads);
    inline_.fetch_add(recovery.map_inline ? 1 : 0);
    retries_.fetch_add(recovery.retries);
    if (status.ok()) {
      ok_.fetch_add(1);
    } else {
      std::lock_guard lock(mutex_);
      const double at = std::chrono::duration<double>(Clock::now() - start_).count();
      ++failures_[densik::StatusCodeName(status.error_code()) + std::string(": ") +
                  status.error_message() + " (" + std::to_string(at) + " s)"];
    }
    Next();
    std::lock_guard lock(mutex_);
    if (--in_flight_ == 0) idle_.notify_all();
  }

  densik::Client& client_;
  std::shared_ptr<const densik::ObstacleMap> map_;
  std::vector<std::shared_ptr<const densik::v1::SolveRequest>> requests_;
  int64_t max_calls_;
  Clock::time_point start_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> started_{0};
  std::atomic<int64_t> ok_{0};
  std::atomic<int64_t> uploads_{0};
  std::atomic<int64_t> inline_{0};
  std::atomic<int64_t> retries_{0};
  std::mutex mutex_;
  std::condition_variable idle_;
  int in_flight_ = 0;
  std::map<std::string, int64_t> failures_;
};

// Whether the replicas keep registered maps in their --cache-dir: a file there whose name holds
// the map's id (maps/<id>.map). A replacement replica reads it back instead of asking for an
// upload.
bool MapPersisted(const densik::ObstacleMap& map) {
  std::error_code error;
  for (const auto& entry :
       std::filesystem::recursive_directory_iterator(DENSIK_REPLICA_CACHE_DIR, error)) {
    if (entry.path().filename().string().find(map.id()) != std::string::npos) return true;
  }
  return false;
}

// Each replica replaced in turn while the load runs: `signal` (SIGTERM: drain, exit 0;
// SIGKILL), then a start on the same port with the same --cache-dir, until SERVING, then the
// load must reach it again before the next one goes. Every call must succeed: SIGTERM's
// refusals and SIGKILL's broken calls are retried on the others, or on the replacement within
// the call's deadline.
void ReplicaTest::RollingRestart(int signal) {
  densik::ClientOptions options;
  options.timeout = 10s;  // each call's deadline: far longer than a replacement
  options.wait_for_ready = true;
  options.retry.until_deadline = true;
  densik::Client client(RoundRobinTarget(), options);
  // Every replica holds the map before the load, as in steady state.
  for (int i = 0; i < 3 * kReplicas; ++i) ASSERT_TRUE(client.Solve(targets_[0], map_).ok());
  const bool persisted_before = MapPersisted(map_);

  RecoveringLoad load(client, targets_, map_, /*in_flight=*/4, /*max_calls=*/2'000'000);
  const auto wait_for_progress = [&](int64_t at_least, std::chrono::milliseconds bound) {
    const auto give_up = Clock::now() + bound;
    while (load.ok() < at_least && Clock::now() < give_up) std::this_thread::sleep_for(5ms);
    return load.ok() >= at_least;
  };
  ASSERT_TRUE(wait_for_progress(200, 5s)) << "the load did not start";
  for (int r = 0; r < kReplicas; ++r) {
    std::this_thread::sleep_for(300ms);
    const int stopped = replicas_[r]->Stop(signal);
    if (signal == SIGTERM) {
      EXPECT_TRUE(WIFEXITED(stopped) && WEXITSTATUS(stopped) == 0)
          << "replica " << r << ": wait status " << stopped;
    } else {
      EXPECT_TRUE(WIFSIGNALED(stopped) && WTERMSIG(stopped) == SIGKILL);
    }
    replicas_[r]->Restart();
    // The replacement takes calls again before the next replica goes.
    const auto give_up = Clock::now() + 10s;
    while (replicas_[r]->Solves() == 0 && Clock::now() < give_up) {
      std::this_thread::sleep_for(10ms);
    }
    EXPECT_GT(replicas_[r]->Solves(), 0u) << "replacement of replica " << r << " took no call";
  }
  EXPECT_TRUE(wait_for_progress(load.ok() + 500, 5s)) << "the load stalled after the restarts";
  load.Stop();

  std::printf(
      "rolling restart (%s): %lld calls OK, %lld failed; recoveries: %lld map uploads, "
      "%lld sent inline, %lld retries of UNAVAILABLE; map persisted in --cache-dir: %s\n",
      signal == SIGTERM ? "SIGTERM" : "SIGKILL", static_cast<long long>(load.ok()),
      static_cast<long long>(load.failed()), static_cast<long long>(load.uploads()),
      static_cast<long long>(load.inline_sent()), static_cast<long long>(load.retries()),
      persisted_before ? "yes" : "no");
  RecordProperty("map_uploads", std::to_string(load.uploads()));
  RecordProperty("retries", std::to_string(load.retries()));
  EXPECT_EQ(load.failed(), 0) << "failures:" << Describe(load.failures());
  // The maps are kept in --cache-dir, so the replacements load them from disk: nothing to
  // upload.
  EXPECT_TRUE(persisted_before) << "no file of the map in " << DENSIK_REPLICA_CACHE_DIR;
  EXPECT_EQ(load.uploads(), 0) << "maps were re-uploaded after restarts";
}

TEST_F(ReplicaTest, RollingRestartWithSigtermFailsNoCall) { RollingRestart(SIGTERM); }

TEST_F(ReplicaTest, RollingRestartWithSigkillFailsNoCall) { RollingRestart(SIGKILL); }

TEST_F(ReplicaTest, SigkillMidLoadFailsNoCall) { KillMidLoad(/*then_sigterm=*/false); }

TEST_F(ReplicaTest, SigkillThenSigtermMidLoadFailNoCall) { KillMidLoad(/*then_sigterm=*/true); }

}  // namespace

// kill -9 of the densik-server binary:
//   - during a load of idempotent requests through densik::Client (wait_for_ready, retries
//     until the deadline), restarted on the same port: every request succeeds, with the
//     answer of the solver in-process;
//   - while it builds and writes its density cache: the cache folder never holds a
//     half-written file under the final name (temporary file, fsync, rename), the next start
//     loads a complete cache or rebuilds, and a truncated cache is detected and rebuilt.
// Only the child processes the tests spawned are signalled, by their pid.
#include <atomic>
#include <mutex>
#include <random>
#include <thread>

#include "density_cache.h"
#include "reliability_support.h"

namespace densik::test {
namespace {

using Clock = std::chrono::steady_clock;
using densik::testing::ServerProcess;
using namespace std::chrono_literals;

// A fresh folder under the system's temporary folder, removed at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              (name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

std::filesystem::path LogPath(const std::string& name) {
  return std::filesystem::path(DENSIK_TEST_LOG_DIR) / (name + ".log");
}

std::vector<std::string> ServerArgs(const std::filesystem::path& cache_dir) {
  // The paper's pass by default, so that every answer compares with the in-process Solver
  // (a search preset's answers also depend on whether the reachability table is attached yet).
  return {"--cache-dir", cache_dir.string(), "--threads", "2", "--log-level",
          "info",        "--default-preset", "fast"};
}

bool WaitForFile(const std::filesystem::path& path, std::chrono::seconds bound) {
  const auto give_up = Clock::now() + bound;
  while (!std::filesystem::exists(path)) {
    if (Clock::now() > give_up) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// The density cache file the servers of these tests write (the built-in paper-17).
std::filesystem::path Paper17CacheFile(const std::filesystem::path& dir) {
  return server::DensityCachePath(dir, MakePaperManipulator(17));
}

bool SameSolution(const Solution& a, const Solution& b) {
  return a.states == b.states && a.error == b.error && a.collision_free == b.collision_free &&
         a.converged == b.converged && a.first_colliding_module == b.first_colliding_module &&
         a.end_effector.x() == b.end_effector.x() && a.end_effector.y() == b.end_effector.y() &&
         a.end_effector.theta() == b.end_effector.theta();
}

TEST(Kill9Test, RestartOnTheSamePortLosesNoIdempotentRequest) {
  TempDir cache("densik-kill9-cache");
  ServerProcess server(DENSIK_SERVER_BINARY, LogPath("kill9-load"));
  server.Start(ServerArgs(cache.path()));
  const int port = server.port();
  // Restarts are warm, as in production: wait for the first start's cache file.
  ASSERT_TRUE(WaitForFile(Paper17CacheFile(cache.path()), 60s));

  // The expected answers, from the solver in-process.
  const Reference reference;
  const OccupancyGrid grid = BenchMap(1);
  const ObstacleField field(reference.arm, grid);
  std::vector<Pose2> targets;
  {
    const std::vector<Pose2> all = BenchTargets();
    for (size_t k = 0; k < all.size(); k += 29) targets.push_back(all[k]);
  }
  std::vector<Solution> expected;
  for (const Pose2& t : targets) expected.push_back(reference.solver.Solve(t, &field, {}));

  densik::ClientOptions options;
  options.load_balancing = "pick_first";
  options.timeout = 30s;  // each call's deadline: far longer than a restart
  options.wait_for_ready = true;
  options.retry.until_deadline = true;
  densik::Client client(server.address(), options);
  const densik::ObstacleMap map(grid);

  // The load: three threads of Solve by map_id, one of SolveBatch (8 targets), closed loop,
  // bounded in calls and by a stop flag; each call's interval is kept to count those that a
  // kill interrupted.
  constexpr int kThreads = 4;
  constexpr int64_t kMaxCalls = 200000;
  struct Interval {
    Clock::time_point start, end;
  };
  std::atomic<bool> stop{false};
  std::atomic<int64_t> started{0}, ok{0};
  std::mutex mutex;
  std::vector<std::string> failures;
  std::vector<Interval> intervals;
  const auto fail = [&](std::string what) {
    std::lock_guard lock(mutex);
    if (failures.size() < 20) failures.push_back(std::move(what));
  };
  std::vector<std::thread> workers;
  for (int t = 0; t < kThreads; ++t) {
    workers.emplace_back([&, t] {
      std::vector<Interval> mine;
      for (int64_t i; !stop.load() && (i = started.fetch_add(1)) < kMaxCalls;) {
        const size_t k = static_cast<size_t>(i) % targets.size();
        const Clock::time_point start = Clock::now();
        bool good = true;
        if (t == 0) {
          std::vector<Pose2> batch;
          for (size_t j = 0; j < 8; ++j) batch.push_back(targets[(k + j) % targets.size()]);
          const densik::BatchResult r = client.SolveBatch(batch, map);
          good = r.ok() && r.results.size() == batch.size();
          for (size_t j = 0; good && j < batch.size(); ++j) {
            good = SameSolution(r.results[j].solution, expected[(k + j) % targets.size()]);
          }
          if (!good) fail("SolveBatch " + std::to_string(i) + ": " + r.status.error_message());
        } else {
          const densik::SolveResult r = client.Solve(targets[k], map);
          good = r.ok() && SameSolution(r.solution, expected[k]);
          if (!good) fail("Solve " + std::to_string(i) + ": " + r.status.error_message());
        }
        if (good) ok.fetch_add(1);
        mine.push_back({start, Clock::now()});
      }
      std::lock_guard lock(mutex);
      intervals.insert(intervals.end(), mine.begin(), mine.end());
    });
  }

  // Three kills at random points of the load, each followed by a restart on the same port
  // after a random pause.
  std::mt19937 random(std::random_device{}());
  std::uniform_int_distribution<int> pause_ms(300, 1500);
  struct Kill {
    Clock::time_point at;
    double down_s;  // until the new process is SERVING
  };
  std::vector<Kill> kills;
  std::this_thread::sleep_for(500ms);
  for (int k = 0; k < 3; ++k) {
    const int64_t before = ok.load();
    const Clock::time_point at = Clock::now();
    const int status = server.Stop(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms(random)));
    server.Start(ServerArgs(cache.path()), port);
    kills.push_back({at, std::chrono::duration<double>(Clock::now() - at).count()});
    EXPECT_TRUE(Eventually([&] { return ok.load() > before + 200; }, 20.0))
        << "the load did not resume after restart " << k;
    std::this_thread::sleep_for(std::chrono::milliseconds(200 + pause_ms(random)));
  }
  stop.store(true);
  for (std::thread& w : workers) w.join();

  int interrupted = 0;
  double longest_s = 0;
  for (const Interval& call : intervals) {
    longest_s = std::max(longest_s, std::chrono::duration<double>(call.end - call.start).count());
    for (const Kill& kill : kills) interrupted += call.start <= kill.at && kill.at < call.end;
  }
  std::string downtimes;
  for (const Kill& kill : kills) downtimes += " " + std::to_string(kill.down_s);
  std::printf(
      "kill -9 x%zu: %zu calls, %lld OK, %d in flight at a kill; down (kill to SERVING, "
      "s):%s; longest call %.3f s\n",
      kills.size(), intervals.size(), static_cast<long long>(ok.load()), interrupted,
      downtimes.c_str(), longest_s);
  std::string described;
  for (const std::string& f : failures) described += "\n  " + f;
  EXPECT_TRUE(failures.empty()) << failures.size() << " failed or wrong:" << described;
  EXPECT_EQ(ok.load(), static_cast<int64_t>(intervals.size()));
  EXPECT_GT(interrupted, 0) << "no call was in flight at a kill; the test proved nothing";
  server.Stop(SIGTERM);
}

// The cache folder after a kill: the final file, if any, is complete; anything else is a
// temporary file (or the map store's folder, maps/, empty here: no map was registered).
// @return whether a temporary file was left (the kill hit the write).
bool ExpectNoHalfWrittenCache(const std::filesystem::path& dir, const std::string& when) {
  const Manipulator arm = MakePaperManipulator(17);
  bool temporary = false;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const std::string final_name = Paper17CacheFile(dir).filename().string();
    if (name == "maps" && entry.is_directory()) {
      EXPECT_TRUE(std::filesystem::is_empty(entry.path())) << when;
    } else if (name == final_name) {
      const server::CacheLoadResult loaded = server::LoadDensityCache(dir, arm, {});
      EXPECT_EQ(loaded.status, server::CacheStatus::kLoaded)
          << when << ": " << server::CacheStatusName(loaded.status) << " " << loaded.detail;
    } else {
      EXPECT_TRUE(name.starts_with(final_name + ".tmp.")) << when << ": " << name;
      temporary = true;
    }
  }
  return temporary;
}

TEST(Kill9Test, KilledWhileWritingTheCacheNeverLeavesAHalfWrittenFile) {
  std::mt19937 random(std::random_device{}());
  std::uniform_int_distribution<int> delay_ms(0, 3000);
  int kills = 0, mid_write = 0, complete = 0;
  TempDir dir("densik-kill9-write");
  for (int trial = 0; trial < 8; ++trial) {
    // Each start finds an empty folder, so it builds and then writes.
    for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
      std::filesystem::remove(entry.path());
    }
    ServerProcess server(DENSIK_SERVER_BINARY, LogPath("kill9-write"));
    server.Spawn(ServerArgs(dir.path()));
    std::string when;
    if (trial < 4) {  // at a random point of start-up, build and write
      const int ms = delay_ms(random);
      std::this_thread::sleep_for(std::chrono::milliseconds(ms));
      when = "killed " + std::to_string(ms) + " ms after start";
    } else {  // as soon as the temporary file appears: during the write
      const auto give_up = Clock::now() + 60s;
      bool seen = false;
      while (!seen && Clock::now() < give_up) {
        for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
          seen = seen || entry.path().filename().string().find(".tmp.") != std::string::npos;
        }
        if (!seen) std::this_thread::sleep_for(100us);
      }
      when = seen ? "killed during the write" : "killed after 60 s (no temporary file seen)";
    }
    const int status = server.Stop(SIGKILL);
    if (WIFSIGNALED(status)) ++kills;
    if (ExpectNoHalfWrittenCache(dir.path(), when)) ++mid_write;
    complete += std::filesystem::exists(Paper17CacheFile(dir.path()));
  }
  std::printf("%d kills during start-up: %d left a temporary file, %d a complete cache\n", kills,
              mid_write, complete);
  EXPECT_GE(mid_write, 3) << "the kills did not hit the write";

  // The next start after a kill mid-write rebuilds, and writes a complete cache.
  ServerProcess server(DENSIK_SERVER_BINARY, LogPath("kill9-restart"));
  server.Start(ServerArgs(dir.path()));
  const std::filesystem::path file = Paper17CacheFile(dir.path());
  ASSERT_TRUE(WaitForFile(file, 60s));
  ASSERT_EQ(server.Stop(SIGTERM), 0);
  // The writer also removed the temporary file the killed one left.
  EXPECT_FALSE(ExpectNoHalfWrittenCache(dir.path(), "after a clean run"))
      << "a killed writer's temporary file was left behind";

  // A truncated cache (as an unsynced write would leave it) is detected and rebuilt.
  const auto size = std::filesystem::file_size(file);
  std::filesystem::resize_file(file, size / 2);
  ServerProcess truncated(DENSIK_SERVER_BINARY, LogPath("kill9-truncated"));
  truncated.Start(ServerArgs(dir.path()));
  EXPECT_TRUE(Eventually(
      [&] {
        return std::filesystem::exists(file) && std::filesystem::file_size(file) == size &&
               server::LoadDensityCache(dir.path(), MakePaperManipulator(17), {}).status ==
                   server::CacheStatus::kLoaded;
      },
      60.0))
      << "the truncated cache was not rewritten";
  EXPECT_NE(truncated.Log().find(server::CacheStatusName(server::CacheStatus::kTruncated)),
            std::string::npos)
      << truncated.Log();
  ExpectHealthy(truncated.port());
  EXPECT_EQ(truncated.Stop(SIGTERM), 0);
}

}  // namespace
}  // namespace densik::test

// The bar of issue 24, at the level of the tool: densik-loadtest --method solve with a map by id
// against one densik-server that is killed with SIGKILL in the middle of the measured run and
// started again on the same port with the same --cache-dir reports 0 errors (its calls retry
// across the downtime within their deadline and re-upload the map when the new server lacks
// it), and its report counts the recoveries.
//
// Both programs are real processes; the load tester is signalled only by its own pid, and only
// when it overruns its bound.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "../common/server_process.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// densik-loadtest with `args`, its output in `log`. @return its pid.
pid_t SpawnLoadtest(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> all = {DENSIK_LOADTEST_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return spawned == 0 ? pid : -1;
}

// Waits for `pid` to exit, at most `bound` (then SIGKILL). @return its exit code, or -1.
int WaitExit(pid_t pid, std::chrono::seconds bound) {
  const auto give_up = Clock::now() + bound;
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (Clock::now() > give_up) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(10ms);
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(LoadtestRestartTest, Kill9MidRunAndRestartReportsNoError) {
  const std::filesystem::path dir =
      std::filesystem::path(DENSIK_REPLICA_LOG_DIR) / "loadtest-kill9";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::create_directories(DENSIK_REPLICA_CACHE_DIR);
  // The replicas' density cache (warm).
  const std::vector<std::string> args = {"--cache-dir", DENSIK_REPLICA_CACHE_DIR, "--threads",
                                         "1",           "--default-preset",       "fast"};
  densik::testing::ServerProcess server(DENSIK_SERVER_BINARY, dir / "server.log");
  server.Start(args);
  const int port = server.port();

  const std::filesystem::path json = dir / "load.json";
  const std::filesystem::path log = dir / "loadtest.log";
  const pid_t loadtest =
      SpawnLoadtest({"--server", server.address(), "--method", "solve", "--map",
                     std::string(DENSIK_TEST_DATA_DIR) + "/bench/map_1000.yaml", "--concurrency",
                     "8", "--duration", "5", "--time-limit", "30", "--max-requests", "2000000",
                     "--timeout", "10", "--json", json.string()},
                    log);
  ASSERT_GT(loadtest, 0) << "cannot start " << DENSIK_LOADTEST_BINARY;

  // Mid-run: once the progress line shows two seconds of measurement (bounded).
  const auto give_up = Clock::now() + 30s;
  while (ReadFile(log).find("  2 s]") == std::string::npos && Clock::now() < give_up) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_NE(ReadFile(log).find("  2 s]"), std::string::npos) << ReadFile(log);
  const int killed = server.Stop(SIGKILL);
  EXPECT_TRUE(WIFSIGNALED(killed) && WTERMSIG(killed) == SIGKILL);
  server.Start(args, port);

  const int code = WaitExit(loadtest, 60s);
  const std::string output = ReadFile(log);
  EXPECT_EQ(code, 0) << output;
  ASSERT_TRUE(std::filesystem::exists(json)) << output;
  const nlohmann::json report = nlohmann::json::parse(ReadFile(json));
  const nlohmann::json& recoveries = report.at("recoveries");
  std::printf(
      "densik-loadtest across a kill -9: %lld calls, %lld errors; recovered %lld calls "
      "(%lld map uploads, %lld sent inline, %lld retries)\n",
      report.at("count").get<long long>(), report.at("errors").get<long long>(),
      recoveries.at("calls").get<long long>(), recoveries.at("map_uploads").get<long long>(),
      recoveries.at("map_inline").get<long long>(), recoveries.at("retries").get<long long>());
  EXPECT_EQ(report.at("errors").get<int64_t>(), 0) << output;
  EXPECT_GT(report.at("count").get<int64_t>(), 0);
  EXPECT_EQ(report.at("codes").size(), 1u) << report.at("codes").dump();
  // The restarted server read the map back from --cache-dir: the load uploaded nothing.
  bool persisted = false;
  std::error_code error;
  for (const auto& e :
       std::filesystem::recursive_directory_iterator(DENSIK_REPLICA_CACHE_DIR, error)) {
    if (e.path().filename().string().find(report.at("map_id").get<std::string>()) !=
        std::string::npos) {
      persisted = true;
    }
  }
  EXPECT_TRUE(persisted) << "no file of the map in " << DENSIK_REPLICA_CACHE_DIR;
  EXPECT_EQ(recoveries.at("map_uploads").get<int64_t>(), 0) << "the map was re-uploaded";
  EXPECT_LE(recoveries.at("map_uploads").get<int64_t>(), 8 * 2) << "more uploads than calls met";
}

}  // namespace

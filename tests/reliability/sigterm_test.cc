// SIGTERM of the densik-server binary right after SERVING, while it still builds its
// reachability tables in the background: the build is cancelled, so the process drains and
// exits at once instead of waiting for the whole build (about 1 s, several under sanitizers).
// Only the child process the test spawned is signalled, by its pid.
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <string>

#include "../common/sanitizers.h"
#include "reliability_support.h"

namespace densik::test {
namespace {

using Clock = std::chrono::steady_clock;
using densik::testing::ServerProcess;

TEST(SigtermTest, RightAfterServingCancelsTheTableBuildAndExitsAtOnce) {
  ServerProcess server(DENSIK_SERVER_BINARY,
                       std::filesystem::path(DENSIK_TEST_LOG_DIR) / "sigterm-after-serving.log");
  server.Start({"--cache-dir", DENSIK_TEST_CACHE_DIR, "--threads", "2", "--log-level", "info"});
  const auto start = Clock::now();
  const int status = server.Stop(SIGTERM);
  const double exit_s = std::chrono::duration<double>(Clock::now() - start).count();
  const std::string log = server.Log();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "wait status " << status << "\n"
                                                             << log;
  EXPECT_NE(log.find("stopped after draining"), std::string::npos) << log;
  // The build had no time to finish: it was cancelled, and nothing waited for it.
  EXPECT_NE(log.find("search tables not built: shutting down"), std::string::npos) << log;
  EXPECT_EQ(log.find("search tables ready"), std::string::npos) << log;
  // No call in flight: what remains is the server's own shutdown (gRPC's grace, the metrics
  // endpoint; 1.8 s measured in Release on a loaded 2-core machine), not the table build.
  EXPECT_LT(exit_s, densik::sanitizer::Slowdown(3.0) * 4.0) << log;
  std::printf("SIGTERM right after SERVING: exited in %.3f s\n", exit_s);
}

}  // namespace
}  // namespace densik::test

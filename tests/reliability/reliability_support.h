// Helpers of the reliability tests: in-process servers that load their densities from a cache
// shared by the suite, the server's own metrics, and the health check every limit test ends
// with.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>

#include "../common/sanitizers.h"
#include "../common/server_process.h"
#include "../integration/test_support.h"
#include "density_cache.h"
#include "engine.h"

namespace densik::test {

using densik::testing::HttpGetMetrics;
using densik::testing::MetricValue;
using densik::testing::RequestCount;

/// TestConfig with the suite's density cache, so that only the first server builds, and
/// (unless `metrics`) no metrics endpoint. Maps stay in memory: a map store shared by the
/// suite's servers would answer for maps that other tests registered.
inline server::ServerConfig CachedConfig(bool metrics = false) {
  server::ServerConfig config = TestConfig();
  config.cache_dir = DENSIK_TEST_CACHE_DIR;
  config.map_disk_bytes = 0;
  if (!metrics) config.metrics_listen.clear();
  return config;
}

/// A fresh cache folder, seeded with the suite's density cache when there is one (so that the
/// first start loads the densities rather than building them); removed at the end.
class SeededCacheDir {
 public:
  explicit SeededCacheDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
    const std::filesystem::path densities =
        server::DensityCachePath(DENSIK_TEST_CACHE_DIR, MakePaperManipulator(17));
    std::error_code ec;
    std::filesystem::copy_file(densities, path_ / densities.filename(), ec);
  }
  ~SeededCacheDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Solves counted by the server (densik_solves_total over every outcome).
inline double SolvesTotal(const std::string& exposition) {
  std::istringstream lines(exposition);
  std::string line;
  double total = 0.0;
  while (std::getline(lines, line)) {
    if (line.starts_with("densik_solves_total{"))
      total += std::stod(line.substr(line.rfind(' ') + 1));
  }
  return total;
}

inline v1::SolveRequest GoodSolveRequest() {
  v1::SolveRequest request;
  request.mutable_target()->set_x(8.0);
  request.mutable_target()->set_y(4.0);
  request.mutable_target()->set_theta(0.5);
  return request;
}

// Sanitizers slow the server down several times (TSan most): bounds on how soon it reacts scale
// by this (scripts/test.sh stages 2 and 3).
inline constexpr double kSanitizerSlowdown = sanitizer::Slowdown(5.0);
/// How soon a free server answers or reacts: 2 s, times the sanitizer slowdown.
inline constexpr double kPromptS = 2.0 * kSanitizerSlowdown;

/// The server still serves: health SERVING, and a Solve answers (each within 2 s, times the
/// sanitizer slowdown: a new channel's connection alone once took longer under TSan).
inline void ExpectHealthy(int port) {
  auto channel = Connect(port);
  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::Status status;
  EXPECT_EQ(HealthStatus(*health, server::kServiceName, &status, kPromptS),
            grpc::health::v1::HealthCheckResponse::SERVING)
      << status.error_message();
  auto stub = v1::InverseKinematics::NewStub(channel);
  v1::SolveResponse response;
  const grpc::Status s = stub->Solve(Context(kPromptS).get(), GoodSolveRequest(), &response);
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(response.states_size(), 17);
}

/// Polls `condition` every millisecond until it holds or `seconds` pass; returns it.
template <typename Condition>
bool Eventually(Condition condition, double seconds = kPromptS) {
  const auto give_up = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= give_up) return condition();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace densik::test

// densik::Client through a server outage, with ClientOptions::wait_for_ready and
// RetryPolicy::until_deadline: calls made while nothing listens wait for the server, calls
// answered UNAVAILABLE while it is not SERVING yet are retried, and every one succeeds within
// its deadline, on the synchronous, asynchronous (map recovery) and raw asynchronous paths.
// Without the options the same call fails fast.
#include <future>
#include <thread>

#include "reliability_support.h"

namespace densik::test {
namespace {

using namespace std::chrono_literals;

bool Ready(const auto& future) { return future.wait_for(0s) == std::future_status::ready; }

TEST(ClientRetryTest, CallsWaitThroughAnOutageUntilTheirDeadline) {
  const int port = densik::testing::FreePorts(1)[0];
  const std::string address = "127.0.0.1:" + std::to_string(port);
  densik::ClientOptions options;
  options.timeout = 20s;
  options.wait_for_ready = true;
  options.retry.until_deadline = true;
  densik::Client client(address, options);
  const densik::ObstacleMap map(BenchMap(1));
  const Pose2 target(8.0, 4.0, 0.5);

  // Nothing listens yet.
  std::future<densik::SolveResult> sync =
      std::async(std::launch::async, [&] { return client.Solve(target, map); });
  std::future<densik::SolveResult> by_map = client.SolveFuture(target, map);
  std::promise<grpc::Status> raw_done;
  client.SolveAsync(
      std::make_shared<const v1::SolveRequest>(GoodSolveRequest()),
      [&raw_done](grpc::Status s, const v1::SolveResponse&) { raw_done.set_value(std::move(s)); });
  std::future<grpc::Status> raw = raw_done.get_future();
  std::future<grpc::Status> ping = client.PingFuture();
  std::this_thread::sleep_for(1s);
  EXPECT_FALSE(Ready(sync) || Ready(by_map) || Ready(raw) || Ready(ping))
      << "a call ended while no server listened";

  // Listening but not SERVING: solves answer UNAVAILABLE, and are retried.
  server::ServerConfig config = CachedConfig();
  config.listen = address;
  server::Server server(config);
  server.Start();
  EXPECT_EQ(ping.wait_for(10s), std::future_status::ready);
  EXPECT_TRUE(ping.get().ok());
  std::this_thread::sleep_for(1s);
  EXPECT_FALSE(Ready(sync) || Ready(by_map) || Ready(raw))
      << "a solve ended while the server was not SERVING";
  server.LoadDensities();

  for (auto* future : {&sync, &by_map}) {
    ASSERT_EQ(future->wait_for(10s), std::future_status::ready);
    const densik::SolveResult r = future->get();
    EXPECT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.solution.states.size(), 17u);
  }
  ASSERT_EQ(raw.wait_for(10s), std::future_status::ready);
  const grpc::Status raw_status = raw.get();
  EXPECT_TRUE(raw_status.ok()) << raw_status.error_message();
  server.Shutdown(0ms);

  // The default client fails fast against a port where nothing listens.
  densik::ClientOptions defaults;
  defaults.timeout = 20s;
  densik::Client fail_fast(address, defaults);
  const auto start = std::chrono::steady_clock::now();
  const densik::SolveResult r = fail_fast.Solve(target);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::UNAVAILABLE) << r.status.error_message();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
}

}  // namespace
}  // namespace densik::test

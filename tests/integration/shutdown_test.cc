// Graceful shutdown: calls in flight when the drain starts all finish with their answers; the
// densik-server binary exits 0 on SIGTERM and SIGINT.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../common/metrics_text.h"
#include "../common/sanitizers.h"
#include "test_support.h"

extern char** environ;

namespace densik::test {
namespace {

// How long the spawned densik-server may take to exit after the signal: it drains its calls,
// several times slower under ASan and TSan (stage 3 saw a SIGTERM take more than 30 s under
// TSan while the server still waited for its reachability-table build, now cancelled).
constexpr std::chrono::seconds kExitBound{sanitizer::kActive ? 120 : 30};

TEST(ShutdownTest, CallsInFlightAreNotLost) {
  auto server = StartServer();
  auto channel = Connect(server->port());
  auto stub = v1::InverseKinematics::NewStub(channel);
  const OccupancyGrid map = BenchMap(2);
  const std::vector<Pose2> targets = BenchTargets();

  // Four large batches on the two worker threads, so that most are still queued at shutdown.
  constexpr int kBatches = 4;
  v1::SolveBatchRequest batch;
  *batch.mutable_grid() = ToWire(map);
  for (const Pose2& t : targets) *batch.add_targets() = ToWire(t);
  std::vector<grpc::Status> statuses(kBatches);
  std::vector<v1::SolveBatchResponse> responses(kBatches);
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::atomic<int> done{0};
  for (int b = 0; b < kBatches; ++b) {
    contexts.push_back(Context(60));
    stub->async()->SolveBatch(contexts.back().get(), &batch, &responses[b], [&, b](grpc::Status s) {
      statuses[b] = std::move(s);
      done.fetch_add(1);
    });
  }
  // And a stream that has been answered once, so it is certainly in flight.
  auto stream_context = Context(60);
  auto stream = stub->SolveStream(stream_context.get());
  v1::SolveRequest request;
  *request.mutable_target() = ToWire(targets[100]);
  ASSERT_TRUE(stream->Write(request));
  v1::SolveResponse response;
  ASSERT_TRUE(stream->Read(&response));

  // Wait (bounded) until every call has reached the server.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (server->inflight_calls() < kBatches + 1 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(server->inflight_calls(), kBatches + 1);
  ASSERT_LT(done.load(), kBatches) << "batches finished before shutdown; the test proves nothing";

  std::thread stopper([&] { server->Shutdown(std::chrono::seconds(30)); });
  // The stream keeps being served during the drain.
  int answered = 1;
  for (int k = 0; k < 20; ++k) {
    *request.mutable_target() = ToWire(targets[static_cast<size_t>(200 + k)]);
    if (!stream->Write(request) || !stream->Read(&response)) break;
    EXPECT_EQ(response.states_size(), 17);
    ++answered;
  }
  stream->WritesDone();
  const grpc::Status stream_status = stream->Finish();
  stopper.join();

  EXPECT_TRUE(stream_status.ok()) << stream_status.error_message();
  EXPECT_EQ(answered, 21);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (done.load() < kBatches && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(done.load(), kBatches);
  const ObstacleField field(MakePaperManipulator(17), map);
  for (int b = 0; b < kBatches; ++b) {
    EXPECT_TRUE(statuses[b].ok()) << "batch " << b << ": " << statuses[b].error_message();
    ASSERT_EQ(responses[b].results_size(), static_cast<int>(targets.size()));
    for (size_t k = 0; k < targets.size(); k += 500) {
      ExpectConsistent(responses[b].results(static_cast<int>(k)), targets[k], &map);
    }
  }
  // Shut down: new calls fail.
  v1::PingResponse pong;
  EXPECT_FALSE(stub->Ping(Context(2).get(), {}, &pong).ok());
}

// Unary calls racing the drain. A unary call stops counting in flight when its answer is
// handed to gRPC, and a refused one at once, so the shutdown's grace must let those answers
// out: every call the service answered (its densik_requests_total, OK or UNAVAILABLE while
// draining) must reach the client with that answer. gRPC itself cancels the calls that reach
// it in the last moment without being handed to the service (CANCELLED, never counted by it).
TEST(ShutdownTest, UnaryCallsRacingTheDrainGetTheServicesAnswer) {
  auto server = StartServer();
  auto channel = Connect(server->port());
  auto stub = v1::InverseKinematics::NewStub(channel);
  const std::vector<Pose2> targets = BenchTargets();
  std::atomic<uint64_t> ok{0}, refused{0}, cancelled{0}, other_unavailable{0};
  std::vector<std::string> unexpected;
  std::mutex unexpected_mutex;
  auto caller = [&](int id) {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    // Until the server is gone: 50 calls in a row that found no server.
    int no_server = 0;
    for (int k = 0; k < 50000 && no_server < 50 && std::chrono::steady_clock::now() < give_up;
         ++k) {
      grpc::Status status;
      if ((k + id) % 2 == 0) {
        v1::PingResponse pong;
        status = stub->Ping(Context(5).get(), {}, &pong);
      } else {
        v1::SolveRequest request;
        *request.mutable_target() = ToWire(targets[static_cast<size_t>(k) % targets.size()]);
        v1::SolveResponse response;
        status = stub->Solve(Context(5).get(), request, &response);
        if (status.ok() && response.states_size() != 17) {
          status = grpc::Status(grpc::StatusCode::INTERNAL, "an answer without its states");
        }
      }
      const bool unavailable = status.error_code() == grpc::StatusCode::UNAVAILABLE;
      const bool refusal =
          unavailable && status.error_message().find("shutting down") != std::string::npos;
      no_server = unavailable && !refusal ? no_server + 1 : 0;
      if (status.ok()) {
        ok.fetch_add(1);
      } else if (refusal) {
        refused.fetch_add(1);
      } else if (unavailable) {
        other_unavailable.fetch_add(1);  // no server any more
      } else if (status.error_code() == grpc::StatusCode::CANCELLED) {
        cancelled.fetch_add(1);
      } else {
        std::lock_guard lock(unexpected_mutex);
        unexpected.push_back(std::to_string(status.error_code()) + " " + status.error_message());
      }
    }
  };
  // A batch in flight (started first, so that it is the call counted) holds the drain open
  // while the unary calls are refused: 10,000 targets (the server's default batch limit).
  v1::SolveBatchRequest batch;
  *batch.mutable_grid() = ToWire(BenchMap(1));
  for (size_t k = 0; k < 10000; ++k) *batch.add_targets() = ToWire(targets[k % targets.size()]);
  v1::SolveBatchResponse batch_response;
  grpc::Status batch_status;
  std::atomic<bool> batch_done{false};
  auto batch_context = Context(60);
  stub->async()->SolveBatch(batch_context.get(), &batch, &batch_response, [&](grpc::Status s) {
    batch_status = std::move(s);
    batch_done.store(true);
  });
  const auto arrived = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (server->inflight_calls() == 0 && std::chrono::steady_clock::now() < arrived) {
    std::this_thread::yield();
  }
  std::vector<std::thread> callers;
  for (int id = 0; id < 4; ++id) callers.emplace_back(caller, id);
  // Let the calls flow, then drain while they keep coming.
  const auto flowing = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (ok.load() < 200 && std::chrono::steady_clock::now() < flowing) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  server->Shutdown(std::chrono::seconds(30));
  for (std::thread& t : callers) t.join();
  const auto batch_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!batch_done.load() && std::chrono::steady_clock::now() < batch_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(batch_done.load());
  EXPECT_TRUE(batch_status.ok()) << batch_status.error_message();

  const std::string metrics = server->MetricsExposition();
  const uint64_t served_ok = densik::testing::RequestCount(metrics, "Ping") +
                             densik::testing::RequestCount(metrics, "Solve");
  const uint64_t served_refused = densik::testing::RequestCount(metrics, "Ping", "UNAVAILABLE") +
                                  densik::testing::RequestCount(metrics, "Solve", "UNAVAILABLE");
  EXPECT_GE(ok.load(), 200u);
  EXPECT_GT(served_refused, 0u) << "no call raced the drain; the test proves nothing";
  EXPECT_EQ(ok.load(), served_ok) << "answers the service gave were lost";
  EXPECT_EQ(refused.load(), served_refused) << "refusals the service gave were lost";
  EXPECT_TRUE(unexpected.empty()) << unexpected.size() << " calls failed otherwise, e.g. "
                                  << (unexpected.empty() ? "" : unexpected.front());
  std::printf("answered %llu, refused %llu, cancelled by gRPC %llu, no server %llu\n",
              static_cast<unsigned long long>(ok.load()),
              static_cast<unsigned long long>(refused.load()),
              static_cast<unsigned long long>(cancelled.load()),
              static_cast<unsigned long long>(other_unavailable.load()));
}

// Runs the densik-server binary, waits for SERVING, sends a signal, expects exit status 0.
void RunBinaryAndSignal(int signal_number) {
  // A free port: bind one with a throwaway gRPC server, release it, hand it to the child.
  int free_port = 0;
  {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &free_port);
    auto probe = builder.BuildAndStart();
    ASSERT_NE(probe, nullptr);
    probe->Shutdown();
  }
  std::vector<std::string> args = {DENSIK_SERVER_BINARY,
                                   "--listen",
                                   "127.0.0.1:" + std::to_string(free_port),
                                   "--metrics",
                                   "",
                                   "--threads",
                                   "2",
                                   "--log-level",
                                   "warn"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, DENSIK_SERVER_BINARY, nullptr, nullptr, argv.data(), environ), 0);

  bool serving = false;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!serving && std::chrono::steady_clock::now() < give_up) {
    // A fresh channel per attempt: one that failed to connect before the child listened
    // waits out its reconnect backoff.
    auto health = grpc::health::v1::Health::NewStub(Connect(free_port));
    grpc::Status status;
    serving =
        HealthStatus(*health, "", &status, 0.5) == grpc::health::v1::HealthCheckResponse::SERVING;
    if (!serving) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(serving);
  ASSERT_EQ(::kill(pid, signal_number), 0);  // the child we spawned, by its pid
  int wstatus = 0;
  const auto wait_until = std::chrono::steady_clock::now() + kExitBound;
  pid_t waited = 0;
  while ((waited = ::waitpid(pid, &wstatus, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() < wait_until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (waited == 0) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &wstatus, 0);
    FAIL() << "densik-server did not exit after signal " << signal_number;
  }
  ASSERT_TRUE(WIFEXITED(wstatus));
  EXPECT_EQ(WEXITSTATUS(wstatus), 0);
}

TEST(ShutdownTest, BinaryExitsZeroOnSigterm) { RunBinaryAndSignal(SIGTERM); }
TEST(ShutdownTest, BinaryExitsZeroOnSigint) { RunBinaryAndSignal(SIGINT); }

}  // namespace
}  // namespace densik::test

// Graceful shutdown: calls in flight when the drain starts all finish with their answers; the
// densik-server binary exits 0 on SIGTERM and SIGINT.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <atomic>
#include <thread>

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
  *batch.mutable_grid() = ToProto(map);
  for (const Pose2& t : targets) *batch.add_targets() = ToProto(t);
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
  *request.mutable_target() = ToProto(targets[100]);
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
    *request.mutable_target() = ToProto(targets[static_cast<size_t>(200 + k)]);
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

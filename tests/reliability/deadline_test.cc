// Deadlines and cancellation: a SolveBatch whose deadline passes stops solving (the engine
// checks the deadline between chunks, before gRPC's own cancellation) and answers
// DEADLINE_EXCEEDED promptly, leaving the workers free; cancelled SolveStreams end and their
// reactors are deleted, however many times it happens.
#include <algorithm>
#include <cmath>
#include <future>
#include <iostream>
#include <thread>

#include "reliability_support.h"

namespace densik::test {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

class DeadlineTest : public ::testing::Test {
 protected:
  static constexpr int kRepeats = 20;  // 168,000 targets: about a second of ABC on two workers
  // A faster machine gets a larger batch, up to this many repeats (840,000 targets, a request
  // of about 24 MB within the server's 64 MB limit).
  static constexpr int kMaxRepeats = 100;
  // The shortest deadline the expired-batch test sets.
  static constexpr double kShortestDeadlineS = 0.3;

  static void SetUpTestSuite() {
    server::ServerConfig config = CachedConfig(/*metrics=*/true);
    config.limits.max_batch = kMaxRepeats * static_cast<int>(BenchTargets().size());
    server_ = StartServer(config).release();
  }
  static void TearDownTestSuite() { delete server_; }

  void SetUp() override { stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())); }

  // A batch of every bench target `repeats` times, ABC, against bench map 1 by map_id.
  v1::SolveBatchRequest LargeBatch(int repeats = kRepeats) {
    v1::PutObstacleMapRequest put;
    *put.mutable_grid() = ToWire(BenchMap(1));
    v1::PutObstacleMapResponse id;
    EXPECT_TRUE(stub_->PutObstacleMap(Context().get(), put, &id).ok());
    v1::SolveBatchRequest batch;
    batch.set_map_id(id.map_id());
    batch.mutable_options()->set_avoidance(v1::AVOIDANCE_ABC);
    const std::vector<Pose2> targets = BenchTargets();
    for (int r = 0; r < repeats; ++r) {
      for (const Pose2& t : targets) *batch.add_targets() = ToWire(t);
    }
    return batch;
  }

  static server::Server* server_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* DeadlineTest::server_ = nullptr;

TEST_F(DeadlineTest, ExpiredBatchAnswersDeadlineExceededPromptlyAndFreesTheWorkers) {
  v1::SolveBatchRequest batch = LargeBatch();
  // The whole batch takes far longer than the deadline: a twentieth of it (by count), timed,
  // makes sure the test proves something on any machine.
  v1::SolveBatchRequest part = batch;
  part.mutable_targets()->DeleteSubrange(batch.targets_size() / 20,
                                         batch.targets_size() - batch.targets_size() / 20);
  v1::SolveBatchResponse part_response;
  const Clock::time_point part_start = Clock::now();
  ASSERT_TRUE(stub_->SolveBatch(Context(60).get(), part, &part_response).ok());
  double full_estimate_s = 20.0 * SecondsSince(part_start);
  // Solves get faster (a machine of 2026-12-20 solved the 168,000 targets in 0.9 s): grow the
  // batch until it takes at least ten times the shortest deadline below.
  constexpr double kWantedS = 10 * kShortestDeadlineS;
  if (full_estimate_s < kWantedS) {
    const double per_repeat_s = full_estimate_s / kRepeats;
    const int repeats =
        std::min(kMaxRepeats, static_cast<int>(std::ceil(kWantedS / std::max(per_repeat_s, 1e-6))));
    batch = LargeBatch(repeats);
    full_estimate_s = per_repeat_s * repeats;
  }

  const std::string metrics_before = HttpGetMetrics(server_->metrics_port());
  const double solves_before = SolvesTotal(metrics_before);
  const uint64_t expired_before = RequestCount(metrics_before, "SolveBatch", "DEADLINE_EXCEEDED");
  // Long enough for the 4.8 MB request to arrive and the workers to start, far shorter than the
  // batch: an eighth of it, at least 0.3 s. A fixed 0.3 s was too short under TSan on a loaded
  // machine (the whole batch about 45 s): gRPC expired the call before the request had arrived,
  // the handler never ran and the server counted no SolveBatch at all.
  const double deadline_s = std::max(kShortestDeadlineS, full_estimate_s / 8);
  ASSERT_GT(full_estimate_s, 4 * deadline_s) << "the batch is too small to outlast its deadline";
  v1::SolveBatchResponse response;
  const Clock::time_point start = Clock::now();
  const grpc::Status status = stub_->SolveBatch(Context(deadline_s).get(), batch, &response);
  const double answered_s = SecondsSince(start);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  EXPECT_LT(answered_s, deadline_s + 2.0);

  // The server answers DEADLINE_EXCEEDED itself, promptly, and stops within a chunk: no call in
  // flight soon after, most of the work left undone.
  EXPECT_TRUE(Eventually([&] {
    return RequestCount(HttpGetMetrics(server_->metrics_port()), "SolveBatch",
                        "DEADLINE_EXCEEDED") == expired_before + 1;
  })) << "the server did not answer the batch DEADLINE_EXCEEDED within 2 s of its deadline"
      << (kSanitizerSlowdown > 1 ? " (times the sanitizer slowdown)" : "");
  EXPECT_TRUE(Eventually([] { return server_->inflight_calls() == 0; }))
      << server_->inflight_calls() << " calls still in flight";
  const double solved = SolvesTotal(HttpGetMetrics(server_->metrics_port())) - solves_before;
  EXPECT_LT(solved, batch.targets_size() / 2) << "the batch went on solving past its deadline";
  std::printf(
      "deadline %.0f ms: answered after %.3f s; the server solved %.0f of %d targets "
      "before stopping (the whole batch: about %.1f s)\n",
      deadline_s * 1e3, answered_s, solved, batch.targets_size(), full_estimate_s);

  // The workers are free: a small batch and a Solve answer at once.
  v1::SolveBatchRequest small = part;
  small.mutable_targets()->DeleteSubrange(16, small.targets_size() - 16);
  const Clock::time_point after = Clock::now();
  v1::SolveBatchResponse small_response;
  const grpc::Status small_status =
      stub_->SolveBatch(Context(kPromptS).get(), small, &small_response);
  EXPECT_TRUE(small_status.ok()) << small_status.error_message();
  EXPECT_EQ(small_response.results_size(), 16);
  ExpectHealthy(server_->port());
  EXPECT_LT(SecondsSince(after), kPromptS);
}

// The engine's own check, without gRPC: the deadline stops a batch that nobody cancels.
TEST_F(DeadlineTest, EngineStopsAtTheDeadlineBetweenChunks) {
  const v1::SolveBatchRequest batch = LargeBatch();
  server::Engine& engine = server_->engine();
  struct Run {
    grpc::Status status;
    int solved = 0;
    double seconds = 0.0;
  };
  auto run = [&engine](const v1::SolveBatchRequest& request,
                       std::chrono::system_clock::time_point deadline) {
    server::Engine::BatchJob job;
    Run r;
    if (const grpc::Status prepared = engine.PrepareBatch(request, &job); !prepared.ok()) {
      ADD_FAILURE() << "PrepareBatch: " << prepared.error_message();
      return r;  // RunBatch needs a prepared job
    }
    v1::SolveBatchResponse results;
    std::promise<grpc::Status> done;
    const Clock::time_point start = Clock::now();
    engine.RunBatch(
        job, &results, deadline, [] { return false; },
        [&done](grpc::Status s) { done.set_value(std::move(s)); });
    std::future<grpc::Status> answer = done.get_future();
    if (answer.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
      ADD_FAILURE() << "the batch did not finish within 60 s";
      return r;
    }
    r.status = answer.get();
    r.seconds = SecondsSince(start);
    for (const v1::SolveResponse& x : results.results()) r.solved += x.states_size() > 0 ? 1 : 0;
    return r;
  };
  // How long the whole batch takes on this machine (solves got faster over time; a fixed
  // deadline once let more than half of it through): a fifth of it, timed. The deadline is a
  // fifth of the whole, so that about a fifth is solved when the workers stop.
  v1::SolveBatchRequest part = batch;
  part.mutable_targets()->DeleteSubrange(batch.targets_size() / 5,
                                         batch.targets_size() - batch.targets_size() / 5);
  const Run timed = run(part, std::chrono::system_clock::time_point::max());
  ASSERT_TRUE(timed.status.ok()) << timed.status.error_message();
  const double whole_s = 5.0 * timed.seconds;
  const double deadline_s = std::max(0.02, whole_s / 5);
  std::cout << "whole batch about " << whole_s << " s; deadline " << deadline_s << " s\n";
  for (const double d : {-1.0, deadline_s}) {
    const Run r = run(batch, std::chrono::system_clock::now() +
                                 std::chrono::microseconds(static_cast<int64_t>(d * 1e6)));
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
        << r.status.error_message();
    EXPECT_LT(r.seconds, deadline_s + 2.0);
    if (d < 0) {
      EXPECT_EQ(r.solved, 0) << "a batch past its deadline solved targets";
    } else {
      std::cout << "solved " << r.solved << " of " << batch.targets_size() << " by the deadline\n";
      EXPECT_GT(r.solved, 0) << "the workers did not start before the deadline";
      EXPECT_LT(r.solved, batch.targets_size() / 2);
    }
  }
  ExpectHealthy(server_->port());
}

TEST(StreamCancelTest, CancelledStreamsFreeTheirReactors) {
  server::ServerConfig config = CachedConfig(/*metrics=*/true);
  config.limits.max_streams = 16;
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  const std::vector<Pose2> targets = BenchTargets();
  // Cancelled streams must give their slots back: 40 rounds of 16 (the limit) would be refused
  // from the second round on if a single reactor were leaked.
  constexpr int kRounds = 40;
  constexpr int kStreams = 16;
  int cancelled = 0;
  for (int round = 0; round < kRounds; ++round) {
    std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
    std::vector<std::unique_ptr<grpc::ClientReaderWriter<v1::SolveRequest, v1::SolveResponse>>>
        streams;
    for (int k = 0; k < kStreams; ++k) {
      contexts.push_back(Context(30));
      streams.push_back(stub->SolveStream(contexts.back().get()));
      v1::SolveRequest request;
      *request.mutable_target() = ToWire(targets[static_cast<size_t>(round * kStreams + k)]);
      ASSERT_TRUE(streams.back()->Write(request));
      v1::SolveResponse response;
      ASSERT_TRUE(streams.back()->Read(&response)) << "round " << round << ", stream " << k;
      ASSERT_EQ(response.states_size(), 17);
      // Mid-stream: one more request the server may be reading, solving or answering.
      ASSERT_TRUE(streams.back()->Write(request));
    }
    ASSERT_EQ(server->open_streams(), kStreams);
    for (int k = 0; k < kStreams; ++k) {
      contexts[static_cast<size_t>(k)]->TryCancel();
      const grpc::Status s = streams[static_cast<size_t>(k)]->Finish();
      EXPECT_EQ(s.error_code(), grpc::StatusCode::CANCELLED) << s.error_message();
      cancelled += s.error_code() == grpc::StatusCode::CANCELLED ? 1 : 0;
    }
    ASSERT_TRUE(Eventually([&] { return server->open_streams() == 0; }))
        << "round " << round << ": " << server->open_streams() << " stream reactors left";
    ASSERT_TRUE(Eventually([&] { return server->inflight_calls() == 0; }))
        << "round " << round << ": " << server->inflight_calls() << " calls in flight";
  }
  EXPECT_EQ(cancelled, kRounds * kStreams);
  const std::string metrics = HttpGetMetrics(server->metrics_port());
  EXPECT_EQ(MetricValue(metrics, "densik_streams_open"), 0.0);
  EXPECT_EQ(MetricValue(metrics, "densik_inflight_calls"), 0.0);
  ExpectHealthy(server->port());
}

}  // namespace
}  // namespace densik::test

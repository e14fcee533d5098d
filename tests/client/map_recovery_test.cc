// The client decides to upload a map from the reason in the status details (MAP_NOT_FOUND),
// never from the message: a fake server answers NOT_FOUND with a chosen reason and message,
// and counts what the client sends.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <memory>
#include <string>

#include "densik/client.h"
#include "densik/obstacle_map.h"
#include "densik/wire/error_reason.h"

namespace densik {
namespace {

using wire::ErrorReason;

// Answers the first `times` Solve and SolveBatch calls with `answer`, the others OK;
// PutObstacleMap succeeds.
class FakeService final : public v1::InverseKinematics::CallbackService {
 public:
  explicit FakeService(grpc::Status answer, int times = 1 << 30)
      : answer_(std::move(answer)), times_(times) {}

  grpc::ServerUnaryReactor* Solve(grpc::CallbackServerContext* context,
                                  const v1::SolveRequest* request, v1::SolveResponse*) override {
    Count(request->obstacles_case() == v1::SolveRequest::kGrid);
    return Finish(context, Answer());
  }
  grpc::ServerUnaryReactor* SolveBatch(grpc::CallbackServerContext* context,
                                       const v1::SolveBatchRequest* request,
                                       v1::SolveBatchResponse*) override {
    Count(request->obstacles_case() == v1::SolveBatchRequest::kGrid);
    return Finish(context, Answer());
  }
  grpc::ServerUnaryReactor* PutObstacleMap(grpc::CallbackServerContext* context,
                                           const v1::PutObstacleMapRequest*,
                                           v1::PutObstacleMapResponse*) override {
    ++puts;
    return Finish(context, grpc::Status::OK);
  }

  std::atomic<int> by_id{0};
  std::atomic<int> inline_grid{0};
  std::atomic<int> puts{0};

 private:
  void Count(bool inline_sent) { ++(inline_sent ? inline_grid : by_id); }
  grpc::Status Answer() { return answered_++ < times_ ? answer_ : grpc::Status::OK; }
  static grpc::ServerUnaryReactor* Finish(grpc::CallbackServerContext* context,
                                          const grpc::Status& status) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    reactor->Finish(status);
    return reactor;
  }

  grpc::Status answer_;
  int times_;
  std::atomic<int> answered_{0};
};

class MapRecoveryTest : public ::testing::Test {
 protected:
  void Start(grpc::Status answer, int times = 1 << 30, bool retry_until_deadline = false) {
    service_ = std::make_unique<FakeService>(std::move(answer), times);
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    ASSERT_NE(port, 0);
    ClientOptions options;
    options.retry.max_attempts = 1;
    options.retry.until_deadline = retry_until_deadline;
    options.retry.initial_backoff = std::chrono::milliseconds(1);
    client_ = std::make_unique<Client>("127.0.0.1:" + std::to_string(port), options);
  }
  void TearDown() override {
    client_.reset();
    if (server_) server_->Shutdown();
  }

  static ObstacleMap Map() {
    OccupancyGrid grid(Eigen::Vector2d(0.0, 0.0), 0.5, 4, 4, std::vector<uint8_t>(16, 0));
    return ObstacleMap(grid);
  }

  std::unique_ptr<FakeService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<Client> client_;
};

// A message that names the map, with the reason of a missing manipulator: final.
grpc::Status ManipulatorNotFoundSayingMap() {
  return wire::MakeError(grpc::StatusCode::NOT_FOUND, ErrorReason::kManipulatorNotFound,
                         "map_id: no map for this manipulator");
}

// A message that names the manipulator, with the reason of a missing map: upload.
grpc::Status MapNotFoundSayingManipulator() {
  return wire::MakeError(grpc::StatusCode::NOT_FOUND, ErrorReason::kMapNotFound,
                         "manipulator: its map is not here");
}

TEST_F(MapRecoveryTest, ManipulatorNotFoundIsFinalWhateverTheMessage) {
  Start(ManipulatorNotFoundSayingMap());
  const SolveResult r = client_->Solve(Pose2(1.0, 0.0, 0.0), Map());
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_FALSE(r.map_uploaded);
  const BatchResult b =
      client_->SolveBatchFuture(std::vector<Pose2>{Pose2(1.0, 0.0, 0.0)}, Map()).get();
  EXPECT_EQ(b.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_FALSE(b.map_uploaded);
  EXPECT_EQ(service_->puts.load(), 0);
  EXPECT_EQ(service_->by_id.load(), 2);
  EXPECT_EQ(service_->inline_grid.load(), 0);
}

TEST_F(MapRecoveryTest, MapNotFoundUploadsThenSendsInlineWhateverTheMessage) {
  Start(MapNotFoundSayingManipulator());
  const SolveResult r = client_->Solve(Pose2(1.0, 0.0, 0.0), Map());
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(r.map_uploaded);
  EXPECT_EQ(service_->puts.load(), 1);
  EXPECT_EQ(service_->by_id.load(), 2);  // before and after the upload
  EXPECT_EQ(service_->inline_grid.load(), 1);

  const SolveResult a = client_->SolveFuture(Pose2(1.0, 0.0, 0.0), Map()).get();
  EXPECT_TRUE(a.map_uploaded);
  EXPECT_EQ(service_->puts.load(), 2);
  EXPECT_EQ(service_->by_id.load(), 4);
  EXPECT_EQ(service_->inline_grid.load(), 2);
}

TEST_F(MapRecoveryTest, NotFoundWithoutAReasonIsFinal) {
  Start(grpc::Status(grpc::StatusCode::NOT_FOUND, "map_id: this server holds no map"));
  const SolveResult r = client_->Solve(Pose2(1.0, 0.0, 0.0), Map());
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_FALSE(r.map_uploaded);
  EXPECT_EQ(service_->puts.load(), 0);
}

// A prebuilt request through the recovering call: what it did comes back with its answer.
struct Recovered {
  grpc::Status status;
  CallRecovery recovery;
};

Recovered SolvePrebuilt(Client& client, const ObstacleMap& map) {
  std::promise<Recovered> answer;
  client.SolveAsync(
      std::make_shared<const v1::SolveRequest>(MakeSolveRequest(Pose2(1.0, 0.0, 0.0), map, {})),
      std::make_shared<const ObstacleMap>(map),
      [&answer](grpc::Status status, const v1::SolveResponse&, const CallRecovery& recovery) {
        answer.set_value({std::move(status), recovery});
      });
  return answer.get_future().get();
}

Recovered SolveBatchPrebuilt(Client& client, const ObstacleMap& map) {
  std::promise<Recovered> answer;
  const std::vector<Pose2> targets{Pose2(1.0, 0.0, 0.0)};
  client.SolveBatchAsync(
      std::make_shared<const v1::SolveBatchRequest>(MakeSolveBatchRequest(targets, map, {})),
      std::make_shared<const ObstacleMap>(map),
      [&answer](grpc::Status status, const v1::SolveBatchResponse&, const CallRecovery& recovery) {
        answer.set_value({std::move(status), recovery});
      });
  return answer.get_future().get();
}

TEST_F(MapRecoveryTest, PrebuiltRequestUploadsOnMapNotFoundThenSucceeds) {
  Start(MapNotFoundSayingManipulator(), /*times=*/1);
  const Recovered r = SolvePrebuilt(*client_, Map());
  EXPECT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(r.recovery.map_uploads, 1);
  EXPECT_FALSE(r.recovery.map_inline);
  EXPECT_EQ(r.recovery.retries, 0);
  EXPECT_EQ(service_->puts.load(), 1);
  EXPECT_EQ(service_->by_id.load(), 2);  // before and after the upload
  EXPECT_EQ(service_->inline_grid.load(), 0);
  // The next call finds the map: no recovery.
  const Recovered next = SolveBatchPrebuilt(*client_, Map());
  EXPECT_TRUE(next.status.ok());
  EXPECT_FALSE(next.recovery.any());
  EXPECT_EQ(service_->puts.load(), 1);
}

TEST_F(MapRecoveryTest, PrebuiltRequestFallsBackInlineAndKeepsTheCallersRequest) {
  Start(MapNotFoundSayingManipulator(), /*times=*/2);
  const ObstacleMap map = Map();
  const auto request =
      std::make_shared<const v1::SolveRequest>(MakeSolveRequest(Pose2(1.0, 0.0, 0.0), map, {}));
  std::promise<Recovered> answer;
  client_->SolveAsync(
      request, std::make_shared<const ObstacleMap>(map),
      [&answer](grpc::Status status, const v1::SolveResponse&, const CallRecovery& recovery) {
        answer.set_value({std::move(status), recovery});
      });
  const Recovered r = answer.get_future().get();
  EXPECT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(r.recovery.map_uploads, 1);
  EXPECT_TRUE(r.recovery.map_inline);
  EXPECT_EQ(service_->inline_grid.load(), 1);
  // The shared request still goes by id (the inline grid went in a copy).
  EXPECT_EQ(request->obstacles_case(), v1::SolveRequest::kMapId);
}

TEST_F(MapRecoveryTest, PrebuiltRequestRetriesUnavailableWithinItsDeadline) {
  Start(grpc::Status(grpc::StatusCode::UNAVAILABLE, "restarting"), /*times=*/3,
        /*retry_until_deadline=*/true);
  const Recovered r = SolvePrebuilt(*client_, Map());
  EXPECT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(r.recovery.retries, 3);
  EXPECT_EQ(r.recovery.map_uploads, 0);
  EXPECT_EQ(service_->by_id.load(), 4);
}

TEST_F(MapRecoveryTest, PrebuiltRequestWithManipulatorNotFoundIsFinal) {
  Start(ManipulatorNotFoundSayingMap());
  const Recovered r = SolvePrebuilt(*client_, Map());
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_FALSE(r.recovery.any());
  EXPECT_EQ(service_->puts.load(), 0);
}

}  // namespace
}  // namespace densik

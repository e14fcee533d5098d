// The machine-readable reasons of the server's errors travel in the status details: a
// google.rpc.Status with an ErrorInfo (domain densik.v1), and for a bad field a BadRequest
// naming its path, next to the same human-readable message as before.
#include "densik/wire/error_reason.h"
#include "test_support.h"

namespace densik::test {
namespace {

using wire::ErrorReason;

class ErrorDetailsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server::ServerConfig config = TestConfig();
    config.limits.max_batch = 5;
    config.metrics_listen = "";
    server_ = StartServer(config).release();
  }
  static void TearDownTestSuite() { delete server_; }
  void SetUp() override { stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())); }

  static v1::SolveRequest ValidRequest() {
    v1::SolveRequest request;
    request.mutable_target()->set_x(8.0);
    request.mutable_target()->set_y(4.0);
    return request;
  }
  grpc::Status Solve(const v1::SolveRequest& request) {
    v1::SolveResponse response;
    return stub_->Solve(Context().get(), request, &response);
  }

  static server::Server* server_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* ErrorDetailsTest::server_ = nullptr;

TEST_F(ErrorDetailsTest, UnknownMapIdIsMapNotFound) {
  v1::SolveRequest request = ValidRequest();
  const std::string id(64, 'a');
  request.set_map_id(id);
  const grpc::Status s = Solve(request);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  const wire::ErrorDetails details = wire::ParseErrorDetails(s);
  EXPECT_EQ(details.reason, ErrorReason::kMapNotFound);
  EXPECT_EQ(details.reason_name, "MAP_NOT_FOUND");
  EXPECT_EQ(details.domain, "densik.v1");
  EXPECT_EQ(details.metadata.at("map_id"), id);
  EXPECT_TRUE(details.field_violations.empty());
  EXPECT_TRUE(s.error_message().starts_with("map_id: this server holds no map"))
      << s.error_message();
}

TEST_F(ErrorDetailsTest, UnknownManipulatorIsManipulatorNotFound) {
  v1::SolveRequest request = ValidRequest();
  request.set_manipulator("paper-99");
  const grpc::Status s = Solve(request);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  const wire::ErrorDetails details = wire::ParseErrorDetails(s);
  EXPECT_EQ(details.reason, ErrorReason::kManipulatorNotFound);
  EXPECT_EQ(details.metadata.at("manipulator"), "paper-99");

  v1::GetManipulatorRequest get;
  get.set_name("paper-99");
  v1::Manipulator manipulator;
  const grpc::Status g = stub_->GetManipulator(Context().get(), get, &manipulator);
  EXPECT_EQ(wire::ReasonOf(g), ErrorReason::kManipulatorNotFound);
}

TEST_F(ErrorDetailsTest, BadFieldNamesItsPath) {
  v1::SolveBatchRequest batch;
  for (int k = 0; k < 3; ++k) {
    v1::Pose2D* target = batch.add_targets();
    target->set_x(8.0);
    target->set_y(4.0);
  }
  batch.mutable_targets(2)->set_theta(std::numeric_limits<double>::quiet_NaN());
  v1::SolveBatchResponse response;
  const grpc::Status s = stub_->SolveBatch(Context().get(), batch, &response);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const wire::ErrorDetails details = wire::ParseErrorDetails(s);
  EXPECT_EQ(details.reason, ErrorReason::kInvalidField);
  ASSERT_EQ(details.field_violations.size(), 1u);
  EXPECT_EQ(details.field_violations[0].field, "targets[2].theta");
  EXPECT_EQ(details.field_violations[0].description, "must be finite, got nan");
  EXPECT_EQ(s.error_message(), "targets[2].theta: must be finite, got nan");

  v1::SolveRequest request = ValidRequest();
  request.mutable_options()->set_beam_width(0);
  const wire::ErrorDetails beam = wire::ParseErrorDetails(Solve(request));
  EXPECT_EQ(beam.reason, ErrorReason::kInvalidField);
  ASSERT_EQ(beam.field_violations.size(), 1u);
  EXPECT_EQ(beam.field_violations[0].field, "options.beam_width");
}

TEST_F(ErrorDetailsTest, BatchOverTheLimitIsLimitExceeded) {
  v1::SolveBatchRequest batch;
  for (int k = 0; k < 6; ++k) {
    v1::Pose2D* target = batch.add_targets();
    target->set_x(8.0);
    target->set_y(4.0);
  }
  v1::SolveBatchResponse response;
  const grpc::Status s = stub_->SolveBatch(Context().get(), batch, &response);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  const wire::ErrorDetails details = wire::ParseErrorDetails(s);
  EXPECT_EQ(details.reason, ErrorReason::kLimitExceeded);
  EXPECT_EQ(details.metadata.at("limit"), "5");
  ASSERT_EQ(details.field_violations.size(), 1u);
  EXPECT_EQ(details.field_violations[0].field, "targets");
  EXPECT_NE(s.error_message().find("--max-batch"), std::string::npos) << s.error_message();
}

TEST_F(ErrorDetailsTest, SuccessCarriesNoDetails) {
  const grpc::Status s = Solve(ValidRequest());
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_TRUE(s.error_details().empty());
  EXPECT_EQ(wire::ReasonOf(s), ErrorReason::kUnspecified);
}

}  // namespace
}  // namespace densik::test

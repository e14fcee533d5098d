#include "health.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

namespace densik::server {
namespace {

using grpc::health::v1::Health;
using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

// The health service alone on a loopback port, with a stub to it.
class HealthServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&health_);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    ASSERT_GT(port, 0);
    stub_ = Health::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                                grpc::InsecureChannelCredentials()));
  }
  void TearDown() override {
    health_.Shutdown();
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(10));
  }

  static std::unique_ptr<grpc::ClientContext> Context() {
    auto context = std::make_unique<grpc::ClientContext>();
    context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    return context;
  }
  // The status Check answers for a service, or UNKNOWN with the call's status in *call.
  HealthCheckResponse::ServingStatus Check(const std::string& service,
                                           grpc::Status* call = nullptr) {
    HealthCheckRequest request;
    request.set_service(service);
    HealthCheckResponse response;
    const grpc::Status status = stub_->Check(Context().get(), request, &response);
    if (call != nullptr) *call = status;
    return status.ok() ? response.status() : HealthCheckResponse::UNKNOWN;
  }

  // A Watch call on a service; the context must outlive the reader.
  struct WatchCall {
    std::unique_ptr<grpc::ClientContext> context;
    std::unique_ptr<grpc::ClientReader<HealthCheckResponse>> reader;
  };
  WatchCall StartWatch(const std::string& service) {
    HealthCheckRequest request;
    request.set_service(service);
    WatchCall call{Context(), nullptr};
    call.reader = stub_->Watch(call.context.get(), request);
    return call;
  }

  HealthService health_{{"densik.v1.InverseKinematics"}};
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<Health::Stub> stub_;
};

TEST_F(HealthServiceTest, EveryServiceStartsNotServingAndFollowsSetServing) {
  EXPECT_EQ(Check(""), HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(Check("densik.v1.InverseKinematics"), HealthCheckResponse::NOT_SERVING);
  health_.SetServing(true);
  EXPECT_EQ(Check(""), HealthCheckResponse::SERVING);
  EXPECT_EQ(Check("densik.v1.InverseKinematics"), HealthCheckResponse::SERVING);
  health_.SetServing(false);
  EXPECT_EQ(Check(""), HealthCheckResponse::NOT_SERVING);
}

TEST_F(HealthServiceTest, AnUnknownServiceIsNotFound) {
  grpc::Status call;
  Check("no.such.Service", &call);
  EXPECT_EQ(call.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(call.error_message().find("no.such.Service"), std::string::npos);
}

TEST_F(HealthServiceTest, ShutdownIsNotServingForGood) {
  health_.SetServing(true);
  health_.Shutdown();
  EXPECT_EQ(Check(""), HealthCheckResponse::NOT_SERVING);
  health_.SetServing(true);  // ignored
  EXPECT_EQ(Check("densik.v1.InverseKinematics"), HealthCheckResponse::NOT_SERVING);
}

TEST_F(HealthServiceTest, AWatchSeesEachChangeAndEndsAtShutdown) {
  const WatchCall call = StartWatch("densik.v1.InverseKinematics");
  grpc::ClientReader<HealthCheckResponse>* watch = call.reader.get();
  HealthCheckResponse update;
  ASSERT_TRUE(watch->Read(&update));
  EXPECT_EQ(update.status(), HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(health_.active_watches(), 1u);
  health_.SetServing(true);
  ASSERT_TRUE(watch->Read(&update));
  EXPECT_EQ(update.status(), HealthCheckResponse::SERVING);
  health_.Shutdown();
  ASSERT_TRUE(watch->Read(&update));
  EXPECT_EQ(update.status(), HealthCheckResponse::NOT_SERVING);
  EXPECT_FALSE(watch->Read(&update));
  EXPECT_TRUE(watch->Finish().ok());
  // The watch is gone from the service once its stream is done (a drain waits for that).
  for (int k = 0; k < 1000 && health_.active_watches() > 0; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(health_.active_watches(), 0u);
}

TEST_F(HealthServiceTest, AWatchOfAnUnknownServiceSaysSo) {
  const WatchCall call = StartWatch("no.such.Service");
  grpc::ClientReader<HealthCheckResponse>* watch = call.reader.get();
  HealthCheckResponse update;
  ASSERT_TRUE(watch->Read(&update));
  EXPECT_EQ(update.status(), HealthCheckResponse::SERVICE_UNKNOWN);
  call.context->TryCancel();
  while (watch->Read(&update)) {
  }
  EXPECT_EQ(watch->Finish().error_code(), grpc::StatusCode::CANCELLED);
}

}  // namespace
}  // namespace densik::server

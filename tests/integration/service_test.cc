// Every RPC of densik.v1.InverseKinematics against one in-process server, with answers checked
// independently and against the core solver in-process; health, reflection and metrics.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/support/byte_buffer.h>

#include <set>
#include <thread>

#include "../common/metrics_text.h"
#include "metrics.h"
#include "service.h"
#include "test_support.h"

namespace densik::test {
namespace {

class ServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = StartServer().release();
    reference_ = new Reference();
    map_ = new OccupancyGrid(BenchMap(0));
    targets_ = new std::vector<Pose2>(BenchTargets());
  }
  static void TearDownTestSuite() {
    delete server_;
    delete reference_;
    delete map_;
    delete targets_;
  }
  void SetUp() override {
    channel_ = Connect(server_->port());
    stub_ = v1::InverseKinematics::NewStub(channel_);
  }

  // Registers the bench map and returns its id.
  std::string PutMap(const OccupancyGrid& grid) {
    v1::PutObstacleMapRequest request;
    *request.mutable_grid() = ToWire(grid);
    v1::PutObstacleMapResponse response;
    const grpc::Status s = stub_->PutObstacleMap(Context().get(), request, &response);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return response.map_id();
  }

  v1::SolveResponse Solve(const v1::SolveRequest& request) {
    v1::SolveResponse response;
    const grpc::Status s = stub_->Solve(Context().get(), request, &response);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return response;
  }

  static server::Server* server_;
  static Reference* reference_;
  static OccupancyGrid* map_;
  static std::vector<Pose2>* targets_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* ServiceTest::server_ = nullptr;
Reference* ServiceTest::reference_ = nullptr;
OccupancyGrid* ServiceTest::map_ = nullptr;
std::vector<Pose2>* ServiceTest::targets_ = nullptr;

TEST_F(ServiceTest, Ping) {
  v1::PingResponse response;
  EXPECT_TRUE(stub_->Ping(Context().get(), v1::PingRequest(), &response).ok());
}

TEST_F(ServiceTest, ListAndGetManipulator) {
  v1::ListManipulatorsResponse list;
  ASSERT_TRUE(stub_->ListManipulators(Context().get(), {}, &list).ok());
  ASSERT_EQ(list.manipulators_size(), 1);
  const v1::Manipulator& m = list.manipulators(0);
  EXPECT_EQ(m.name(), "paper-17");
  EXPECT_TRUE(m.is_default());
  EXPECT_EQ(m.modules_size(), 17);
  EXPECT_DOUBLE_EQ(m.reach(), 17.0);
  EXPECT_DOUBLE_EQ(m.density_grid().cell_size(), 0.1);
  EXPECT_EQ(m.density_grid().orientation_bins(), 60);
  EXPECT_GT(m.density_bytes(), 1u << 20);

  for (const std::string name : {"", "paper-17"}) {
    v1::GetManipulatorRequest request;
    request.set_name(name);
    v1::Manipulator got;
    ASSERT_TRUE(stub_->GetManipulator(Context().get(), request, &got).ok());
    EXPECT_EQ(got.SerializeAsString(), m.SerializeAsString());
  }
  // The states are the paper's: rotate by (s - 2) * 18 degrees, then one unit along x.
  for (const v1::Module& module : m.modules()) {
    ASSERT_EQ(module.states_size(), 5);
    for (int s = 0; s < 5; ++s) {
      const double angle = (s - 2) * 18.0 * std::numbers::pi / 180.0;
      const v1::ModuleState& state = module.states(s);
      EXPECT_NEAR(state.transform().x(), std::cos(angle), 1e-12);
      EXPECT_NEAR(state.transform().y(), std::sin(angle), 1e-12);
      EXPECT_NEAR(state.transform().theta(), angle, 1e-12);
      ASSERT_GE(state.body_size(), 2);
    }
  }
}

TEST_F(ServiceTest, SolveInFreeSpaceEqualsCoreAndChecksOut) {
  for (size_t k = 0; k < targets_->size(); k += 97) {
    const Pose2& target = (*targets_)[k];
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(target);
    const v1::SolveResponse r = Solve(request);
    ExpectConsistent(r, target, nullptr);
    ExpectSameAsCore(r, reference_->solver.Solve(target));
  }
}

TEST_F(ServiceTest, InlineGridAndMapIdGiveIdenticalAnswersEqualToCore) {
  const std::string id = PutMap(*map_);
  const ObstacleField field(reference_->arm, *map_);
  int converged = 0, checked = 0;
  for (size_t k = 0; k < targets_->size(); k += 41) {
    const Pose2& target = (*targets_)[k];
    v1::SolveRequest inline_request;
    *inline_request.mutable_target() = ToWire(target);
    *inline_request.mutable_grid() = ToWire(*map_);
    v1::SolveRequest id_request;
    *id_request.mutable_target() = ToWire(target);
    id_request.set_map_id(id);
    const v1::SolveResponse a = Solve(inline_request);
    const v1::SolveResponse b = Solve(id_request);
    ASSERT_TRUE(SameAnswer(a, b)) << "target " << k;
    ExpectConsistent(b, target, map_);
    ExpectSameAsCore(b, reference_->solver.Solve(target, &field));
    converged += b.converged();
    ++checked;
  }
  // Some targets are out of reach or inside obstacles; the core tests hold the quality bars.
  EXPECT_GT(converged, checked / 4);
}

TEST_F(ServiceTest, OptionsReachTheSolver) {
  const std::string id = PutMap(*map_);
  const OccupancyGrid outside_occupied(map_->origin(), map_->resolution(), map_->width(),
                                       map_->height(), map_->cells(), true);
  const ObstacleField field(reference_->arm, *map_);
  const ObstacleField field_outside(reference_->arm, outside_occupied);
  const std::pair<v1::Avoidance, Avoidance> variants[] = {
      {v1::AVOIDANCE_NONE, Avoidance::kNone},
      {v1::AVOIDANCE_A, Avoidance::kA},
      {v1::AVOIDANCE_AB, Avoidance::kAB},
      {v1::AVOIDANCE_ABC, Avoidance::kABC},
      {v1::AVOIDANCE_UNSPECIFIED, Avoidance::kABC}};
  for (const auto& [wire, core] : variants) {
    for (double tolerance : {0.0, 0.1, 0.5}) {
      for (bool outside : {false, true}) {
        for (size_t k = 5; k < targets_->size(); k += 601) {
          const Pose2& target = (*targets_)[k];
          v1::SolveRequest request;
          *request.mutable_target() = ToWire(target);
          request.set_map_id(id);
          request.mutable_options()->set_avoidance(wire);
          request.mutable_options()->set_tolerance(tolerance);
          request.mutable_options()->set_outside_occupied(outside);
          SolveOptions options;
          options.avoidance = core;
          options.tolerance = tolerance;
          const v1::SolveResponse r = Solve(request);
          ExpectConsistent(r, target, outside ? &outside_occupied : map_, tolerance);
          ExpectSameAsCore(
              r, reference_->solver.Solve(target, outside ? &field_outside : &field, options));
        }
      }
    }
  }
}

TEST_F(ServiceTest, OutcomesCoverUnreachableCollisionAndConvergence) {
  const std::string id = PutMap(*map_);
  std::set<v1::Outcome> seen;
  v1::SolveRequest far;
  far.mutable_target()->set_x(30.0);
  far.set_map_id(id);
  EXPECT_EQ(Solve(far).outcome(), v1::OUTCOME_UNREACHABLE);
  for (size_t k = 0; k < targets_->size() && seen.size() < 3; k += 13) {
    v1::SolveRequest request;
    *request.mutable_target() = ToWire((*targets_)[k]);
    request.set_map_id(id);
    request.mutable_options()->set_avoidance(v1::AVOIDANCE_NONE);
    const v1::SolveResponse r = Solve(request);
    ExpectConsistent(r, (*targets_)[k], map_);
    seen.insert(r.outcome());
  }
  EXPECT_TRUE(seen.contains(v1::OUTCOME_CONVERGED));
  EXPECT_TRUE(seen.contains(v1::OUTCOME_COLLISION));
  EXPECT_TRUE(seen.contains(v1::OUTCOME_NOT_CONVERGED));
}

TEST_F(ServiceTest, PutObstacleMapIdIsContentBased) {
  v1::PutObstacleMapRequest request;
  *request.mutable_grid() = ToWire(*map_);
  v1::PutObstacleMapResponse first, second, relabeled, moved;
  ASSERT_TRUE(stub_->PutObstacleMap(Context().get(), request, &first).ok());
  ASSERT_TRUE(stub_->PutObstacleMap(Context().get(), request, &second).ok());
  EXPECT_EQ(first.map_id().size(), 64u);
  EXPECT_EQ(first.map_id().find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(second.map_id(), first.map_id());
  EXPECT_TRUE(second.already_present());
  EXPECT_EQ(first.bytes(), map_->cells().size());
  // Occupied is "non-zero": 255 instead of 1 is the same grid.
  std::string cells = request.grid().cells();
  for (char& c : cells) c = c != 0 ? static_cast<char>(255) : 0;
  request.mutable_grid()->set_cells(cells);
  ASSERT_TRUE(stub_->PutObstacleMap(Context().get(), request, &relabeled).ok());
  EXPECT_EQ(relabeled.map_id(), first.map_id());
  // Another origin is another map.
  request.mutable_grid()->mutable_origin()->set_x(map_->origin().x() + 0.1);
  ASSERT_TRUE(stub_->PutObstacleMap(Context().get(), request, &moved).ok());
  EXPECT_NE(moved.map_id(), first.map_id());
}

TEST_F(ServiceTest, SolveBatchEqualsOneSolvePerTarget) {
  const std::string id = PutMap(*map_);
  v1::SolveBatchRequest batch;
  batch.set_map_id(id);
  std::vector<Pose2> targets;
  for (size_t k = 3; k < targets_->size(); k += 29) targets.push_back((*targets_)[k]);
  for (const Pose2& t : targets) *batch.add_targets() = ToWire(t);
  v1::SolveBatchResponse response;
  const grpc::Status s = stub_->SolveBatch(Context().get(), batch, &response);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_EQ(response.results_size(), static_cast<int>(targets.size()));
  EXPECT_GT(response.wall_time_us(), 0.0);
  for (size_t k = 0; k < targets.size(); ++k) {
    v1::SolveRequest one;
    *one.mutable_target() = ToWire(targets[k]);
    one.set_map_id(id);
    ASSERT_TRUE(SameAnswer(response.results(static_cast<int>(k)), Solve(one))) << "target " << k;
  }
  // Inline grid batches give the same answers.
  batch.clear_map_id();
  *batch.mutable_grid() = ToWire(*map_);
  v1::SolveBatchResponse inline_response;
  ASSERT_TRUE(stub_->SolveBatch(Context().get(), batch, &inline_response).ok());
  ASSERT_EQ(inline_response.results_size(), response.results_size());
  for (int k = 0; k < response.results_size(); ++k) {
    ASSERT_TRUE(SameAnswer(inline_response.results(k), response.results(k)));
  }
}

// The bar of the issue: over the wire, the whole shared benchmark (five maps x 8,400 targets,
// ABC) gives exactly the in-process answers.
TEST_F(ServiceTest, WholeBenchmarkOverTheWireEqualsInProcess) {
  for (int m = 0; m < 5; ++m) {
    const OccupancyGrid grid = BenchMap(m);
    const ObstacleField field(reference_->arm, grid);
    v1::SolveBatchRequest batch;
    batch.set_map_id(PutMap(grid));
    for (const Pose2& t : *targets_) *batch.add_targets() = ToWire(t);
    v1::SolveBatchResponse response;
    const grpc::Status s = stub_->SolveBatch(Context(120).get(), batch, &response);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ASSERT_EQ(response.results_size(), static_cast<int>(targets_->size()));
    for (size_t k = 0; k < targets_->size(); ++k) {
      ExpectSameAsCore(response.results(static_cast<int>(k)),
                       reference_->solver.Solve((*targets_)[k], &field));
    }
  }
}

TEST_F(ServiceTest, SolveStreamAnswersInOrder) {
  const std::string id = PutMap(*map_);
  auto context = Context();
  auto stream = stub_->SolveStream(context.get());
  std::vector<Pose2> targets;
  for (size_t k = 1; k < targets_->size(); k += 83) targets.push_back((*targets_)[k]);
  // A writer thread keeps requests flowing while responses are read, like a controller.
  std::thread writer([&] {
    for (size_t k = 0; k < targets.size(); ++k) {
      v1::SolveRequest request;
      *request.mutable_target() = ToWire(targets[k]);
      if (k % 2 == 0) {
        request.set_map_id(id);
      } else {
        *request.mutable_grid() = ToWire(*map_);
      }
      if (!stream->Write(request)) break;
    }
    stream->WritesDone();
  });
  const ObstacleField field(reference_->arm, *map_);
  size_t received = 0;
  v1::SolveResponse response;
  while (received < targets.size() + 1 && stream->Read(&response)) {
    ASSERT_LT(received, targets.size());
    ExpectSameAsCore(response, reference_->solver.Solve(targets[received], &field));
    ++received;
  }
  writer.join();
  const grpc::Status s = stream->Finish();
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(received, targets.size());
}

TEST_F(ServiceTest, HealthIsServing) {
  auto health = grpc::health::v1::Health::NewStub(channel_);
  grpc::Status status;
  EXPECT_EQ(HealthStatus(*health, "", &status), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_TRUE(status.ok());
  EXPECT_EQ(HealthStatus(*health, server::kServiceName, &status),
            grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_TRUE(status.ok());
  HealthStatus(*health, "no.such.Service", &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
}

// grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo with list_services, through a
// generic stream of bytes; the messages are built from the descriptors that gRPC's reflection
// library registers (its generated headers are not installed).
TEST_F(ServiceTest, ReflectionListsTheService) {
  using google::protobuf::DescriptorPool;
  using google::protobuf::DynamicMessageFactory;
  const DescriptorPool* pool = DescriptorPool::generated_pool();
  const auto* request_type =
      pool->FindMessageTypeByName("grpc.reflection.v1alpha.ServerReflectionRequest");
  const auto* response_type =
      pool->FindMessageTypeByName("grpc.reflection.v1alpha.ServerReflectionResponse");
  ASSERT_NE(request_type, nullptr);
  ASSERT_NE(response_type, nullptr);
  DynamicMessageFactory factory(pool);
  std::unique_ptr<google::protobuf::Message> request(factory.GetPrototype(request_type)->New());
  request->GetReflection()->SetString(request.get(), request_type->FindFieldByName("list_services"),
                                      "*");
  const std::string bytes = request->SerializeAsString();

  grpc::GenericStub generic(channel_);
  grpc::CompletionQueue cq;
  auto context = Context(10);
  auto call = generic.PrepareCall(
      context.get(), "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  auto wait = [&](void* tag) {
    void* got = nullptr;
    bool ok = false;
    EXPECT_EQ(cq.AsyncNext(&got, &ok, std::chrono::system_clock::now() + std::chrono::seconds(10)),
              grpc::CompletionQueue::GOT_EVENT);
    EXPECT_EQ(got, tag);
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(wait(reinterpret_cast<void*>(1)));
  grpc::Slice slice(bytes);
  grpc::ByteBuffer out(&slice, 1);
  call->Write(out, reinterpret_cast<void*>(2));
  ASSERT_TRUE(wait(reinterpret_cast<void*>(2)));
  grpc::ByteBuffer in;
  call->Read(&in, reinterpret_cast<void*>(3));
  ASSERT_TRUE(wait(reinterpret_cast<void*>(3)));
  call->WritesDone(reinterpret_cast<void*>(4));
  wait(reinterpret_cast<void*>(4));
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  wait(reinterpret_cast<void*>(5));
  EXPECT_TRUE(status.ok()) << status.error_message();
  cq.Shutdown();
  void* tag;
  bool ok;
  while (cq.Next(&tag, &ok)) {
  }

  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(in.Dump(&slices).ok());
  std::string received;
  for (const grpc::Slice& s : slices)
    received.append(reinterpret_cast<const char*>(s.begin()), s.size());
  std::unique_ptr<google::protobuf::Message> response(factory.GetPrototype(response_type)->New());
  ASSERT_TRUE(response->ParseFromString(received));
  const auto* list_field = response_type->FindFieldByName("list_services_response");
  const auto& list = response->GetReflection()->GetMessage(*response, list_field);
  const auto* service_field = list.GetDescriptor()->FindFieldByName("service");
  std::set<std::string> names;
  for (int k = 0; k < list.GetReflection()->FieldSize(list, service_field); ++k) {
    const auto& service = list.GetReflection()->GetRepeatedMessage(list, service_field, k);
    names.insert(service.GetReflection()->GetString(
        service, service.GetDescriptor()->FindFieldByName("name")));
  }
  EXPECT_TRUE(names.contains("densik.v1.InverseKinematics"));
  EXPECT_TRUE(names.contains("grpc.health.v1.Health"));
}

// Minimal HTTP GET on 127.0.0.1, bounded by a receive timeout.
std::string HttpGet(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval timeout{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string body;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0) {
    const std::string request =
        "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    if (::send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size())) {
      char buffer[65536];
      for (int reads = 0; reads < 10000; ++reads) {
        const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
        if (n <= 0) break;
        body.append(buffer, static_cast<size_t>(n));
      }
    }
  }
  ::close(fd);
  return body;
}

TEST_F(ServiceTest, MetricsAreExposed) {
  v1::PingResponse pong;
  ASSERT_TRUE(stub_->Ping(Context().get(), {}, &pong).ok());
  v1::SolveRequest bad;
  bad.mutable_target()->set_x(std::nan(""));
  v1::SolveResponse ignored;
  ASSERT_FALSE(stub_->Solve(Context().get(), bad, &ignored).ok());
  v1::SolveRequest good;
  good.mutable_target()->set_x(8.0);
  Solve(good);

  ASSERT_GT(server_->metrics_port(), 0);
  const std::string text = HttpGet(server_->metrics_port(), "/metrics");
  EXPECT_NE(text.find("200 OK"), std::string::npos);
  for (const char* expected :
       {"densik_requests_total{code=\"OK\",method=\"Ping\"}",
        "densik_requests_total{code=\"INVALID_ARGUMENT\",method=\"Solve\"}",
        "densik_request_duration_seconds_bucket{method=\"Solve\",le=\"+Inf\"}",
        "densik_request_duration_seconds_count{method=\"Solve\"}",
        "densik_solves_total{outcome=\"converged\"}",
        "densik_density_bytes{manipulator=\"paper-17\"}", "densik_maps_cached ",
        "densik_map_cache_bytes ", "densik_serving 1", "densik_inflight_calls ",
        "densik_build_info{", "version=\"0.1.0\"}"}) {
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  }
}

// The service counts each call under its method and code from a slot looked up once: counts
// accumulate on the family's child, codes land under their names, and a code outside gRPC's
// range counts as UNKNOWN (as its name reads in the log). 20 is such a code and still a value
// of the enumeration (its range is 0..31), which 99 would not be.
TEST(ServiceMetricsTest, CountsCallsByMethodAndCode) {
  prometheus::Registry registry;
  server::ServiceMetrics metrics(registry);
  const auto now = std::chrono::steady_clock::now();
  const std::string peer = "ipv4:127.0.0.1:1";
  for (int k = 0; k < 3; ++k)
    metrics.Record(server::ServiceMetrics::kPing, grpc::Status::OK, now, peer);
  metrics.Record(server::ServiceMetrics::kSolve,
                 grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "target: bad"), now, peer);
  metrics.Record(server::ServiceMetrics::kSolve, grpc::Status(grpc::StatusCode(20), "odd"), now,
                 peer);
  metrics.Record(server::ServiceMetrics::kSolve, grpc::Status(grpc::StatusCode::UNKNOWN, "x"), now,
                 peer);
  const std::string text = server::TextExposition(registry);
  EXPECT_EQ(densik::testing::RequestCount(text, "Ping", "OK"), 3u) << text;
  EXPECT_EQ(densik::testing::RequestCount(text, "Solve", "INVALID_ARGUMENT"), 1u) << text;
  EXPECT_EQ(densik::testing::RequestCount(text, "Solve", "UNKNOWN"), 2u) << text;
  EXPECT_EQ(densik::testing::RequestCount(text, "Solve", "OK"), 0u) << text;
  EXPECT_NE(text.find("densik_request_duration_seconds_count{method=\"Solve\"} 3"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace densik::test

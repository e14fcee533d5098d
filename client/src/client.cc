#include "densik/client.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <functional>
#include <thread>
#include <utility>

#include "call_retry.h"
#include "densik/map_recovery.h"
#include "densik/wire/solve_request.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "outstanding_calls.h"

namespace densik {

using detail::CallUntilDeadline;

namespace {

// A blocking call that sends a map by id, recovering as MapRecovery says. `call(request,
// response)` makes one blocking RPC (with its own retries); `upload()` uploads the map.
template <typename Request, typename Response, typename Call>
grpc::Status CallWithMap(const ObstacleMap& map, Request& request, Response* response,
                         bool* map_uploaded, Call call, std::function<grpc::Status()> upload) {
  MapRecovery recovery(map);
  for (;;) {
    response->Clear();
    grpc::Status status = call(request, response);
    MapRecovery::Step step = recovery.AfterAttempt(status);
    if (step == MapRecovery::Step::kUpload) step = recovery.AfterUpload(upload());
    if (step == MapRecovery::Step::kSendInline) {
      wire::FillObstacles(map.WithTransfer(MapTransfer::kInline), &request);
    }
    if (step == MapRecovery::Step::kFinish) {
      *map_uploaded = recovery.engaged();
      return status;
    }
  }
}

}  // namespace

struct Client::HealthStub {
  explicit HealthStub(const std::shared_ptr<grpc::Channel>& channel)
      : stub(grpc::health::v1::Health::NewStub(channel)) {}
  std::unique_ptr<grpc::health::v1::Health::Stub> stub;
};

Client::Client(const std::string& target, ClientOptions options)
    : Client(MakeChannel(target, options), options) {
  // Same arguments, so the same (shared) connections, but a load balancer of its own: see
  // upload_stub_ in the header.
  upload_stub_ = v1::InverseKinematics::NewStub(MakeChannel(target, options_));
}

Client::Client(std::shared_ptr<grpc::Channel> channel, ClientOptions options)
    : options_(std::move(options)),
      channel_(std::move(channel)),
      stub_(v1::InverseKinematics::NewStub(channel_)),
      upload_stub_(v1::InverseKinematics::NewStub(channel_)),
      health_(std::make_unique<HealthStub>(channel_)),
      outstanding_(std::make_unique<detail::OutstandingCalls>()) {}

Client::~Client() { outstanding_->WaitForNone(); }

Deadline Client::Resolve(std::optional<Deadline> deadline) const {
  return deadline ? *deadline : std::chrono::system_clock::now() + options_.timeout;
}

std::unique_ptr<grpc::ClientContext> Client::NewContext(Deadline deadline) const {
  return detail::MakeContext(deadline, options_.wait_for_ready);
}

SolveResult Client::Solve(const Pose2& target, const ObstacleMap& map,
                          const SolveSettings& settings, std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::SolveRequest request = MakeSolveRequest(target, map, settings);
  v1::SolveResponse response;
  bool uploaded = false;
  grpc::Status status = CallWithMap(
      map, request, &response, &uploaded,
      [&](const v1::SolveRequest& r, v1::SolveResponse* out) {
        return CallUntilDeadline(options_.retry, d, [&] {
          out->Clear();
          auto context = NewContext(d);
          return stub_->Solve(context.get(), r, out);
        });
      },
      [&] { return Upload(*upload_stub_, map, d).status; });
  SolveResult result = ToSolveResult(std::move(status), response);
  result.map_uploaded = uploaded;
  return result;
}

SolveResult Client::Solve(const v1::SolveRequest& request, std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::SolveResponse response;
  grpc::Status status = CallUntilDeadline(options_.retry, d, [&] {
    response.Clear();
    auto context = NewContext(d);
    return stub_->Solve(context.get(), request, &response);
  });
  return ToSolveResult(std::move(status), response);
}

BatchResult Client::SolveBatch(std::span<const Pose2> targets, const ObstacleMap& map,
                               const SolveSettings& settings, std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::SolveBatchRequest request = MakeSolveBatchRequest(targets, map, settings);
  v1::SolveBatchResponse response;
  bool uploaded = false;
  grpc::Status status = CallWithMap(
      map, request, &response, &uploaded,
      [&](const v1::SolveBatchRequest& r, v1::SolveBatchResponse* out) {
        return CallUntilDeadline(options_.retry, d, [&] {
          out->Clear();
          auto context = NewContext(d);
          return stub_->SolveBatch(context.get(), r, out);
        });
      },
      [&] { return Upload(*upload_stub_, map, d).status; });
  BatchResult result = ToBatchResult(std::move(status), response);
  result.map_uploaded = uploaded;
  return result;
}

PathAnswer Client::SolvePath(std::span<const Pose2> waypoints, const ObstacleMap& map,
                             const SolveSettings& settings, std::optional<int> candidates,
                             std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::SolvePathRequest request = MakeSolvePathRequest(waypoints, map, settings, candidates);
  v1::SolvePathResponse response;
  bool uploaded = false;
  grpc::Status status = CallWithMap(
      map, request, &response, &uploaded,
      [&](const v1::SolvePathRequest& r, v1::SolvePathResponse* out) {
        return CallUntilDeadline(options_.retry, d, [&] {
          out->Clear();
          auto context = NewContext(d);
          return stub_->SolvePath(context.get(), r, out);
        });
      },
      [&] { return Upload(*upload_stub_, map, d).status; });
  PathAnswer result = ToPathAnswer(std::move(status), response);
  result.map_uploaded = uploaded;
  return result;
}

BatchResult Client::SolveBatch(const v1::SolveBatchRequest& request,
                               std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::SolveBatchResponse response;
  grpc::Status status = CallUntilDeadline(options_.retry, d, [&] {
    response.Clear();
    auto context = NewContext(d);
    return stub_->SolveBatch(context.get(), request, &response);
  });
  return ToBatchResult(std::move(status), response);
}

PutMapResult Client::PutObstacleMap(const ObstacleMap& map, std::optional<Deadline> deadline) {
  return Upload(*stub_, map, Resolve(deadline));
}

PutMapResult Client::Upload(v1::InverseKinematics::Stub& stub, const ObstacleMap& map,
                            Deadline deadline) const {
  PutMapResult result;
  if (map.free_space()) {
    result.status =
        grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "PutObstacleMap: free space is not a map");
    return result;
  }
  v1::PutObstacleMapRequest request;
  *request.mutable_grid() = map.grid();
  v1::PutObstacleMapResponse response;
  result.status = CallUntilDeadline(options_.retry, deadline, [&] {
    response.Clear();
    auto context = NewContext(deadline);
    return stub.PutObstacleMap(context.get(), request, &response);
  });
  result.map_id = response.map_id();
  result.already_present = response.already_present();
  result.bytes = response.bytes();
  return result;
}

PutMapResult Client::PutObstacleMap(const OccupancyGrid& grid, std::optional<Deadline> deadline) {
  return PutObstacleMap(ObstacleMap(grid), deadline);
}

ManipulatorResult Client::GetManipulator(const std::string& name,
                                         std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::GetManipulatorRequest request;
  request.set_name(name);
  ManipulatorResult result;
  result.status = CallUntilDeadline(options_.retry, d, [&] {
    result.manipulator.Clear();
    auto context = NewContext(d);
    return stub_->GetManipulator(context.get(), request, &result.manipulator);
  });
  return result;
}

ManipulatorListResult Client::ListManipulators(std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::ListManipulatorsResponse response;
  ManipulatorListResult result;
  result.status = CallUntilDeadline(options_.retry, d, [&] {
    response.Clear();
    auto context = NewContext(d);
    return stub_->ListManipulators(context.get(), {}, &response);
  });
  result.manipulators.assign(response.manipulators().begin(), response.manipulators().end());
  return result;
}

grpc::Status Client::Ping(std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  v1::PingResponse response;
  return CallUntilDeadline(options_.retry, d, [&] {
    auto context = NewContext(d);
    return stub_->Ping(context.get(), {}, &response);
  });
}

HealthResult Client::Health(const std::string& service, std::optional<Deadline> deadline) {
  const Deadline d = Resolve(deadline);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  HealthResult result;
  result.status = CallUntilDeadline(options_.retry, d, [&] {
    response.Clear();
    auto context = NewContext(d);
    return health_->stub->Check(context.get(), request, &response);
  });
  if (result.status.ok()) {
    result.serving = response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
    result.state = grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status());
  }
  return result;
}

bool Client::WaitUntilServing(Deadline deadline) {
  using namespace std::chrono_literals;
  for (;;) {
    const Deadline attempt = std::min(deadline, std::chrono::system_clock::now() + 1s);
    if (Health(kInverseKinematicsService, attempt).serving) return true;
    if (std::chrono::system_clock::now() + 50ms >= deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
}

std::unique_ptr<SolveSession> Client::OpenSession(const ObstacleMap& map,
                                                  const SolveSettings& settings,
                                                  std::optional<Deadline> deadline) {
  const Deadline d =
      deadline ? *deadline : std::chrono::system_clock::now() + options_.stream_timeout;
  return std::unique_ptr<SolveSession>(new SolveSession(*this, map, settings, d));
}

}  // namespace densik

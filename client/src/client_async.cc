// The asynchronous calls of densik::Client (gRPC's callback API).
#include <future>
#include <memory>
#include <utility>

#include "async_calls.h"
#include "densik/client.h"

namespace densik {

using detail::StartMapCall;
using detail::StartRetryingCall;

namespace {

std::shared_ptr<const ObstacleMap> SharedMap(std::shared_ptr<const ObstacleMap> map) {
  static const auto free_space = std::make_shared<const ObstacleMap>();
  return map ? std::move(map) : free_space;
}

void IssueSolve(v1::InverseKinematics::Stub::async_interface* async, grpc::ClientContext* context,
                const v1::SolveRequest* request, v1::SolveResponse* response,
                std::function<void(grpc::Status)> on_done) {
  async->Solve(context, request, response, std::move(on_done));
}

void IssueSolveBatch(v1::InverseKinematics::Stub::async_interface* async,
                     grpc::ClientContext* context, const v1::SolveBatchRequest* request,
                     v1::SolveBatchResponse* response, std::function<void(grpc::Status)> on_done) {
  async->SolveBatch(context, request, response, std::move(on_done));
}

using IssueSolveFn = decltype(&IssueSolve);
using IssueSolveBatchFn = decltype(&IssueSolveBatch);

}  // namespace

void Client::SolveAsync(const Pose2& target, const ObstacleMap& map, const SolveSettings& settings,
                        std::function<void(SolveResult)> done, std::optional<Deadline> deadline) {
  StartMapCall<v1::SolveRequest, v1::SolveResponse, IssueSolveFn>(
      *outstanding_, *stub_, *upload_stub_, options_, std::make_shared<const ObstacleMap>(map),
      Resolve(deadline),
      std::make_shared<const v1::SolveRequest>(MakeSolveRequest(target, map, settings)),
      &IssueSolve,
      [done = std::move(done)](grpc::Status status, v1::SolveResponse& response,
                               const CallRecovery& recovery) {
        SolveResult result = ToSolveResult(std::move(status), response);
        result.map_uploaded = recovery.map_uploads > 0 || recovery.map_inline;
        done(std::move(result));
      });
}

std::future<SolveResult> Client::SolveFuture(const Pose2& target, const ObstacleMap& map,
                                             const SolveSettings& settings,
                                             std::optional<Deadline> deadline) {
  auto promise = std::make_shared<std::promise<SolveResult>>();
  std::future<SolveResult> future = promise->get_future();
  SolveAsync(
      target, map, settings,
      [promise](SolveResult result) { promise->set_value(std::move(result)); }, deadline);
  return future;
}

void Client::SolveBatchAsync(std::span<const Pose2> targets, const ObstacleMap& map,
                             const SolveSettings& settings, std::function<void(BatchResult)> done,
                             std::optional<Deadline> deadline) {
  StartMapCall<v1::SolveBatchRequest, v1::SolveBatchResponse, IssueSolveBatchFn>(
      *outstanding_, *stub_, *upload_stub_, options_, std::make_shared<const ObstacleMap>(map),
      Resolve(deadline),
      std::make_shared<const v1::SolveBatchRequest>(MakeSolveBatchRequest(targets, map, settings)),
      &IssueSolveBatch,
      [done = std::move(done)](grpc::Status status, v1::SolveBatchResponse& response,
                               const CallRecovery& recovery) {
        BatchResult result = ToBatchResult(std::move(status), response);
        result.map_uploaded = recovery.map_uploads > 0 || recovery.map_inline;
        done(std::move(result));
      });
}

std::future<BatchResult> Client::SolveBatchFuture(std::span<const Pose2> targets,
                                                  const ObstacleMap& map,
                                                  const SolveSettings& settings,
                                                  std::optional<Deadline> deadline) {
  auto promise = std::make_shared<std::promise<BatchResult>>();
  std::future<BatchResult> future = promise->get_future();
  SolveBatchAsync(
      targets, map, settings,
      [promise](BatchResult result) { promise->set_value(std::move(result)); }, deadline);
  return future;
}

void Client::SolveAsync(std::shared_ptr<const v1::SolveRequest> request,
                        std::function<void(grpc::Status, const v1::SolveResponse&)> done,
                        std::optional<Deadline> deadline) {
  StartRetryingCall<v1::SolveRequest, v1::SolveResponse>(
      *outstanding_, options_, Resolve(deadline), std::move(request),
      [this](grpc::ClientContext* context, const v1::SolveRequest* r, v1::SolveResponse* out,
             std::function<void(grpc::Status)> on_done) {
        stub_->async()->Solve(context, r, out, std::move(on_done));
      },
      std::move(done));
}

void Client::SolveBatchAsync(std::shared_ptr<const v1::SolveBatchRequest> request,
                             std::function<void(grpc::Status, const v1::SolveBatchResponse&)> done,
                             std::optional<Deadline> deadline) {
  StartRetryingCall<v1::SolveBatchRequest, v1::SolveBatchResponse>(
      *outstanding_, options_, Resolve(deadline), std::move(request),
      [this](grpc::ClientContext* context, const v1::SolveBatchRequest* r,
             v1::SolveBatchResponse* out, std::function<void(grpc::Status)> on_done) {
        stub_->async()->SolveBatch(context, r, out, std::move(on_done));
      },
      std::move(done));
}

void Client::SolveAsync(std::shared_ptr<const v1::SolveRequest> request,
                        std::shared_ptr<const ObstacleMap> map,
                        RecoveredDone<v1::SolveResponse> done, std::optional<Deadline> deadline) {
  StartMapCall<v1::SolveRequest, v1::SolveResponse, IssueSolveFn>(
      *outstanding_, *stub_, *upload_stub_, options_, SharedMap(std::move(map)), Resolve(deadline),
      std::move(request), &IssueSolve,
      [done = std::move(done)](grpc::Status status, v1::SolveResponse& response,
                               const CallRecovery& recovery) {
        done(std::move(status), response, recovery);
      });
}

void Client::SolveBatchAsync(std::shared_ptr<const v1::SolveBatchRequest> request,
                             std::shared_ptr<const ObstacleMap> map,
                             RecoveredDone<v1::SolveBatchResponse> done,
                             std::optional<Deadline> deadline) {
  StartMapCall<v1::SolveBatchRequest, v1::SolveBatchResponse, IssueSolveBatchFn>(
      *outstanding_, *stub_, *upload_stub_, options_, SharedMap(std::move(map)), Resolve(deadline),
      std::move(request), &IssueSolveBatch,
      [done = std::move(done)](grpc::Status status, v1::SolveBatchResponse& response,
                               const CallRecovery& recovery) {
        done(std::move(status), response, recovery);
      });
}

void Client::PingAsync(std::function<void(grpc::Status)> done, std::optional<Deadline> deadline) {
  StartRetryingCall<v1::PingRequest, v1::PingResponse>(
      *outstanding_, options_, Resolve(deadline), std::make_shared<const v1::PingRequest>(),
      [this](grpc::ClientContext* context, const v1::PingRequest* r, v1::PingResponse* out,
             std::function<void(grpc::Status)> on_done) {
        stub_->async()->Ping(context, r, out, std::move(on_done));
      },
      [done = std::move(done)](grpc::Status status, const v1::PingResponse&) {
        done(std::move(status));
      });
}

std::future<grpc::Status> Client::PingFuture(std::optional<Deadline> deadline) {
  auto promise = std::make_shared<std::promise<grpc::Status>>();
  std::future<grpc::Status> future = promise->get_future();
  PingAsync([promise](grpc::Status status) { promise->set_value(std::move(status)); }, deadline);
  return future;
}

}  // namespace densik

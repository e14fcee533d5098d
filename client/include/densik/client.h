// densik::Client: the C++ client of densik-server (docs/DESIGN.md sections 1 and 3).
//
// One object over one gRPC channel. Every call has a deadline (a default from ClientOptions,
// or one given per call); calls that fail with UNAVAILABLE, or that a stopping server cancelled
// before handing them to the service (CANCELLED), are retried with exponential backoff
// by gRPC itself through the channel's service config (every densik RPC is idempotent). Maps
// go by content digest: the client computes the map_id locally and sends only the id; when a
// server does not hold the map (MAP_NOT_FOUND) the client uploads it once with PutObstacleMap
// and retries, and as a last resort sends the grid inline (MapRecovery), so that callers never
// manage ids and any replica can answer.
//
// To ride out a server restart (kill -9 and start again), set ClientOptions::wait_for_ready
// and RetryPolicy::until_deadline: calls then wait for the server to come back and serve, up
// to their deadline, instead of failing once gRPC's few attempts are spent.
//
// Thread-safe: one Client may be shared by any number of threads. Asynchronous callbacks run
// on gRPC's threads and must not block.
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <grpcpp/channel.h>
#include <grpcpp/support/status.h>

#include "densik/channel.h"
#include "densik/obstacle_map.h"
#include "densik/results.h"
#include "densik/se2.h"
#include "densik/solve_session.h"
#include "densik/v1/inverse_kinematics.grpc.pb.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "densik/wire/service_name.h"

namespace grpc {
class ClientContext;
}

namespace densik {

/// The service name of densik's API, as the health service knows it.
inline constexpr const char* kInverseKinematicsService = wire::kServiceName;

namespace detail {
class OutstandingCalls;
}

/// The client. See the file comment.
class Client {
 public:
  /// @param target a gRPC target (see MakeChannel).
  explicit Client(const std::string& target, ClientOptions options = {});
  /// Over an existing channel (its service config and credentials are the caller's: make it
  /// with CreateChannel for TLS; options.tls is not used).
  explicit Client(std::shared_ptr<grpc::Channel> channel, ClientOptions options = {});
  /// Waits until every asynchronous call this client started has finished: its callback has
  /// run and its state (context, retry alarm) is freed, so that none outlives the channel and
  /// stubs it uses. Not to be called from one of those callbacks.
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // ---- Synchronous calls -------------------------------------------------------------------

  /// Solves one query. With a map sent by id, a MAP_NOT_FOUND uploads it once and
  /// retries (then falls back to the inline grid, in case the retry reached another replica).
  SolveResult Solve(const Pose2& target, const ObstacleMap& map = {},
                    const SolveSettings& settings = {},
                    std::optional<Deadline> deadline = std::nullopt);
  /// Sends a proto request as it is (no map recovery: the client does not know the grid).
  SolveResult Solve(const v1::SolveRequest& request,
                    std::optional<Deadline> deadline = std::nullopt);

  /// Many targets against one map, solved on the server's cores; map recovery as Solve.
  BatchResult SolveBatch(std::span<const Pose2> targets, const ObstacleMap& map = {},
                         const SolveSettings& settings = {},
                         std::optional<Deadline> deadline = std::nullopt);
  BatchResult SolveBatch(const v1::SolveBatchRequest& request,
                         std::optional<Deadline> deadline = std::nullopt);

  /// A controller's path from settings.current_states (required) through the waypoints: the
  /// configurations with the fewest switches in all (SolvePath); map recovery as Solve.
  /// @param candidates configurations kept per waypoint (1 to 16); unset = the server's.
  PathAnswer SolvePath(std::span<const Pose2> waypoints, const ObstacleMap& map = {},
                       const SolveSettings& settings = {},
                       std::optional<int> candidates = std::nullopt,
                       std::optional<Deadline> deadline = std::nullopt);

  /// Registers a grid. @pre !map.free_space().
  PutMapResult PutObstacleMap(const ObstacleMap& map,
                              std::optional<Deadline> deadline = std::nullopt);
  PutMapResult PutObstacleMap(const OccupancyGrid& grid,
                              std::optional<Deadline> deadline = std::nullopt);

  /// @param name empty = the server's default manipulator.
  ManipulatorResult GetManipulator(const std::string& name = "",
                                   std::optional<Deadline> deadline = std::nullopt);
  ManipulatorListResult ListManipulators(std::optional<Deadline> deadline = std::nullopt);

  /// The RPC floor.
  grpc::Status Ping(std::optional<Deadline> deadline = std::nullopt);

  /// grpc.health.v1 Check for a service ("" = the whole server).
  HealthResult Health(const std::string& service = kInverseKinematicsService,
                      std::optional<Deadline> deadline = std::nullopt);
  /// Polls Health until SERVING or the deadline. @return whether the server serves.
  bool WaitUntilServing(Deadline deadline);

  // ---- Asynchronous calls (gRPC callback API) ---------------------------------------------
  // The callback runs exactly once, on a gRPC thread, possibly before the call returns; it must
  // not block. The arguments are copied: they need not outlive the call.

  void SolveAsync(const Pose2& target, const ObstacleMap& map, const SolveSettings& settings,
                  std::function<void(SolveResult)> done,
                  std::optional<Deadline> deadline = std::nullopt);
  std::future<SolveResult> SolveFuture(const Pose2& target, const ObstacleMap& map = {},
                                       const SolveSettings& settings = {},
                                       std::optional<Deadline> deadline = std::nullopt);
  void SolveBatchAsync(std::span<const Pose2> targets, const ObstacleMap& map,
                       const SolveSettings& settings, std::function<void(BatchResult)> done,
                       std::optional<Deadline> deadline = std::nullopt);
  std::future<BatchResult> SolveBatchFuture(std::span<const Pose2> targets,
                                            const ObstacleMap& map = {},
                                            const SolveSettings& settings = {},
                                            std::optional<Deadline> deadline = std::nullopt);
  /// Proto in, proto out: no conversion and no map recovery, for callers that keep their own
  /// messages and handle a missing map themselves. The request is shared, not copied.
  void SolveAsync(std::shared_ptr<const v1::SolveRequest> request,
                  std::function<void(grpc::Status, const v1::SolveResponse&)> done,
                  std::optional<Deadline> deadline = std::nullopt);
  void SolveBatchAsync(std::shared_ptr<const v1::SolveBatchRequest> request,
                       std::function<void(grpc::Status, const v1::SolveBatchResponse&)> done,
                       std::optional<Deadline> deadline = std::nullopt);
  /// Prebuilt requests that recover as SolveAsync(target, map, ...) does: the request as it
  /// is, and `map`, the obstacles it was built from, to upload on MAP_NOT_FOUND (then sent
  /// inline); UNAVAILABLE is retried as RetryPolicy says. For callers that send the same
  /// messages many times (densik-loadtest): request and map are shared, not copied. `done`
  /// also gets what the call did to recover. `map` null or free space: no map recovery.
  template <typename Response>
  using RecoveredDone = std::function<void(grpc::Status, const Response&, const CallRecovery&)>;
  void SolveAsync(std::shared_ptr<const v1::SolveRequest> request,
                  std::shared_ptr<const ObstacleMap> map, RecoveredDone<v1::SolveResponse> done,
                  std::optional<Deadline> deadline = std::nullopt);
  void SolveBatchAsync(std::shared_ptr<const v1::SolveBatchRequest> request,
                       std::shared_ptr<const ObstacleMap> map,
                       RecoveredDone<v1::SolveBatchResponse> done,
                       std::optional<Deadline> deadline = std::nullopt);
  void PingAsync(std::function<void(grpc::Status)> done,
                 std::optional<Deadline> deadline = std::nullopt);
  std::future<grpc::Status> PingFuture(std::optional<Deadline> deadline = std::nullopt);

  // ---- Streaming -----------------------------------------------------------------------------

  /// Opens a SolveStream session for continuous targets against one map. The session holds a
  /// reference to this client: destroy it before the client.
  /// @param deadline of the whole stream; unset = now + ClientOptions::stream_timeout.
  std::unique_ptr<SolveSession> OpenSession(const ObstacleMap& map = {},
                                            const SolveSettings& settings = {},
                                            std::optional<Deadline> deadline = std::nullopt);

  const ClientOptions& options() const { return options_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  v1::InverseKinematics::Stub& stub() { return *stub_; }

 private:
  friend class SolveSession;

  Deadline Resolve(std::optional<Deadline> deadline) const;
  std::unique_ptr<grpc::ClientContext> NewContext(Deadline deadline) const;
  PutMapResult Upload(v1::InverseKinematics::Stub& stub, const ObstacleMap& map,
                      Deadline deadline) const;

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
  // Uploads after a MAP_NOT_FOUND go through a second channel to the same target: its round_robin
  // turn is independent of the calls on the first, so that alternating MAP_NOT_FOUND -> upload ->
  // retry sequences cannot keep uploading to one replica and retrying on another.
  std::unique_ptr<v1::InverseKinematics::Stub> upload_stub_;
  struct HealthStub;
  std::unique_ptr<HealthStub> health_;
  // The asynchronous calls in flight; the destructor waits for none.
  std::unique_ptr<detail::OutstandingCalls> outstanding_;
};

}  // namespace densik

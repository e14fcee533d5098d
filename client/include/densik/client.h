// densik::Client: the C++ client of densik-server (DESIGN.md sections 1 and 5).
//
// One object over one gRPC channel. Every call has a deadline (a default from ClientOptions,
// or one given per call); calls that fail with UNAVAILABLE, or that a stopping server cancelled
// before handing them to the service (CANCELLED), are retried with exponential backoff
// by gRPC itself through the channel's service config (every densik RPC is idempotent). Maps
// go by content digest: the client computes the map_id locally and sends only the id; when a
// server does not hold the map (NOT_FOUND) the client uploads it once with PutObstacleMap and
// retries, and as a last resort sends the grid inline, so that callers never manage ids and any
// replica can answer.
//
// To ride out a server restart (kill -9 and start again), set ClientOptions::wait_for_ready
// and RetryPolicy::until_deadline: calls then wait for the server to come back and serve, up
// to their deadline, instead of failing once gRPC's few attempts are spent.
//
// Thread-safe: one Client may be shared by any number of threads. Asynchronous callbacks run
// on gRPC's threads and must not block.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <grpcpp/channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>
#include <grpcpp/support/status.h>

#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/v1/inverse_kinematics.grpc.pb.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace grpc {
class ClientContext;
}

namespace densik {

/// The service name of densik's API, as the health service knows it.
inline constexpr const char* kInverseKinematicsService = "densik.v1.InverseKinematics";

/// An absolute deadline. Every call takes one; unset means now + ClientOptions::timeout.
using Deadline = std::chrono::system_clock::time_point;

/// gRPC's retry policy for UNAVAILABLE and server-side CANCELLED (see gRFC A6; a call the
/// caller cancels itself is never retried). gRPC draws each backoff uniformly from
/// [0, current backoff] and caps attempts at 5.
struct RetryPolicy {
  int max_attempts = 5;  ///< Including the first; 1 disables retries.
  std::chrono::milliseconds initial_backoff{100};
  std::chrono::milliseconds max_backoff{2000};
  double backoff_multiplier = 2.0;
  /// Past gRPC's attempts, the client itself retries a call that still ends UNAVAILABLE (a
  /// server restarting, or listening but not SERVING yet) until the call's deadline, with the
  /// same exponential backoff (each wait drawn in [1/2, 1] of the current backoff). Every densik
  /// RPC is idempotent, so this never duplicates an effect. Off by default: a caller that
  /// would rather fail fast (and fail over itself) keeps gRPC's bounded attempts.
  bool until_deadline = false;
};

/// Transport security of a channel (TLS, or mutual TLS with a client certificate). The PEM
/// contents, not file names: TlsOptions::FromFiles reads them from files.
struct TlsOptions {
  bool enabled = false;  ///< false: plaintext (every other field is ignored).
  /// PEM CA certificate(s) that the server's certificate must chain to; empty: gRPC's default
  /// roots (GRPC_DEFAULT_SSL_ROOTS_FILE_PATH, else the system's).
  std::string root_certs;
  /// PEM client certificate chain and its private key, for servers that require client
  /// certificates (mTLS). Both or neither.
  std::string cert_chain;
  std::string private_key;
  /// The name checked against the server's certificate instead of the target's host
  /// (gRPC's ssl_target_name_override), e.g. when dialling an IP address the certificate does
  /// not name. Empty: the target's host.
  std::string server_name_override;

  /// TLS options from PEM files; an empty path leaves its field empty.
  /// @throws std::runtime_error naming the file when one cannot be read or is empty.
  static TlsOptions FromFiles(const std::string& root_certs_file,
                              const std::string& cert_chain_file = "",
                              const std::string& private_key_file = "",
                              std::string server_name_override = "");
};

/// The contents of a PEM file ("" for an empty path).
/// @throws std::runtime_error naming the file when it cannot be read or is empty.
std::string ReadPemFile(const std::string& path);

/// The channel credentials of `tls`: grpc::SslCredentials when enabled, else insecure.
/// @throws std::invalid_argument when only one of cert_chain and private_key is set.
std::shared_ptr<grpc::ChannelCredentials> MakeChannelCredentials(const TlsOptions& tls);

/// Creates a channel with the credentials of `tls` (and its server-name override added to
/// `args`). Every densik tool makes its channels through this or MakeChannel.
std::shared_ptr<grpc::Channel> CreateChannel(const std::string& target, const TlsOptions& tls,
                                             grpc::ChannelArguments args = {});

/// Options of a Client and its channel.
struct ClientOptions {
  /// Deadline of a unary call made without one: now + timeout.
  std::chrono::milliseconds timeout{5000};
  /// Deadline of a SolveStream session (the whole stream) opened without one.
  std::chrono::milliseconds stream_timeout{std::chrono::hours(1)};
  /// "round_robin" spreads calls over every address the target resolves to; "pick_first"
  /// sticks to one.
  std::string load_balancing = "round_robin";
  RetryPolicy retry;
  /// Largest message sent or received (a big SolveBatch answer or an inline grid).
  int max_message_bytes = 64 << 20;
  /// Reconnection backoff after a lost connection: low, so that a restarted server is found
  /// again within the retry window.
  std::chrono::milliseconds min_reconnect_backoff{100};
  std::chrono::milliseconds max_reconnect_backoff{1000};
  /// How long one connection attempt (TCP connect, TLS handshake, HTTP/2 settings) may take
  /// before gRPC abandons it: its MIN_CONNECT_TIMEOUT, which the channel argument
  /// GRPC_ARG_MIN_RECONNECT_BACKOFF_MS sets. Kept apart from the backoff above: at 100 ms a TLS
  /// handshake on a busy machine or a distant network did not fit, and every attempt failed.
  std::chrono::milliseconds connect_timeout{5000};
  /// Plaintext by default; see TlsOptions.
  TlsOptions tls;
  /// gRPC's wait_for_ready on every call and stream: while the channel cannot connect (the
  /// server down or restarting), calls wait for it until their deadline instead of failing at
  /// once with UNAVAILABLE. Off by default (fail fast).
  bool wait_for_ready = false;
  /// Whether the channel's connections are its own. By default gRPC shares one connection per
  /// server address among every channel of a process that has the same options, so two Clients
  /// of one target send over one TCP connection; with this set, each Client connects on its
  /// own (what several controllers in one process, or a load generator standing for them, do).
  bool own_connections = false;
};

/// The service config JSON a Client installs on its channel: loadBalancingConfig from
/// `options.load_balancing` and a retryPolicy on UNAVAILABLE and CANCELLED for every densik
/// method (all are idempotent).
std::string ServiceConfigJson(const ClientOptions& options);

/// Opens a channel with the service config and channel arguments of `options`.
/// @param target a gRPC target: "HOST:PORT", "dns:///host:port",
///        "ipv4:127.0.0.1:5001,127.0.0.1:5002", "ipv6:[::1]:5001", "unix:/path".
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ClientOptions& options = {});

/// Options of a solve, sent with each request. Defaults are the server's.
struct SolveSettings {
  std::string manipulator;  ///< Empty = the server's default manipulator.
  Avoidance avoidance = Avoidance::kABC;
  double tolerance = kDefaultTolerance;  ///< On the error of eq. 15, length units; >= 0.
  bool outside_occupied = false;         ///< Whether space outside the grid is occupied.
  /// Search preset: UNSPECIFIED = the server's default (see densik-server --default-preset).
  v1::SearchPreset preset = v1::SEARCH_PRESET_UNSPECIFIED;
  /// UNSPECIFIED = the preset's mode.
  v1::SearchMode search_mode = v1::SEARCH_MODE_UNSPECIFIED;
  /// Explicit search parameters; unset = the preset's (see SolveOptions in the proto).
  std::optional<int> beam_width;
  std::optional<int64_t> node_budget;
  std::optional<double> time_budget_ms;
};

/// How an ObstacleMap travels.
enum class MapTransfer {
  kById,    ///< Its map_id; uploaded on NOT_FOUND. Cheapest for maps used more than once.
  kInline,  ///< The whole grid in every request (prepared by the server per request).
};

/// Obstacles for a request: free space, or a grid with its digest computed once. Cheap to
/// copy (the grid is shared).
class ObstacleMap {
 public:
  /// Free space.
  ObstacleMap() = default;
  /// @param grid a core grid (its outside_occupied is not part of the map: see SolveSettings).
  explicit ObstacleMap(const OccupancyGrid& grid, MapTransfer transfer = MapTransfer::kById);
  /// @param grid a wire grid (cells: 0 free, anything else occupied).
  explicit ObstacleMap(v1::OccupancyGrid grid, MapTransfer transfer = MapTransfer::kById);

  bool free_space() const { return grid_ == nullptr; }
  MapTransfer transfer() const { return transfer_; }
  /// The map_id (64 hexadecimal digits); empty for free space.
  const std::string& id() const { return id_; }
  /// The wire grid. @pre !free_space().
  const v1::OccupancyGrid& grid() const { return *grid_; }
  /// The same map sent the other way.
  ObstacleMap WithTransfer(MapTransfer transfer) const;

 private:
  std::shared_ptr<const v1::OccupancyGrid> grid_;
  std::string id_;
  MapTransfer transfer_ = MapTransfer::kById;
};

/// The answer to one query: the call's status and, when it is OK, the solution.
struct SolveResult {
  grpc::Status status;
  /// States, frames, end pose, error, collision_free, first_colliding_module, converged and
  /// solve_time (the server's solver time) as the server sent them.
  Solution solution;
  v1::Outcome outcome = v1::OUTCOME_UNSPECIFIED;
  /// Whether the client uploaded the map (or fell back to inline) to answer this call.
  bool map_uploaded = false;
  /// What the server's search proved (converged, not found, unreachable, blocked).
  v1::Verdict verdict = v1::VERDICT_UNSPECIFIED;
  int64_t search_nodes = 0;  ///< Partial chains the search expanded after its greedy pass.
  bool ok() const { return status.ok(); }
};

/// The answer to a SolveBatch: one result per target, in request order.
struct BatchResult {
  grpc::Status status;
  std::vector<SolveResult> results;
  double server_wall_time_us = 0.0;
  bool map_uploaded = false;
  bool ok() const { return status.ok(); }
};

struct PutMapResult {
  grpc::Status status;
  std::string map_id;  ///< As computed by the server.
  bool already_present = false;
  uint64_t bytes = 0;
  bool ok() const { return status.ok(); }
};

struct ManipulatorResult {
  grpc::Status status;
  v1::Manipulator manipulator;
  bool ok() const { return status.ok(); }
};

struct ManipulatorListResult {
  grpc::Status status;
  std::vector<v1::Manipulator> manipulators;  ///< The default first.
  bool ok() const { return status.ok(); }
};

struct HealthResult {
  grpc::Status status;
  bool serving = false;
  std::string state;  ///< "SERVING", "NOT_SERVING", "UNKNOWN", "SERVICE_UNKNOWN".
  bool ok() const { return status.ok(); }
};

/// Converts a response (and the call's status) into a SolveResult.
SolveResult ToSolveResult(grpc::Status status, const v1::SolveResponse& response);

/// A proto request for a target, map and settings (map_id or inline grid by the map's
/// transfer).
v1::SolveRequest MakeSolveRequest(const Pose2& target, const ObstacleMap& map,
                                  const SolveSettings& settings);
v1::SolveBatchRequest MakeSolveBatchRequest(std::span<const Pose2> targets, const ObstacleMap& map,
                                            const SolveSettings& settings);
/// A wire grid from a core grid.
v1::OccupancyGrid ToProtoGrid(const OccupancyGrid& grid);
/// The name of an outcome ("CONVERGED", "NOT_CONVERGED", "COLLISION", "UNREACHABLE").
const char* OutcomeName(v1::Outcome outcome);
/// The name of a status code ("OK", "UNAVAILABLE", ...).
const char* StatusCodeName(grpc::StatusCode code);

class SolveSession;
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

  /// Solves one query. With a map sent by id, a NOT_FOUND for the map uploads it once and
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
  /// messages (the load tester sends prebuilt requests so that it takes little CPU from a
  /// server on the same machine). The request is shared, not copied.
  void SolveAsync(std::shared_ptr<const v1::SolveRequest> request,
                  std::function<void(grpc::Status, const v1::SolveResponse&)> done,
                  std::optional<Deadline> deadline = std::nullopt);
  void SolveBatchAsync(std::shared_ptr<const v1::SolveBatchRequest> request,
                       std::function<void(grpc::Status, const v1::SolveBatchResponse&)> done,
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
  // Uploads after a NOT_FOUND go through a second channel to the same target: its round_robin
  // turn is independent of the calls on the first, so that alternating NOT_FOUND -> upload ->
  // retry sequences cannot keep uploading to one replica and retrying on another.
  std::unique_ptr<v1::InverseKinematics::Stub> upload_stub_;
  struct HealthStub;
  std::unique_ptr<HealthStub> health_;
  // The asynchronous calls in flight; the destructor waits for none.
  std::unique_ptr<detail::OutstandingCalls> outstanding_;
};

/// A SolveStream session: one response per target, in order. For one thread at a time.
///
/// Solve() sends a target and waits for its answer. Send() and Receive() pipeline: up to any
/// number of targets may be outstanding. When the stream ends with NOT_FOUND for the map (a
/// replica without it), the session uploads the map, reopens the stream and resends the
/// unanswered targets, once per session. Uses the Client that opened it, which must outlive it.
class SolveSession {
 public:
  ~SolveSession();
  SolveSession(const SolveSession&) = delete;
  SolveSession& operator=(const SolveSession&) = delete;

  /// Sends one target and waits for its answer.
  SolveResult Solve(const Pose2& target);
  /// Sends one target without waiting. @return false when the stream is broken (Receive then
  /// returns its status).
  bool Send(const Pose2& target);
  /// The answer to the oldest unanswered target (FAILED_PRECONDITION when none is
  /// outstanding).
  SolveResult Receive();
  /// Targets sent and not answered yet.
  size_t outstanding() const { return pending_.size(); }
  /// Half-closes and returns the stream's final status. Idempotent.
  grpc::Status Close();

 private:
  friend class Client;
  SolveSession(Client& client, ObstacleMap map, SolveSettings settings, Deadline deadline);
  void Open();
  grpc::Status FinishStream();
  // Recovers a stream that ended with NOT_FOUND for the map: uploads it (first time) or
  // switches to the inline grid (second time), reopens and resends the unanswered targets.
  bool Recover(const grpc::Status& status);

  Client& client_;
  ObstacleMap map_;
  SolveSettings settings_;
  Deadline deadline_;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::SolveRequest, v1::SolveResponse>> stream_;
  std::deque<v1::SolveRequest> pending_;  // sent, unanswered, oldest first
  int recoveries_ = 0;
  bool broken_ = false;    // a Read or Write failed: the stream has ended
  bool finished_ = false;  // Finish was called on the current stream
  grpc::Status final_status_;
};

}  // namespace densik

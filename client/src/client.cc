#include "densik/client.h"

#include <google/protobuf/arena.h>
#include <grpcpp/alarm.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <random>
#include <thread>
#include <utility>

#include "densik/map_digest.h"
#include "densik/v1/arena_options.h"
#include "densik/v1/wire_enums.h"
#include "densik/v1/wire_geometry.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace densik {

namespace {

// An asynchronous call parses its answer onto an arena the call owns: a SolveBatch answer of
// 1000 results is 19,000 messages, otherwise as many heap allocations and frees on the
// caller's threads. (A retried call clears the answer; the arena keeps its blocks until the
// call ends, one answer's worth per attempt.)
google::protobuf::ArenaOptions ResponseArenaOptions() { return wire::MessageArenaOptions(1024); }

std::string JsonSeconds(std::chrono::milliseconds d) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3fs", static_cast<double>(d.count()) / 1000.0);
  return text;
}

std::unique_ptr<grpc::ClientContext> MakeContext(Deadline deadline, bool wait_for_ready) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(deadline);
  // Only when asked: setting it explicitly (even to false) sends a flag that this gRPC's core
  // rejects as GRPC_CALL_ERROR_INVALID_FLAGS.
  if (wait_for_ready) context->set_wait_for_ready(true);
  return context;
}

// The client's own retries of UNAVAILABLE until a call's deadline (RetryPolicy::until_deadline).
class UntilDeadline {
 public:
  UntilDeadline(const RetryPolicy& policy, Deadline deadline)
      : policy_(policy), deadline_(deadline), backoff_(policy.initial_backoff) {}

  // Whether to try again after `status`, and when (*when); false past the deadline.
  bool Next(const grpc::Status& status, Deadline* when) {
    if (!policy_.until_deadline || status.error_code() != grpc::StatusCode::UNAVAILABLE) {
      return false;
    }
    thread_local std::minstd_rand random{std::random_device{}()};
    std::uniform_real_distribution<double> jitter(0.5, 1.0);
    const auto wait =
        std::chrono::duration_cast<Deadline::duration>(std::chrono::duration<double, std::milli>(
            static_cast<double>(backoff_.count()) * jitter(random)));
    *when = std::chrono::system_clock::now() + wait;
    backoff_ = std::min(policy_.max_backoff,
                        std::chrono::milliseconds(static_cast<int64_t>(
                            static_cast<double>(backoff_.count()) * policy_.backoff_multiplier)));
    backoff_ = std::max(backoff_, std::chrono::milliseconds(1));
    return *when < deadline_;
  }

 private:
  RetryPolicy policy_;
  Deadline deadline_;
  std::chrono::milliseconds backoff_;
};

// A blocking call made again while UntilDeadline says so. `call()` makes one RPC, with a
// fresh context, and returns its status.
template <typename Call>
grpc::Status CallUntilDeadline(const RetryPolicy& policy, Deadline deadline, Call call) {
  UntilDeadline retry(policy, deadline);
  for (;;) {
    grpc::Status status = call();
    Deadline when;
    if (!retry.Next(status, &when)) return status;
    std::this_thread::sleep_until(when);
  }
}

void FillOptions(const SolveSettings& settings, v1::SolveOptions* out) {
  out->set_avoidance(wire::ToWire(settings.avoidance));
  out->set_tolerance(settings.tolerance);
  out->set_outside_occupied(settings.outside_occupied);
  out->set_preset(settings.preset);
  out->set_search_mode(settings.search_mode);
  if (settings.beam_width) out->set_beam_width(*settings.beam_width);
  if (settings.node_budget) out->set_node_budget(*settings.node_budget);
  if (settings.time_budget_ms) out->set_time_budget_ms(*settings.time_budget_ms);
}

template <typename Request>
void FillObstacles(const ObstacleMap& map, Request* request) {
  if (map.free_space()) return;
  if (map.transfer() == MapTransfer::kInline) {
    *request->mutable_grid() = map.grid();
  } else {
    request->set_map_id(map.id());
  }
}

// Whether a call failed because the server does not hold the map it was sent by id. A NOT_FOUND
// for an unknown manipulator (the server's message starts with the field name) is final.
template <typename Request>
bool NeedsMap(const grpc::Status& status, const Request& request) {
  return status.error_code() == grpc::StatusCode::NOT_FOUND &&
         request.obstacles_case() == Request::kMapId &&
         !status.error_message().starts_with("manipulator");
}

}  // namespace

namespace detail {

// The asynchronous calls of one Client that have started and whose state is not yet freed.
class OutstandingCalls {
 public:
  // Counts one call for as long as it lives.
  class Token {
   public:
    explicit Token(OutstandingCalls& owner) : owner_(owner) { owner_.Add(); }
    ~Token() { owner_.Remove(); }
    Token(const Token&) = delete;
    Token& operator=(const Token&) = delete;

   private:
    OutstandingCalls& owner_;
  };

  void WaitForNone() {
    std::unique_lock lock(mutex_);
    none_.wait(lock, [this] { return count_ == 0; });
  }

 private:
  void Add() {
    std::lock_guard lock(mutex_);
    ++count_;
  }
  void Remove() {
    // Notified under the lock: the waiter (~Client) destroys this object once it sees zero.
    std::lock_guard lock(mutex_);
    if (--count_ == 0) none_.notify_all();
  }

  std::mutex mutex_;
  std::condition_variable none_;
  int64_t count_ = 0;
};

}  // namespace detail

namespace {

// What the asynchronous calls share: the answer on a protobuf arena, and the retry of a call
// that failed UNAVAILABLE within its deadline, started again by an alarm. `Derived` has a
// public Start() that (re)issues the RPC into response().
template <typename Derived, typename Response>
class ArenaRetryCall : public std::enable_shared_from_this<Derived> {
 protected:
  ArenaRetryCall(detail::OutstandingCalls& outstanding, const RetryPolicy& policy,
                 Deadline deadline)
      : counted_(outstanding), retry_(policy, deadline) {}

  // true when `status` is to be retried: then the alarm calls Start() at the policy's time.
  bool RetryLater(const grpc::Status& status) {
    Deadline when;
    if (!retry_.Next(status, &when)) {
      alarm_.reset();
      return false;
    }
    // The alarm's callback keeps this call alive until it fires; the next alarm (or the
    // reset above) releases it.
    alarm_ = std::make_unique<grpc::Alarm>();
    alarm_->Set(when, [self = this->shared_from_this()](bool) { self->Start(); });
    return true;
  }

  Response& response() { return response_; }

 private:
  // First, so destroyed last: the call is counted until all of its state is freed.
  detail::OutstandingCalls::Token counted_;
  UntilDeadline retry_;
  std::unique_ptr<grpc::Alarm> alarm_;
  google::protobuf::Arena arena_{ResponseArenaOptions()};
  Response& response_ = *google::protobuf::Arena::CreateMessage<Response>(&arena_);
};

// One unary call that sends a map by id, asynchronously: on NOT_FOUND for the map it uploads
// the map once and retries by id, and on a second NOT_FOUND (another replica) sends the grid
// inline. `Issue` starts the RPC on the callback stub.
template <typename Request, typename Response, typename Issue>
class MapCall : public ArenaRetryCall<MapCall<Request, Response, Issue>, Response> {
  using Base = ArenaRetryCall<MapCall<Request, Response, Issue>, Response>;

 public:
  using Done = std::function<void(grpc::Status, Response&, bool map_uploaded)>;

  MapCall(detail::OutstandingCalls& outstanding, v1::InverseKinematics::Stub& stub,
          v1::InverseKinematics::Stub& upload_stub, const ClientOptions& options, ObstacleMap map,
          Deadline deadline, Request request, Issue issue, Done done)
      : Base(outstanding, options.retry, deadline),
        stub_(stub),
        upload_stub_(upload_stub),
        wait_for_ready_(options.wait_for_ready),
        map_(std::move(map)),
        deadline_(deadline),
        request_(std::move(request)),
        issue_(issue),
        done_(std::move(done)) {}

  void Start() {
    context_ = MakeContext(deadline_, wait_for_ready_);
    this->response().Clear();
    issue_(stub_.async(), context_.get(), &request_, &this->response(),
           [self = this->shared_from_this()](grpc::Status status) {
             self->OnDone(std::move(status));
           });
  }

 private:
  enum class Stage { kById, kAfterUpload, kInline };

  void OnDone(grpc::Status status) {
    if (this->RetryLater(status)) return;
    if (NeedsMap(status, request_)) {
      if (stage_ == Stage::kById) {
        stage_ = Stage::kAfterUpload;
        Upload();
        return;
      }
      if (stage_ == Stage::kAfterUpload) {
        SendInline();
        return;
      }
    }
    done_(std::move(status), this->response(), stage_ != Stage::kById);
  }

  void Upload() {
    put_context_ = MakeContext(deadline_, wait_for_ready_);
    *put_request_.mutable_grid() = map_.grid();
    upload_stub_.async()->PutObstacleMap(put_context_.get(), &put_request_, &put_response_,
                                         [self = this->shared_from_this()](grpc::Status status) {
                                           if (status.ok()) {
                                             self->Start();
                                           } else {
                                             self->SendInline();  // its status names the problem
                                           }
                                         });
  }

  void SendInline() {
    stage_ = Stage::kInline;
    *request_.mutable_grid() = map_.grid();
    Start();
  }

  v1::InverseKinematics::Stub& stub_;
  v1::InverseKinematics::Stub& upload_stub_;
  bool wait_for_ready_;
  ObstacleMap map_;
  Deadline deadline_;
  Request request_;
  Issue issue_;
  Done done_;
  Stage stage_ = Stage::kById;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientContext> put_context_;
  v1::PutObstacleMapRequest put_request_;
  v1::PutObstacleMapResponse put_response_;
};

template <typename Request, typename Response, typename Issue>
void StartMapCall(detail::OutstandingCalls& outstanding, v1::InverseKinematics::Stub& stub,
                  v1::InverseKinematics::Stub& upload_stub, const ClientOptions& options,
                  const ObstacleMap& map, Deadline deadline, Request request, Issue issue,
                  typename MapCall<Request, Response, Issue>::Done done) {
  std::make_shared<MapCall<Request, Response, Issue>>(outstanding, stub, upload_stub, options, map,
                                                      deadline, std::move(request), issue,
                                                      std::move(done))
      ->Start();
}

// One unary call of a shared request, made again while UntilDeadline says so. `issue` starts
// the RPC on the callback stub.
template <typename Request, typename Response>
class RetryingCall : public ArenaRetryCall<RetryingCall<Request, Response>, Response> {
  using Base = ArenaRetryCall<RetryingCall<Request, Response>, Response>;

 public:
  using Issue = std::function<void(grpc::ClientContext*, const Request*, Response*,
                                   std::function<void(grpc::Status)>)>;
  using Done = std::function<void(grpc::Status, const Response&)>;

  RetryingCall(detail::OutstandingCalls& outstanding, const ClientOptions& options,
               Deadline deadline, std::shared_ptr<const Request> request, Issue issue, Done done)
      : Base(outstanding, options.retry, deadline),
        wait_for_ready_(options.wait_for_ready),
        deadline_(deadline),
        request_(std::move(request)),
        issue_(std::move(issue)),
        done_(std::move(done)) {}

  void Start() {
    context_ = MakeContext(deadline_, wait_for_ready_);
    this->response().Clear();
    issue_(context_.get(), request_.get(), &this->response(),
           [self = this->shared_from_this()](grpc::Status status) {
             self->OnDone(std::move(status));
           });
  }

 private:
  void OnDone(grpc::Status status) {
    if (this->RetryLater(status)) return;
    done_(std::move(status), this->response());
  }

  bool wait_for_ready_;
  Deadline deadline_;
  std::shared_ptr<const Request> request_;
  Issue issue_;
  Done done_;
  std::unique_ptr<grpc::ClientContext> context_;
};

template <typename Request, typename Response>
void StartRetryingCall(detail::OutstandingCalls& outstanding, const ClientOptions& options,
                       Deadline deadline, std::shared_ptr<const Request> request,
                       typename RetryingCall<Request, Response>::Issue issue,
                       typename RetryingCall<Request, Response>::Done done) {
  std::make_shared<RetryingCall<Request, Response>>(
      outstanding, options, deadline, std::move(request), std::move(issue), std::move(done))
      ->Start();
}

// The synchronous twin of MapCall. `call(request, response)` makes one blocking RPC.
template <typename Request, typename Response, typename Call>
grpc::Status CallWithMap(const ObstacleMap& map, Request& request, Response* response,
                         bool* map_uploaded, Call call, std::function<grpc::Status()> upload) {
  grpc::Status status = call(request, response);
  *map_uploaded = false;
  if (!NeedsMap(status, request)) return status;
  *map_uploaded = true;
  if (upload().ok()) {
    response->Clear();
    status = call(request, response);
    if (!NeedsMap(status, request)) return status;
  }
  *request.mutable_grid() = map.grid();
  response->Clear();
  return call(request, response);
}

BatchResult ToBatchResult(grpc::Status status, const v1::SolveBatchResponse& response) {
  BatchResult out;
  out.status = std::move(status);
  if (!out.status.ok()) return out;
  out.results.reserve(static_cast<size_t>(response.results_size()));
  for (const v1::SolveResponse& r : response.results()) {
    out.results.push_back(ToSolveResult(grpc::Status::OK, r));
  }
  out.server_wall_time_us = response.wall_time_us();
  return out;
}

}  // namespace

// ---- Free functions ---------------------------------------------------------------------------

std::string ServiceConfigJson(const ClientOptions& options) {
  std::string json = "{\"loadBalancingConfig\":[{\"" + options.load_balancing + "\":{}}]";
  if (options.retry.max_attempts > 1) {
    char multiplier[32];
    std::snprintf(multiplier, sizeof(multiplier), "%g", options.retry.backoff_multiplier);
    json +=
        ",\"methodConfig\":[{\"name\":[{\"service\":\"densik.v1.InverseKinematics\"},"
        "{\"service\":\"grpc.health.v1.Health\"}],"
        "\"retryPolicy\":{\"maxAttempts\":" +
        std::to_string(options.retry.max_attempts) + ",\"initialBackoff\":\"" +
        JsonSeconds(options.retry.initial_backoff) + "\",\"maxBackoff\":\"" +
        JsonSeconds(options.retry.max_backoff) + "\",\"backoffMultiplier\":" + multiplier +
        ",\"retryableStatusCodes\":[\"UNAVAILABLE\",\"CANCELLED\"]}}]";
  }
  return json + "}";
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetServiceConfigJSON(ServiceConfigJson(options));
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  // A subchannel pool of the channel's own instead of the process-wide one.
  if (options.own_connections) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  args.SetMaxSendMessageSize(options.max_message_bytes);
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS,
              static_cast<int>(options.min_reconnect_backoff.count()));
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, static_cast<int>(options.connect_timeout.count()));
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS,
              static_cast<int>(options.max_reconnect_backoff.count()));
  return CreateChannel(target, options.tls, std::move(args));
}

ObstacleMap::ObstacleMap(const OccupancyGrid& grid, MapTransfer transfer)
    : ObstacleMap(ToProtoGrid(grid), transfer) {}

ObstacleMap::ObstacleMap(v1::OccupancyGrid grid, MapTransfer transfer)
    : grid_(std::make_shared<const v1::OccupancyGrid>(std::move(grid))),
      id_(GridDigestHex(*grid_)),
      transfer_(transfer) {}

ObstacleMap ObstacleMap::WithTransfer(MapTransfer transfer) const {
  ObstacleMap copy = *this;
  copy.transfer_ = transfer;
  return copy;
}

v1::OccupancyGrid ToProtoGrid(const OccupancyGrid& grid) { return wire::ToWire(grid); }

v1::SolveRequest MakeSolveRequest(const Pose2& target, const ObstacleMap& map,
                                  const SolveSettings& settings) {
  v1::SolveRequest request;
  request.set_manipulator(settings.manipulator);
  wire::ToWire(target, request.mutable_target());
  FillObstacles(map, &request);
  FillOptions(settings, request.mutable_options());
  return request;
}

v1::SolveBatchRequest MakeSolveBatchRequest(std::span<const Pose2> targets, const ObstacleMap& map,
                                            const SolveSettings& settings) {
  v1::SolveBatchRequest request;
  request.set_manipulator(settings.manipulator);
  request.mutable_targets()->Reserve(static_cast<int>(targets.size()));
  for (const Pose2& target : targets) wire::ToWire(target, request.add_targets());
  FillObstacles(map, &request);
  FillOptions(settings, request.mutable_options());
  return request;
}

SolveResult ToSolveResult(grpc::Status status, const v1::SolveResponse& response) {
  SolveResult out;
  out.status = std::move(status);
  if (!out.status.ok()) return out;
  Solution& s = out.solution;
  s.states.assign(response.states().begin(), response.states().end());
  // Whole triples only: a server that sent a partial one would not make this read past the end.
  const int num_frames = response.frames_size() / 3;
  s.frames.reserve(static_cast<size_t>(num_frames));
  for (int k = 0; k < num_frames; ++k) {
    s.frames.emplace_back(response.frames(3 * k), response.frames(3 * k + 1),
                          response.frames(3 * k + 2));
  }
  const v1::Pose2D& end = response.end_effector();
  s.end_effector = Pose2(end.x(), end.y(), end.theta());
  s.error = response.error();
  s.collision_free = response.collision_free();
  s.first_colliding_module = response.first_colliding_module();
  s.converged = response.converged();
  s.solve_time = std::chrono::nanoseconds(std::llround(response.solve_time_us() * 1000.0));
  out.outcome = response.outcome();
  out.verdict = response.verdict();
  out.search_nodes = response.search_nodes();
  return out;
}

const char* OutcomeName(v1::Outcome outcome) {
  switch (outcome) {
    case v1::OUTCOME_CONVERGED:
      return "CONVERGED";
    case v1::OUTCOME_NOT_CONVERGED:
      return "NOT_CONVERGED";
    case v1::OUTCOME_COLLISION:
      return "COLLISION";
    case v1::OUTCOME_UNREACHABLE:
      return "UNREACHABLE";
    default:
      return "UNSPECIFIED";
  }
}

const char* StatusCodeName(grpc::StatusCode code) {
  static constexpr const char* kNames[] = {"OK",
                                           "CANCELLED",
                                           "UNKNOWN",
                                           "INVALID_ARGUMENT",
                                           "DEADLINE_EXCEEDED",
                                           "NOT_FOUND",
                                           "ALREADY_EXISTS",
                                           "PERMISSION_DENIED",
                                           "RESOURCE_EXHAUSTED",
                                           "FAILED_PRECONDITION",
                                           "ABORTED",
                                           "OUT_OF_RANGE",
                                           "UNIMPLEMENTED",
                                           "INTERNAL",
                                           "UNAVAILABLE",
                                           "DATA_LOSS",
                                           "UNAUTHENTICATED"};
  const int index = static_cast<int>(code);
  if (index < 0 || index >= static_cast<int>(std::size(kNames))) return "UNKNOWN_CODE";
  return kNames[index];
}

// ---- Client -----------------------------------------------------------------------------------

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
  return MakeContext(deadline, options_.wait_for_ready);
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

void Client::SolveAsync(const Pose2& target, const ObstacleMap& map, const SolveSettings& settings,
                        std::function<void(SolveResult)> done, std::optional<Deadline> deadline) {
  auto issue = [](v1::InverseKinematics::Stub::async_interface* async, grpc::ClientContext* context,
                  const v1::SolveRequest* request, v1::SolveResponse* response,
                  std::function<void(grpc::Status)> on_done) {
    async->Solve(context, request, response, std::move(on_done));
  };
  StartMapCall<v1::SolveRequest, v1::SolveResponse>(
      *outstanding_, *stub_, *upload_stub_, options_, map, Resolve(deadline),
      MakeSolveRequest(target, map, settings), issue,
      [done = std::move(done)](grpc::Status status, v1::SolveResponse& response, bool uploaded) {
        SolveResult result = ToSolveResult(std::move(status), response);
        result.map_uploaded = uploaded;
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
  auto issue = [](v1::InverseKinematics::Stub::async_interface* async, grpc::ClientContext* context,
                  const v1::SolveBatchRequest* request, v1::SolveBatchResponse* response,
                  std::function<void(grpc::Status)> on_done) {
    async->SolveBatch(context, request, response, std::move(on_done));
  };
  StartMapCall<v1::SolveBatchRequest, v1::SolveBatchResponse>(
      *outstanding_, *stub_, *upload_stub_, options_, map, Resolve(deadline),
      MakeSolveBatchRequest(targets, map, settings), issue,
      [done = std::move(done)](grpc::Status status, v1::SolveBatchResponse& response,
                               bool uploaded) {
        BatchResult result = ToBatchResult(std::move(status), response);
        result.map_uploaded = uploaded;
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

std::unique_ptr<SolveSession> Client::OpenSession(const ObstacleMap& map,
                                                  const SolveSettings& settings,
                                                  std::optional<Deadline> deadline) {
  const Deadline d =
      deadline ? *deadline : std::chrono::system_clock::now() + options_.stream_timeout;
  return std::unique_ptr<SolveSession>(new SolveSession(*this, map, settings, d));
}

// ---- SolveSession -----------------------------------------------------------------------------

SolveSession::SolveSession(Client& client, ObstacleMap map, SolveSettings settings,
                           Deadline deadline)
    : client_(client), map_(std::move(map)), settings_(std::move(settings)), deadline_(deadline) {
  Open();
}

SolveSession::~SolveSession() {
  if (!finished_) {
    context_->TryCancel();
    FinishStream();
  }
}

void SolveSession::Open() {
  context_ = client_.NewContext(deadline_);
  stream_ = client_.stub_->SolveStream(context_.get());
  broken_ = false;
  finished_ = false;
}

grpc::Status SolveSession::FinishStream() {
  if (!finished_) {
    final_status_ = stream_->Finish();
    finished_ = true;
  }
  return final_status_;
}

bool SolveSession::Send(const Pose2& target) {
  pending_.push_back(MakeSolveRequest(target, map_, settings_));
  if (broken_ || finished_) return false;
  if (!stream_->Write(pending_.back())) broken_ = true;
  return !broken_;
}

SolveResult SolveSession::Solve(const Pose2& target) {
  if (!pending_.empty()) {
    return SolveResult{grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                    "SolveSession::Solve: answers are outstanding; Receive them"),
                       {},
                       v1::OUTCOME_UNSPECIFIED,
                       false};
  }
  Send(target);
  return Receive();
}

SolveResult SolveSession::Receive() {
  if (pending_.empty()) {
    return SolveResult{grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                    "SolveSession::Receive: no target outstanding"),
                       {},
                       v1::OUTCOME_UNSPECIFIED,
                       false};
  }
  for (;;) {
    v1::SolveResponse response;
    if (!broken_ && !finished_ && stream_->Read(&response)) {
      pending_.pop_front();
      SolveResult result = ToSolveResult(grpc::Status::OK, response);
      result.map_uploaded = recoveries_ > 0;
      return result;
    }
    broken_ = true;
    const grpc::Status status = FinishStream();
    if (Recover(status)) continue;
    pending_.pop_front();
    // A stream that ended OK with targets unanswered is a broken contract, not success.
    return SolveResult{status.ok() ? grpc::Status(grpc::StatusCode::INTERNAL,
                                                  "SolveStream ended without an answer")
                                   : status,
                       {},
                       v1::OUTCOME_UNSPECIFIED,
                       recoveries_ > 0};
  }
}

bool SolveSession::Recover(const grpc::Status& status) {
  if (pending_.empty() || !NeedsMap(status, pending_.front()) || recoveries_ >= 2) return false;
  ++recoveries_;
  if (recoveries_ == 1) {
    const Deadline upload_deadline =
        std::min(deadline_, std::chrono::system_clock::now() + client_.options().timeout);
    if (!client_.Upload(*client_.upload_stub_, map_, upload_deadline).ok()) ++recoveries_;
  }
  if (recoveries_ == 2) {
    map_ = map_.WithTransfer(MapTransfer::kInline);
    for (v1::SolveRequest& request : pending_) *request.mutable_grid() = map_.grid();
  }
  Open();
  for (const v1::SolveRequest& request : pending_) {
    if (!stream_->Write(request)) {
      broken_ = true;
      break;
    }
  }
  return true;
}

grpc::Status SolveSession::Close() {
  if (finished_) return final_status_;
  if (!broken_) {
    stream_->WritesDone();
    v1::SolveResponse discard;
    while (!pending_.empty() && stream_->Read(&discard)) pending_.pop_front();
  }
  pending_.clear();
  return FinishStream();
}

}  // namespace densik

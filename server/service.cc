#include "service.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <memory>

#include "densik/wire/error_reason.h"
#include "densik/wire/status_names.h"
#include "metrics.h"
#include "stream_follow.h"

namespace densik::server {

namespace {

using Clock = std::chrono::steady_clock;

// SolveBatch: solved on the engine's worker threads, finished by the last of them.
class BatchReactor final : public grpc::ServerUnaryReactor {
 public:
  BatchReactor(Engine& engine, ServiceMetrics& metrics, grpc::CallbackServerContext* context,
               const v1::SolveBatchRequest* request, v1::SolveBatchResponse* response)
      : metrics_(metrics), peer_(context->peer()), response_(response) {
    if (grpc::Status s = engine.PrepareBatch(*request, &job_); !s.ok()) {
      Done(s);
      return;
    }
    engine.RunBatch(
        job_, response_, context->deadline(),
        [this] { return cancelled_.load(std::memory_order_relaxed); },
        [this](grpc::Status s) { Done(s); });
  }

  void OnCancel() override { cancelled_.store(true, std::memory_order_relaxed); }
  void OnDone() override {
    metrics_.CallEnded();
    delete this;
  }

 private:
  void Done(const grpc::Status& status) {
    response_->set_wall_time_us(
        std::chrono::duration<double, std::micro>(Clock::now() - start_).count());
    metrics_.Record(ServiceMetrics::kSolveBatch, status, start_, peer_);
    Finish(status);
  }

  ServiceMetrics& metrics_;
  const Clock::time_point start_ = Clock::now();
  const std::string peer_;
  v1::SolveBatchResponse* response_;
  Engine::BatchJob job_;
  std::atomic<bool> cancelled_{false};
};

// SolveStream: read, solve, write, read again; one message at a time keeps the order.
// Counted in `open_streams` (already incremented by the caller) until gRPC is done with it.
class StreamReactor final : public grpc::ServerBidiReactor<v1::SolveRequest, v1::SolveResponse> {
 public:
  StreamReactor(Engine& engine, ServiceMetrics& metrics, std::atomic<int>& open_streams,
                grpc::CallbackServerContext* context)
      : engine_(engine),
        metrics_(metrics),
        open_streams_(open_streams),
        peer_(context->peer()),
        deadline_(context->deadline()) {
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // the client half-closed (or the call broke): every answer has been written
      Finish(grpc::Status::OK);
      return;
    }
    const Clock::time_point start = Clock::now();
    response_.Clear();
    follow_.Apply(&request_);
    const grpc::Status status = engine_.Solve(request_, &response_, deadline_);
    metrics_.Record(ServiceMetrics::kSolveStream, status, start, peer_);
    if (!status.ok()) {
      Finish(status);
      return;
    }
    follow_.Record(response_);
    StartWrite(&response_);
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "stream broken while writing"));
      return;
    }
    request_.Clear();
    StartRead(&request_);
  }

  void OnDone() override {
    open_streams_.fetch_sub(1);
    metrics_.CallEnded();
    delete this;
  }

 private:
  Engine& engine_;
  ServiceMetrics& metrics_;
  std::atomic<int>& open_streams_;
  const std::string peer_;
  const std::chrono::system_clock::time_point deadline_;  // the stream's
  v1::SolveRequest request_;
  v1::SolveResponse response_;
  StreamFollow follow_;
};

// Finishes a unary call on gRPC's default reactor. A reactor of our own would have gRPC run
// its OnDone on an executor thread: one thread hand-off per call, about 10 us of CPU and a
// fifth of Ping's latency on the two-core benchmark host (docs/BENCHMARKS.md section 4).
grpc::ServerUnaryReactor* FinishOnDefaultReactor(grpc::CallbackServerContext* context,
                                                 const grpc::Status& status) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(status);
  return reactor;
}

// A stream refused at its start.
class RejectedStream final : public grpc::ServerBidiReactor<v1::SolveRequest, v1::SolveResponse> {
 public:
  explicit RejectedStream(const grpc::Status& status) { Finish(status); }
  void OnDone() override { delete this; }
};

}  // namespace

const char* ServiceMetrics::MethodName(Method method) {
  static constexpr const char* kNames[] = {"Solve",          "SolveBatch",     "SolveStream",
                                           "PutObstacleMap", "GetManipulator", "ListManipulators",
                                           "Ping",           "SolvePath"};
  return kNames[method];
}

ServiceMetrics::ServiceMetrics(prometheus::Registry& registry)
    : requests_(prometheus::BuildCounter()
                    .Name("densik_requests_total")
                    .Help("Requests by method and status code (SolveStream: messages)")
                    .Register(registry)) {
  auto& latency =
      prometheus::BuildHistogram()
          .Name("densik_request_duration_seconds")
          .Help("Server-side latency from request arrival to response (SolveStream: per message)")
          .Register(registry);
  for (int m = 0; m < kNumMethods; ++m) {
    latency_[static_cast<size_t>(m)] =
        &latency.Add({{"method", MethodName(static_cast<Method>(m))}}, DefaultLatencyBuckets());
  }
}

prometheus::Counter& ServiceMetrics::Requests(Method method, grpc::StatusCode code) {
  int index = static_cast<int>(code);
  if (index < 0 || index >= kNumCodes) index = static_cast<int>(grpc::StatusCode::UNKNOWN);
  std::atomic<prometheus::Counter*>& slot =
      requests_by_code_[static_cast<size_t>(method)][static_cast<size_t>(index)];
  prometheus::Counter* counter = slot.load(std::memory_order_acquire);
  if (counter == nullptr) {
    // Racing first calls get the same child from the family and store the same pointer.
    counter =
        &requests_.Add({{"method", MethodName(method)}, {"code", wire::StatusCodeName(code)}});
    slot.store(counter, std::memory_order_release);
  }
  return *counter;
}

void ServiceMetrics::Record(Method method, const grpc::Status& status, Clock::time_point start,
                            const std::string* peer, const grpc::ServerContextBase* context) {
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  latency_[static_cast<size_t>(method)]->Observe(seconds);
  Requests(method, status.error_code()).Increment();
  const bool failed = !status.ok();
  if (!failed && !spdlog::should_log(spdlog::level::debug)) return;
  const std::string from = peer != nullptr ? *peer : context->peer();
  if (failed) {
    spdlog::warn("{} from {} failed: {} {}", MethodName(method), from,
                 wire::StatusCodeName(status.error_code()), status.error_message());
  } else {
    spdlog::debug("{} from {}: OK in {:.1f} us", MethodName(method), from, seconds * 1e6);
  }
}

void ServiceMetrics::Record(Method method, const grpc::Status& status, Clock::time_point start,
                            const std::string& peer) {
  Record(method, status, start, &peer, nullptr);
}

void ServiceMetrics::Record(Method method, const grpc::Status& status, Clock::time_point start,
                            const grpc::ServerContextBase& context) {
  Record(method, status, start, nullptr, &context);
}

grpc::Status InverseKinematicsService::Admit(ServiceMetrics::Method method, Clock::time_point start,
                                             const grpc::ServerContextBase& context) {
  // Counted before the check: a drain that has seen no call in flight cannot miss one. A
  // refused call stops counting at once: under a steady stream of calls the refused ones would
  // otherwise keep the count above zero and hold every drain up to its deadline. Its
  // UNAVAILABLE goes out within the shutdown's grace period (Server::Shutdown).
  metrics_.CallStarted();
  if (!draining_.load()) return grpc::Status::OK;
  metrics_.CallEnded();
  const grpc::Status refused =
      wire::MakeError(grpc::StatusCode::UNAVAILABLE, wire::ErrorReason::kDraining,
                      "server is shutting down; retry");
  metrics_.Record(method, refused, start, context);
  return refused;
}

grpc::ServerUnaryReactor* InverseKinematicsService::FinishRejected(
    grpc::CallbackServerContext* context, const grpc::Status& status) {
  return FinishOnDefaultReactor(context, status);  // no longer counted (Admit)
}

grpc::ServerUnaryReactor* InverseKinematicsService::FinishUnary(
    grpc::CallbackServerContext* context, ServiceMetrics::Method method, Clock::time_point start,
    const grpc::Status& status) {
  metrics_.Record(method, status, start, *context);
  grpc::ServerUnaryReactor* reactor = FinishOnDefaultReactor(context, status);
  // The count ends once the answer is handed to gRPC, before it is on the wire;
  // Server::Shutdown's grace period lets such answers go out.
  metrics_.CallEnded();
  return reactor;
}

grpc::ServerUnaryReactor* InverseKinematicsService::Solve(grpc::CallbackServerContext* context,
                                                          const v1::SolveRequest* request,
                                                          v1::SolveResponse* response) {
  const Clock::time_point start = Clock::now();
  if (grpc::Status s = Admit(ServiceMetrics::kSolve, start, *context); !s.ok()) {
    return FinishRejected(context, s);
  }
  return FinishUnary(context, ServiceMetrics::kSolve, start,
                     engine_.Solve(*request, response, context->deadline()));
}

grpc::ServerUnaryReactor* InverseKinematicsService::SolvePath(grpc::CallbackServerContext* context,
                                                              const v1::SolvePathRequest* request,
                                                              v1::SolvePathResponse* response) {
  const Clock::time_point start = Clock::now();
  if (grpc::Status s = Admit(ServiceMetrics::kSolvePath, start, *context); !s.ok()) {
    return FinishRejected(context, s);
  }
  return FinishUnary(context, ServiceMetrics::kSolvePath, start,
                     engine_.SolvePath(*request, response, context->deadline()));
}

grpc::ServerUnaryReactor* InverseKinematicsService::SolveBatch(grpc::CallbackServerContext* context,
                                                               const v1::SolveBatchRequest* request,
                                                               v1::SolveBatchResponse* response) {
  if (grpc::Status s = Admit(ServiceMetrics::kSolveBatch, Clock::now(), *context); !s.ok()) {
    return FinishRejected(context, s);
  }
  return new BatchReactor(engine_, metrics_, context, request, response);
}

grpc::ServerBidiReactor<v1::SolveRequest, v1::SolveResponse>* InverseKinematicsService::SolveStream(
    grpc::CallbackServerContext* context) {
  const Clock::time_point start = Clock::now();
  if (grpc::Status s = Admit(ServiceMetrics::kSolveStream, start, *context); !s.ok()) {
    return new RejectedStream(s);
  }
  // Counted before the check, so that concurrent openings cannot all pass it.
  const int open = open_streams_.fetch_add(1) + 1;
  const int limit = engine_.limits().max_streams;
  if (open > limit) {
    open_streams_.fetch_sub(1);
    const grpc::Status refused = wire::MakeError(
        grpc::StatusCode::RESOURCE_EXHAUSTED, wire::ErrorReason::kTooManyStreams,
        fmt::format("SolveStream: the server already has {} streams open, its limit "
                    "(--max-streams); close one or retry later",
                    limit),
        {{"limit", std::to_string(limit)}});
    metrics_.Record(ServiceMetrics::kSolveStream, refused, start, *context);
    metrics_.CallEnded();
    return new RejectedStream(refused);
  }
  return new StreamReactor(engine_, metrics_, open_streams_, context);
}

grpc::ServerUnaryReactor* InverseKinematicsService::PutObstacleMap(
    grpc::CallbackServerContext* context, const v1::PutObstacleMapRequest* request,
    v1::PutObstacleMapResponse* response) {
  const Clock::time_point start = Clock::now();
  if (grpc::Status s = Admit(ServiceMetrics::kPutObstacleMap, start, *context); !s.ok()) {
    return FinishRejected(context, s);
  }
  return FinishUnary(context, ServiceMetrics::kPutObstacleMap, start,
                     engine_.PutObstacleMap(*request, response));
}

grpc::ServerUnaryReactor* InverseKinematicsService::GetManipulator(
    grpc::CallbackServerContext* context, const v1::GetManipulatorRequest* request,
    v1::Manipulator* response) {
  const Clock::time_point start = Clock::now();
  if (grpc::Status s = Admit(ServiceMetrics::kGetManipulator, start, *context); !s.ok()) {
    return FinishRejected(context, s);
  }
  return FinishUnary(context, ServiceMetrics::kGetManipulator, start,
                     engine_.GetManipulator(*request, response));
}

grpc::ServerUnaryReactor* InverseKinematicsService::ListManipulators(
    grpc::CallbackServerContext* context, const v1::ListManipulatorsRequest* /*request*/,
    v1::ListManipulatorsResponse* response) {
  const Clock::time_point start = Clock::now();
  if (grpc::Status s = Admit(ServiceMetrics::kListManipulators, start, *context); !s.ok()) {
    return FinishRejected(context, s);
  }
  return FinishUnary(context, ServiceMetrics::kListManipulators, start,
                     engine_.ListManipulators(response));
}

grpc::ServerUnaryReactor* InverseKinematicsService::Ping(grpc::CallbackServerContext* context,
                                                         const v1::PingRequest* /*request*/,
                                                         v1::PingResponse* /*response*/) {
  const Clock::time_point start = Clock::now();
  if (grpc::Status s = Admit(ServiceMetrics::kPing, start, *context); !s.ok()) {
    return FinishRejected(context, s);
  }
  return FinishUnary(context, ServiceMetrics::kPing, start, grpc::Status::OK);
}

}  // namespace densik::server

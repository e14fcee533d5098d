// densik.v1.InverseKinematics on gRPC's callback API: one reactor per call, each handing the
// request to the Engine and recording the call's status and latency. No solving here.
#pragma once

#include <google/protobuf/arena.h>
#include <grpcpp/support/message_allocator.h>
#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <array>
#include <atomic>
#include <chrono>
#include <string>

#include "densik/v1/inverse_kinematics.grpc.pb.h"
#include "densik/wire/arena_options.h"
#include "engine.h"

namespace densik::server {

/// Gives each call of a unary method its request and response on one protobuf arena, freed
/// with the call: a Solve answer holds 18 poses, a batch of 1000 answers 19,000 messages, each
/// otherwise its own heap allocation and free (malloc and free took 12% of the server's CPU
/// in a SolveBatch load). The first kInlineBytes live inside the holder itself.
template <typename Request, typename Response>
class ArenaMessageAllocator final : public grpc::MessageAllocator<Request, Response> {
 public:
  grpc::MessageHolder<Request, Response>* AllocateMessages() override { return new Holder(); }

 private:
  static constexpr size_t kInlineBytes = 4096;
  class Holder final : public grpc::MessageHolder<Request, Response> {
   public:
    Holder() : arena_(wire::MessageArenaOptions(16 * 1024, inline_block_, kInlineBytes)) {
      this->set_request(google::protobuf::Arena::CreateMessage<Request>(&arena_));
      this->set_response(google::protobuf::Arena::CreateMessage<Response>(&arena_));
    }
    void Release() override { delete this; }

   private:
    alignas(16) char inline_block_[kInlineBytes];
    google::protobuf::Arena arena_;  // after the block it starts in
  };
};

/// Per-method request counts by status code and latency histograms.
class ServiceMetrics {
 public:
  enum Method {
    kSolve,
    kSolveBatch,
    kSolveStream,
    kPutObstacleMap,
    kGetManipulator,
    kListManipulators,
    kPing,
    kSolvePath,
    kNumMethods
  };
  static const char* MethodName(Method method);

  explicit ServiceMetrics(prometheus::Registry& registry);

  /// Records one finished call (for SolveStream: one message) and logs it when it failed.
  void Record(Method method, const grpc::Status& status,
              std::chrono::steady_clock::time_point start, const std::string& peer);
  /// As above, asking the call for its peer only when a log line names it: gRPC's peer() costs
  /// two allocations, and this runs on every call.
  void Record(Method method, const grpc::Status& status,
              std::chrono::steady_clock::time_point start, const grpc::ServerContextBase& context);

  /// Calls of this service between their arrival and their end (a stream counts once).
  /// Sequentially consistent, with the service's draining flag.
  void CallStarted() { inflight_.fetch_add(1); }
  void CallEnded() { inflight_.fetch_sub(1); }
  int inflight() const { return inflight_.load(); }

 private:
  static constexpr int kNumCodes = 17;  // grpc::StatusCode OK (0) .. UNAUTHENTICATED (16)
  void Record(Method method, const grpc::Status& status,
              std::chrono::steady_clock::time_point start, const std::string* peer,
              const grpc::ServerContextBase* context);
  // The child of requests_ for a method and code, looked up once: Family::Add builds the
  // labels and takes the family's lock, which every call on both cores would share.
  prometheus::Counter& Requests(Method method, grpc::StatusCode code);

  prometheus::Family<prometheus::Counter>& requests_;
  std::array<std::array<std::atomic<prometheus::Counter*>, kNumCodes>, kNumMethods>
      requests_by_code_{};
  std::array<prometheus::Histogram*, kNumMethods> latency_{};
  std::atomic<int> inflight_{0};
};

class InverseKinematicsService final : public v1::InverseKinematics::CallbackService {
 public:
  InverseKinematicsService(Engine& engine, ServiceMetrics& metrics)
      : engine_(engine), metrics_(metrics) {
    SetMessageAllocatorFor_Solve(&solve_allocator_);
    SetMessageAllocatorFor_SolveBatch(&batch_allocator_);
  }

  /// From now on, new calls are refused with UNAVAILABLE; calls in progress (streams
  /// included) go on. The first step of a graceful shutdown: gRPC's own Shutdown waits for
  /// idle client connections to close, not only for calls, so the server drains its calls
  /// itself and then shuts gRPC down at once.
  void StartDraining() { draining_.store(true); }

  /// SolveStream calls open (their reactors not yet deleted); at most
  /// RequestLimits::max_streams, past which a new stream is refused with RESOURCE_EXHAUSTED.
  int open_streams() const { return open_streams_.load(); }

  grpc::ServerUnaryReactor* Solve(grpc::CallbackServerContext* context,
                                  const v1::SolveRequest* request,
                                  v1::SolveResponse* response) override;
  grpc::ServerUnaryReactor* SolveBatch(grpc::CallbackServerContext* context,
                                       const v1::SolveBatchRequest* request,
                                       v1::SolveBatchResponse* response) override;
  grpc::ServerBidiReactor<v1::SolveRequest, v1::SolveResponse>* SolveStream(
      grpc::CallbackServerContext* context) override;
  grpc::ServerUnaryReactor* SolvePath(grpc::CallbackServerContext* context,
                                      const v1::SolvePathRequest* request,
                                      v1::SolvePathResponse* response) override;
  grpc::ServerUnaryReactor* PutObstacleMap(grpc::CallbackServerContext* context,
                                           const v1::PutObstacleMapRequest* request,
                                           v1::PutObstacleMapResponse* response) override;
  grpc::ServerUnaryReactor* GetManipulator(grpc::CallbackServerContext* context,
                                           const v1::GetManipulatorRequest* request,
                                           v1::Manipulator* response) override;
  grpc::ServerUnaryReactor* ListManipulators(grpc::CallbackServerContext* context,
                                             const v1::ListManipulatorsRequest* request,
                                             v1::ListManipulatorsResponse* response) override;
  grpc::ServerUnaryReactor* Ping(grpc::CallbackServerContext* context,
                                 const v1::PingRequest* request,
                                 v1::PingResponse* response) override;

 private:
  // Finishes a unary call on gRPC's default reactor, recording it and ending its count.
  grpc::ServerUnaryReactor* FinishUnary(grpc::CallbackServerContext* context,
                                        ServiceMetrics::Method method,
                                        std::chrono::steady_clock::time_point start,
                                        const grpc::Status& status);

  // Counts the call in flight and returns OK, or UNAVAILABLE while draining: the refused call
  // no longer counts, and the caller answers it with FinishRejected.
  grpc::Status Admit(ServiceMetrics::Method method, std::chrono::steady_clock::time_point start,
                     const grpc::ServerContextBase& context);

  grpc::ServerUnaryReactor* FinishRejected(grpc::CallbackServerContext* context,
                                           const grpc::Status& status);

  Engine& engine_;
  ServiceMetrics& metrics_;
  ArenaMessageAllocator<v1::SolveRequest, v1::SolveResponse> solve_allocator_;
  ArenaMessageAllocator<v1::SolveBatchRequest, v1::SolveBatchResponse> batch_allocator_;
  std::atomic<bool> draining_{false};
  std::atomic<int> open_streams_{0};
};

}  // namespace densik::server

// The asynchronous calls of a Client (gRPC's callback API): each answer parsed onto an arena
// the call owns, UNAVAILABLE retried by an alarm within the deadline, and for calls that send
// a map by id the map recovery of MapRecovery (also for prebuilt requests that the caller
// shares with its map).
#pragma once

#include <google/protobuf/arena.h>
#include <grpcpp/alarm.h>
#include <grpcpp/client_context.h>

#include <functional>
#include <memory>
#include <utility>

#include "call_retry.h"
#include "densik/channel.h"
#include "densik/map_recovery.h"
#include "densik/v1/inverse_kinematics.grpc.pb.h"
#include "densik/wire/arena_options.h"
#include "densik/wire/solve_request.h"
#include "outstanding_calls.h"

namespace densik::detail {

// An asynchronous call parses its answer onto an arena the call owns: a SolveBatch answer of
// 1000 results is 19,000 messages, otherwise as many heap allocations and frees on the
// caller's threads. (A retried call clears the answer; the arena keeps its blocks until the
// call ends, one answer's worth per attempt.)
inline google::protobuf::ArenaOptions ResponseArenaOptions() {
  return wire::MessageArenaOptions(1024);
}

// What the asynchronous calls share: the answer on a protobuf arena, and the retry of a call
// that failed UNAVAILABLE within its deadline, started again by an alarm. `Derived` has a
// public Start() that (re)issues the RPC into response().
template <typename Derived, typename Response>
class ArenaRetryCall : public std::enable_shared_from_this<Derived> {
 protected:
  ArenaRetryCall(OutstandingCalls& outstanding, const RetryPolicy& policy, Deadline deadline)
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
    ++retries_;
    return true;
  }

  Response& response() { return response_; }
  int retries() const { return retries_; }

 private:
  // First, so destroyed last: the call is counted until all of its state is freed.
  OutstandingCalls::Token counted_;
  UntilDeadline retry_;
  std::unique_ptr<grpc::Alarm> alarm_;
  int retries_ = 0;
  google::protobuf::Arena arena_{ResponseArenaOptions()};
  Response& response_ = *google::protobuf::Arena::CreateMessage<Response>(&arena_);
};

// One unary call that sends a map by id, asynchronously, recovering as MapRecovery says.
// `Issue` starts the RPC on the callback stub. The request and the map are shared, not copied
// (prebuilt requests are sent many times); the fallback to the inline grid sends a copy.
template <typename Request, typename Response, typename Issue>
class MapCall : public ArenaRetryCall<MapCall<Request, Response, Issue>, Response> {
  using Base = ArenaRetryCall<MapCall<Request, Response, Issue>, Response>;

 public:
  using Done = std::function<void(grpc::Status, Response&, const CallRecovery&)>;

  MapCall(OutstandingCalls& outstanding, v1::InverseKinematics::Stub& stub,
          v1::InverseKinematics::Stub& upload_stub, const ClientOptions& options,
          std::shared_ptr<const ObstacleMap> map, Deadline deadline,
          std::shared_ptr<const Request> request, Issue issue, Done done)
      : Base(outstanding, options.retry, deadline),
        stub_(stub),
        upload_stub_(upload_stub),
        wait_for_ready_(options.wait_for_ready),
        recovery_(*map),
        map_(std::move(map)),
        deadline_(deadline),
        request_(std::move(request)),
        issue_(issue),
        done_(std::move(done)) {}

  void Start() {
    context_ = MakeContext(deadline_, wait_for_ready_);
    this->response().Clear();
    issue_(stub_.async(), context_.get(), request_.get(), &this->response(),
           [self = this->shared_from_this()](grpc::Status status) {
             self->OnDone(std::move(status));
           });
  }

 private:
  void OnDone(grpc::Status status) {
    if (this->RetryLater(status)) return;
    const MapRecovery::Step step = recovery_.AfterAttempt(status);
    if (step == MapRecovery::Step::kFinish) {
      recovery_counts_.retries = this->retries();
      done_(std::move(status), this->response(), recovery_counts_);
      return;
    }
    Continue(step);
  }

  void Continue(MapRecovery::Step step) {
    switch (step) {
      case MapRecovery::Step::kUpload:
        Upload();
        return;
      case MapRecovery::Step::kSendInline: {
        auto with_grid = std::make_shared<Request>(*request_);
        wire::FillObstacles(map_->WithTransfer(MapTransfer::kInline), with_grid.get());
        request_ = std::move(with_grid);
        recovery_counts_.map_inline = true;
      }
        [[fallthrough]];
      case MapRecovery::Step::kRetry:
      case MapRecovery::Step::kFinish:
        Start();
        return;
    }
  }

  void Upload() {
    put_context_ = MakeContext(deadline_, wait_for_ready_);
    *put_request_.mutable_grid() = map_->grid();
    ++recovery_counts_.map_uploads;
    upload_stub_.async()->PutObstacleMap(put_context_.get(), &put_request_, &put_response_,
                                         [self = this->shared_from_this()](grpc::Status status) {
                                           self->Continue(self->recovery_.AfterUpload(status));
                                         });
  }

  v1::InverseKinematics::Stub& stub_;
  v1::InverseKinematics::Stub& upload_stub_;
  bool wait_for_ready_;
  MapRecovery recovery_;
  CallRecovery recovery_counts_;
  std::shared_ptr<const ObstacleMap> map_;
  Deadline deadline_;
  std::shared_ptr<const Request> request_;
  Issue issue_;
  Done done_;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientContext> put_context_;
  v1::PutObstacleMapRequest put_request_;
  v1::PutObstacleMapResponse put_response_;
};

template <typename Request, typename Response, typename Issue>
void StartMapCall(OutstandingCalls& outstanding, v1::InverseKinematics::Stub& stub,
                  v1::InverseKinematics::Stub& upload_stub, const ClientOptions& options,
                  std::shared_ptr<const ObstacleMap> map, Deadline deadline,
                  std::shared_ptr<const Request> request, Issue issue,
                  typename MapCall<Request, Response, Issue>::Done done) {
  std::make_shared<MapCall<Request, Response, Issue>>(outstanding, stub, upload_stub, options,
                                                      std::move(map), deadline, std::move(request),
                                                      issue, std::move(done))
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

  RetryingCall(OutstandingCalls& outstanding, const ClientOptions& options, Deadline deadline,
               std::shared_ptr<const Request> request, Issue issue, Done done)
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
void StartRetryingCall(OutstandingCalls& outstanding, const ClientOptions& options,
                       Deadline deadline, std::shared_ptr<const Request> request,
                       typename RetryingCall<Request, Response>::Issue issue,
                       typename RetryingCall<Request, Response>::Done done) {
  std::make_shared<RetryingCall<Request, Response>>(
      outstanding, options, deadline, std::move(request), std::move(issue), std::move(done))
      ->Start();
}

}  // namespace densik::detail

// The client's own retries of UNAVAILABLE until a call's deadline (RetryPolicy::until_deadline)
// and the contexts of its calls.
#pragma once

#include <grpcpp/client_context.h>
#include <grpcpp/support/status.h>

#include <chrono>
#include <memory>
#include <thread>

#include "densik/channel.h"
#include "densik/results.h"

namespace densik::detail {

/// A context with the deadline, and wait_for_ready when asked.
std::unique_ptr<grpc::ClientContext> MakeContext(Deadline deadline, bool wait_for_ready);

/// When to try a call again after UNAVAILABLE, with exponential backoff, up to its deadline.
class UntilDeadline {
 public:
  UntilDeadline(const RetryPolicy& policy, Deadline deadline)
      : policy_(policy), deadline_(deadline), backoff_(policy.initial_backoff) {}

  /// Whether to try again after `status`, and when (*when); false past the deadline.
  bool Next(const grpc::Status& status, Deadline* when);

 private:
  RetryPolicy policy_;
  Deadline deadline_;
  std::chrono::milliseconds backoff_;
};

/// A blocking call made again while UntilDeadline says so. `call()` makes one RPC, with a
/// fresh context, and returns its status.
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

}  // namespace densik::detail

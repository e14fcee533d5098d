#include "call_retry.h"

#include <algorithm>
#include <random>

namespace densik::detail {

std::unique_ptr<grpc::ClientContext> MakeContext(Deadline deadline, bool wait_for_ready) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(deadline);
  // Only when asked: setting it explicitly (even to false) sends a flag that this gRPC's core
  // rejects as GRPC_CALL_ERROR_INVALID_FLAGS.
  if (wait_for_ready) context->set_wait_for_ready(true);
  return context;
}

bool UntilDeadline::Next(const grpc::Status& status, Deadline* when) {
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

}  // namespace densik::detail

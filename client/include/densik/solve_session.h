// densik::SolveSession: a SolveStream of targets against one map, opened by Client::OpenSession.
#pragma once

#include <deque>
#include <memory>

#include <grpcpp/support/status.h>
#include <grpcpp/support/sync_stream.h>

#include "densik/map_recovery.h"
#include "densik/results.h"
#include "densik/se2.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace grpc {
class ClientContext;
}

namespace densik {

class Client;

/// A SolveStream session: one response per target, in order. For one thread at a time.
///
/// Solve() sends a target and waits for its answer. Send() and Receive() pipeline: up to any
/// number of targets may be outstanding. When the stream ends with MAP_NOT_FOUND (a replica
/// without the map), the session recovers as every call does (MapRecovery): it uploads the map,
/// reopens the stream and resends the unanswered targets, then falls back to the inline grid. Uses
/// the Client that opened it, which must outlive it.
class SolveSession {
 public:
  ~SolveSession();
  SolveSession(const SolveSession&) = delete;
  SolveSession& operator=(const SolveSession&) = delete;

  /// Sends one target and waits for its answer.
  SolveResult Solve(const Pose2& target);
  /// Sends a request the caller built (its own current_states, objective or follow) and waits
  /// for its answer. The session fills in its obstacles (map_id or the inline grid).
  SolveResult Solve(v1::SolveRequest request);
  /// Sends one target without waiting. @return false when the stream is broken (Receive then
  /// returns its status).
  bool Send(const Pose2& target);
  /// Send() of a request the caller built; the session fills in its obstacles.
  bool Send(v1::SolveRequest request);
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
  // Send and Solve of a request whose obstacles are filled in.
  bool SendFilled(v1::SolveRequest request);
  SolveResult SolveFilled(v1::SolveRequest request);
  grpc::Status FinishStream();
  // Recovers a stream that ended with MAP_NOT_FOUND as recovery_ says: uploads the map or
  // switches to the inline grid, reopens and resends the unanswered targets.
  bool Recover(const grpc::Status& status);

  Client& client_;
  ObstacleMap map_;
  SolveSettings settings_;
  Deadline deadline_;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::SolveRequest, v1::SolveResponse>> stream_;
  std::deque<v1::SolveRequest> pending_;  // sent, unanswered, oldest first
  MapRecovery recovery_;
  bool broken_ = false;    // a Read or Write failed: the stream has ended
  bool finished_ = false;  // Finish was called on the current stream
  grpc::Status final_status_;
};

}  // namespace densik

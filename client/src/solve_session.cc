#include "densik/solve_session.h"

#include <grpcpp/client_context.h>

#include <algorithm>
#include <utility>

#include "densik/client.h"
#include "densik/wire/solve_request.h"

namespace densik {

SolveSession::SolveSession(Client& client, ObstacleMap map, SolveSettings settings,
                           Deadline deadline)
    : client_(client),
      map_(std::move(map)),
      settings_(std::move(settings)),
      deadline_(deadline),
      recovery_(map_) {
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
  return SendFilled(wire::MakeSolveRequest(target, map_, settings_));
}

bool SolveSession::Send(v1::SolveRequest request) {
  wire::FillObstacles(map_, &request);
  return SendFilled(std::move(request));
}

bool SolveSession::SendFilled(v1::SolveRequest request) {
  pending_.push_back(std::move(request));
  if (broken_ || finished_) return false;
  if (!stream_->Write(pending_.back())) broken_ = true;
  return !broken_;
}

SolveResult SolveSession::Solve(const Pose2& target) {
  return SolveFilled(wire::MakeSolveRequest(target, map_, settings_));
}

SolveResult SolveSession::Solve(v1::SolveRequest request) {
  wire::FillObstacles(map_, &request);
  return SolveFilled(std::move(request));
}

SolveResult SolveSession::SolveFilled(v1::SolveRequest request) {
  if (!pending_.empty()) {
    return SolveResult{grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                    "SolveSession::Solve: answers are outstanding; Receive them"),
                       {},
                       v1::OUTCOME_UNSPECIFIED,
                       false};
  }
  SendFilled(std::move(request));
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
      result.map_uploaded = recovery_.engaged();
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
                       recovery_.engaged()};
  }
}

bool SolveSession::Recover(const grpc::Status& status) {
  if (pending_.empty()) return false;
  MapRecovery::Step step = recovery_.AfterAttempt(status);
  if (step == MapRecovery::Step::kFinish) return false;
  if (step == MapRecovery::Step::kUpload) {
    const Deadline upload_deadline =
        std::min(deadline_, std::chrono::system_clock::now() + client_.options().timeout);
    step =
        recovery_.AfterUpload(client_.Upload(*client_.upload_stub_, map_, upload_deadline).status);
  }
  if (step == MapRecovery::Step::kSendInline) {
    map_ = map_.WithTransfer(MapTransfer::kInline);
    for (v1::SolveRequest& request : pending_) wire::FillObstacles(map_, &request);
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

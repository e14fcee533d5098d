#include "path_follower.h"

namespace densik::loadtest {

PathFollower::PathFollower(const SolveSettings& settings, bool follow)
    : settings_(settings), objective_(settings.objective), follow_(follow) {
  if (!settings.current_states.empty()) start_ = settings.current_states;
  settings_.current_states.clear();
  settings_.objective = v1::OBJECTIVE_UNSPECIFIED;
}

void PathFollower::StartPath() {
  present_ = start_;
  stream_follows_ = false;
}

v1::SolveRequest PathFollower::Request(const Pose2& target) const {
  v1::SolveRequest request = MakeSolveRequest(target, ObstacleMap{}, settings_);
  request.set_follow(follow_);
  if (!present_) return request;  // nothing to start from: solved on its own
  request.mutable_options()->set_objective(objective_);
  if (!stream_follows_) {
    request.mutable_current_states()->Add(present_->begin(), present_->end());
  }
  return request;
}

void PathFollower::Answer(const SolveResult& result, double latency_us, PathTally& tally) {
  tally.Add(present_, result, latency_us);
  if (!result.ok() || !result.solution.converged) return;  // the arm stays where it is
  present_ = result.solution.states;
  stream_follows_ = follow_;
}

}  // namespace densik::loadtest

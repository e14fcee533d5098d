// SolveStream's follow mode: the stream remembers the configuration the arm moved to (its last
// converged answer; with plan_transition, the last one with a safe order) and gives it to every
// later request that names no present configuration.
#pragma once

#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::server {

class StreamFollow {
 public:
  /// Before a request is solved: a request with `follow` turns following on for the rest of
  /// the stream; while following, a request without current_states gets the remembered ones.
  void Apply(v1::SolveRequest* request) {
    following_ = following_ || request->follow();
    if (following_ && request->current_states().empty() && !states_.empty()) {
      *request->mutable_current_states() = states_;
    }
  }

  /// After a request was answered: a converged answer is where the arm goes, unless it was
  /// planned and has no safe order (then the arm stays).
  void Record(const v1::SolveResponse& response) {
    const bool planned_unsafe = response.transition_status() != v1::TRANSITION_STATUS_UNSPECIFIED &&
                                response.transition_status() != v1::TRANSITION_SAFE;
    if (following_ && response.converged() && !planned_unsafe) states_ = response.states();
  }

 private:
  bool following_ = false;
  google::protobuf::RepeatedField<int32_t> states_;
};

}  // namespace densik::server

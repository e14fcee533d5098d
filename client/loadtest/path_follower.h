// One stream's controller on a path (densik-loadtest --paths): builds each waypoint's request
// and moves the arm to every converged answer.
//
// With --follow the server follows (SolveRequest.follow on every request): a request names no
// current_states once the stream has a converged answer, which the server then fills in. A
// stream cannot forget what it follows, so every path gets its own stream. Until the stream
// has a converged answer the request carries the present configuration itself (--current), or
// none and the objective unspecified: OBJECTIVE_FEWEST_SWITCHES needs current_states, and a
// path's first waypoint is solved on its own, as densik-sim --paths does. Without --follow
// every request carries the present configuration itself.
#pragma once

#include <optional>
#include <vector>

#include "densik/client.h"
#include "path_tally.h"

namespace densik::loadtest {

class PathFollower {
 public:
  /// @param settings every request's; their current_states are where each path starts (none
  ///        when empty) and their objective applies once the arm's configuration is known.
  PathFollower(const SolveSettings& settings, bool follow);

  /// A new path on a new stream: the arm back at the start.
  void StartPath();
  /// The request for the next waypoint (obstacles filled in by the session).
  v1::SolveRequest Request(const Pose2& target) const;
  /// Records the answer to the last request in `tally` and moves the arm when it converged.
  void Answer(const SolveResult& result, double latency_us, PathTally& tally);

 private:
  SolveSettings settings_;  // without current_states
  std::optional<std::vector<int>> start_;
  v1::Objective objective_;
  bool follow_;
  std::optional<std::vector<int>> present_;  // the arm's configuration, when known
  bool stream_follows_ = false;              // the stream holds a converged answer (with follow_)
};

}  // namespace densik::loadtest

// The transition plans of one query (SolveOptions.plan_transition): every plan starts at the
// arm's present configuration; the last one is remembered, so that the answer a search
// accepted for its safe transition is not planned again.
#pragma once

#include <chrono>
#include <optional>
#include <span>
#include <vector>

#include "densik/manipulator.h"
#include "densik/sectors.h"
#include "densik/transition.h"

namespace densik::server {

class TransitionPlans {
 public:
  /// Switch motions one plan may check.
  static constexpr int64_t kMaxMotions = 4096;
  /// Per plan of a SolvePath, which plans many candidates per waypoint.
  static constexpr int64_t kPathMaxMotions = 512;

  /// `obstacles` nullptr = free space. Plans end by `deadline` at the latest.
  TransitionPlans(const ObstacleField* obstacles, const Manipulator& manipulator,
                  std::span<const int> present, const Pose2& base,
                  std::chrono::steady_clock::time_point deadline)
      : obstacles_(obstacles),
        manipulator_(manipulator),
        present_(present),
        base_(base),
        deadline_(deadline) {}

  /// The plan from the present configuration to `states`.
  const Transition& To(std::span<const int> states) {
    if (last_ &&
        std::equal(states.begin(), states.end(), last_states_.begin(), last_states_.end())) {
      return *last_;
    }
    TransitionOptions options;
    options.max_motions = kMaxMotions;
    if (deadline_ != std::chrono::steady_clock::time_point::max()) {
      options.time_budget = std::max(std::chrono::nanoseconds(1),
                                     std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         deadline_ - std::chrono::steady_clock::now()));
    }
    last_states_.assign(states.begin(), states.end());
    last_ = PlanTransition(obstacles_, manipulator_, present_, states, base_, options);
    return *last_;
  }

  bool Safe(std::span<const int> states) { return To(states).status == TransitionStatus::kSafe; }

 private:
  const ObstacleField* obstacles_;
  const Manipulator& manipulator_;
  std::span<const int> present_;
  Pose2 base_;
  std::chrono::steady_clock::time_point deadline_;
  std::optional<Transition> last_;
  std::vector<int> last_states_;
};

}  // namespace densik::server

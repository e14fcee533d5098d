// The Solution of a configuration a search found collision-free on its way (search.cc and
// fewest_switches.cc): frames, end pose and error from the states, no collision test again.
#pragma once

#include <vector>

#include "densik/manipulator.h"
#include "densik/solver.h"

namespace densik::internal {

inline Solution FoundSolution(const Manipulator& manipulator, const std::vector<int>& states,
                              const Pose2& target, const SolveOptions& options) {
  Solution s;
  s.states = states;
  s.frames = manipulator.ForwardKinematics(states, options.base.value_or(manipulator.base()));
  s.end_effector = s.frames.back();
  s.error = PoseError(s.end_effector, target, options.length_scale_squared);
  s.collision_free = true;
  s.first_colliding_module = -1;
  s.converged = s.error <= options.tolerance;
  return s;
}

}  // namespace densik::internal

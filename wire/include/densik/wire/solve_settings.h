// The options a client sends with each solve (densik::SolveSettings).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "densik/se2.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// Options of a solve, sent with each request. Defaults are the server's.
struct SolveSettings {
  std::string manipulator;  ///< Empty = the server's default manipulator.
  Avoidance avoidance = Avoidance::kABC;
  /// On the error of eq. 15, length units; >= 0. Unset: the manipulator's default
  /// (Manipulator.default_tolerance; 0.2 for the built-in arms).
  std::optional<double> tolerance;
  bool outside_occupied = false;  ///< Whether space outside the grid is occupied.
  /// The arm's base in the map frame for these solves (an arm on a mobile robot); unset: the
  /// manipulator's.
  std::optional<Pose2> base;
  /// Search preset: UNSPECIFIED = the server's default (see densik-server --default-preset).
  v1::SearchPreset preset = v1::SEARCH_PRESET_UNSPECIFIED;
  /// UNSPECIFIED = the preset's mode.
  v1::SearchMode search_mode = v1::SEARCH_MODE_UNSPECIFIED;
  /// Explicit search parameters; unset = the preset's (see SolveOptions in the proto).
  std::optional<int> beam_width;
  std::optional<int64_t> node_budget;
  std::optional<double> time_budget_ms;
  /// The arm's present configuration, one state per module (empty = none): answers count
  /// their switches against it (SolveResult::switches).
  std::vector<int> current_states;
  /// OBJECTIVE_FEWEST_SWITCHES: the converged configuration that changes the fewest modules
  /// from current_states (which it needs).
  v1::Objective objective = v1::OBJECTIVE_UNSPECIFIED;
  /// Plan a safe order of switches from current_states (which it needs) to each answer.
  bool plan_transition = false;
};

}  // namespace densik::wire

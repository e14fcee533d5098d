// Greedy "breadth-first search" inverse kinematics with obstacle avoidance (paper sections 3
// and 5, eqs. 8-13).
#pragma once

#include <chrono>
#include <cstddef>
#include <optional>
#include <vector>

#include "densik/manipulator.h"
#include "densik/se2.h"
#include "densik/section_densities.h"
#include "densik/sectors.h"

namespace densik {

/// Default convergence tolerance on the error of eq. 15 (two grid cells).
inline constexpr double kDefaultTolerance = 0.2;

/// Options of one solve. Defaults are the paper's.
struct SolveOptions {
  Avoidance avoidance = Avoidance::kABC;
  /// A solution converges when it is collision-free and its error is at most this (>= 0).
  double tolerance = kDefaultTolerance;
  SectorWeights weights;
  /// L^2 of eq. 15.
  double length_scale_squared = kDefaultLengthScaleSquared;
  /// The arm's base in the world (map) frame for this query, e.g. an arm on a mobile robot;
  /// unset: the manipulator's. Densities are relative to the base, so moving it rebuilds
  /// nothing; obstacles, frames and the end pose stay in the world frame.
  std::optional<Pose2> base;
};

/// The answer to one inverse-kinematics query.
struct Solution {
  std::vector<int> states;    ///< One state index per module, base first.
  std::vector<Pose2> frames;  ///< World distal frame of each module, base first.
  Pose2 end_effector;         ///< World pose of the last distal frame.
  double error = 0.0;         ///< Eq. 15 between end_effector and the target.
  /// No module body enters an occupied cell (exact test, edge rule). Always true without
  /// obstacles.
  bool collision_free = true;
  int first_colliding_module = -1;  ///< Base-first index of the first colliding module, or -1.
  bool converged = false;           ///< collision_free and error <= tolerance.
  std::chrono::nanoseconds solve_time{0};
};

/// Solves inverse kinematics for one manipulator on its section densities.
///
/// Modules are fixed base to tip. For module i < P - 1 each state S is scored by
/// K_o^S * rho_{i+1,P}(H^{-1} H_d) (eq. 13; K_o = 1 without avoidance, eq. 10), where H is the
/// candidate's distal frame; the best score wins, ties going to the lower obstacle strength,
/// then to the distal end nearer the target (by more than 1e-9 squared units), then to the
/// lower state index. The last module takes the state of least error among those whose body
/// is collision-free (any state when none is).
///
/// The solver holds references: the manipulator and densities must outlive it. Solve is const
/// and thread-safe.
class Solver {
 public:
  /// @throws std::invalid_argument when the densities were not built for this manipulator.
  Solver(const Manipulator& manipulator, const SectionDensities& densities);

  /// @param target desired end-effector pose (world frame).
  /// @param obstacles the obstacle field prepared for this manipulator, or nullptr for free
  ///        space.
  /// @throws std::invalid_argument on a non-finite target or base, a negative tolerance or an
  /// obstacle
  ///         field prepared for another number of modules.
  Solution Solve(const Pose2& target, const ObstacleField* obstacles = nullptr,
                 const SolveOptions& options = {}) const;

  const Manipulator& manipulator() const { return manipulator_; }
  const SectionDensities& densities() const { return densities_; }

 private:
  const Manipulator& manipulator_;
  const SectionDensities& densities_;
  size_t max_states_ = 0;  // most states of any module: the size of the solve's scratch space
  // The distinct rows of state transforms, max_states_ wide, and per module the row of its
  // states' transforms. A module's ModuleState also holds its body, so its transforms are a
  // cache line apart; here a row of five takes three lines, and equal modules (paper-17's)
  // share one row, which matters when a solve finds the caches cold.
  std::vector<Pose2> transforms_;
  std::vector<size_t> transform_row_;  // per module
  std::vector<size_t> num_states_;     // per module
};

}  // namespace densik

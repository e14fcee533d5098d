// Discretely-actuated modules: the building blocks of a manipulator.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "densik/se2.h"

namespace densik {

/// One discrete state of a module.
struct ModuleState {
  /// Rigid transform from the module's proximal frame to its distal frame.
  Pose2 transform;
  /// The module's body for collision checking: a polyline in the proximal frame (width
  /// negligible). At least one point; a single point means a body of no extent.
  std::vector<Eigen::Vector2d> body;
};

/// A module: a finite list of discrete states. Any actuation fits (revolute, prismatic,
/// parallel platform, a discretized continuous actuator): only the transforms and bodies count.
struct Module {
  std::string kind;  ///< Human-readable description, e.g. "revolute 5 x 18deg, length 1".
  std::vector<ModuleState> states;

  /// Largest distance from the proximal origin to any distal origin or body point.
  double Reach() const;
  /// True when both modules have the same states (transforms and bodies), in the same order.
  bool SameStatesAs(const Module& other, double tolerance = 1e-12) const;
};

/// A revolute module: state s rotates the joint by angle_s, then translates `length` along
/// the new x axis. The body is the straight segment from the joint to the distal origin.
/// @param num_states number of equally spaced states (>= 1).
/// @param step_radians angle between consecutive states; the states are symmetric about 0:
///        angle_s = (s - (num_states - 1) / 2) * step_radians.
/// @param length module length (> 0).
/// @throws std::invalid_argument on a bad parameter.
Module MakeRevoluteModule(int num_states, double step_radians, double length = 1.0);

}  // namespace densik

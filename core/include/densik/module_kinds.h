// Module kinds beyond the count-and-step revolute module of module.h: revolute modules with
// any list of angles, prismatic, fixed, binary and custom modules. Each builds the plain
// Module (states with transforms and bodies) that the densities and the collision test use.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "densik/module.h"
#include "densik/se2.h"

namespace densik {

/// One state of a fixed, binary or custom module as given by its author.
struct StateSpec {
  /// Proximal-to-distal transform.
  Pose2 transform;
  /// Body polyline in the proximal frame; without one, the segment from the proximal origin
  /// to the distal origin.
  std::optional<std::vector<Eigen::Vector2d>> body;
};

/// A revolute module with the given joint angles: state s rotates by angles[s], then
/// translates `length` along the new x axis. Body: the segment from the joint to the distal
/// origin. MakeRevoluteModule(n, step, length) is this with n equally spaced angles.
/// @throws std::invalid_argument on no angle, a non-finite angle or a length that is not
///         positive and finite.
Module MakeRevoluteModuleFromAngles(const std::vector<double>& angles_radians, double length);

/// A prismatic module sliding along the unit direction at `axis_radians` from the proximal x
/// axis: state s translates by extensions[s] along it without rotating. Body: the segment
/// from the proximal to the distal origin.
/// @throws std::invalid_argument on no extension, a negative or non-finite extension or a
///         non-finite axis.
Module MakePrismaticModule(double axis_radians, const std::vector<double>& extensions);
/// As above with the axis as a direction vector (normalized; must be finite and non-zero).
Module MakePrismaticModule(const Eigen::Vector2d& axis, const std::vector<double>& extensions);

/// A module of one state: a rigid link.
/// @throws std::invalid_argument as MakeCustomModule.
Module MakeFixedModule(const StateSpec& state);

/// A binary module: two states (e.g. a retracted and an extended actuator).
/// @throws std::invalid_argument as MakeCustomModule.
Module MakeBinaryModule(const StateSpec& first, const StateSpec& second);

/// A module of any states (e.g. a variable-geometry truss).
/// @param kind the description stored in Module::kind.
/// @throws std::invalid_argument on no state, a non-finite transform, or a body that is given
///         but has no point or a non-finite point.
Module MakeCustomModule(const std::vector<StateSpec>& states, std::string kind = "custom");

}  // namespace densik

// A manipulator with the settings that go with its size: the density grid, the solve
// tolerance, the sectors and the error's length scale, all scaled with its modules.
#pragma once

#include <string>

#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/sectors.h"
#include "densik/solver.h"

namespace densik {

/// The characteristic length of a manipulator's modules: the mean of Module::Reach() over the
/// modules whose reach is not zero (a fixed zero-length link says nothing about the arm's
/// size), or 1 when none has any. The paper's defaults are stated per unit module length;
/// multiplying them by this keeps an arm's grid, tolerance and sectors the same number of
/// module lengths whatever its unit. The mean is a running mean, exact when every module has
/// the same reach: the paper's arm gives exactly 1, and the same arm at 0.1 per module
/// exactly 0.1.
double LengthScale(const Manipulator& manipulator);

/// The settings that scale with the arm.
struct ArmSettings {
  DensityGridSpec density;               ///< Cell size 0.1 x scale, 60 orientation bins.
  double tolerance = kDefaultTolerance;  ///< 0.2 x scale: two density cells.
  SectorSpec sectors;                    ///< Arms of the crosses B and C: 0.1 and 0.2 x scale.
  /// L^2 of eq. 15, 0.1 x scale^2: one radian of orientation error weighs as much as
  /// sqrt(0.1) module lengths of position error.
  double length_scale_squared = kDefaultLengthScaleSquared;
};

/// The paper's defaults scaled by `length_scale` (> 0 and finite); for 1, the paper's own.
/// @throws std::invalid_argument on a bad scale.
ArmSettings ScaledArmSettings(double length_scale);

/// A manipulator and its settings: what a service needs to build its densities and answer
/// its queries.
struct ArmModel {
  Manipulator manipulator;
  ArmSettings settings;
  /// Unit of every length in the model ("m" for arms read from files; empty for the built-in
  /// arms, whose lengths count unit modules).
  std::string length_unit;

  /// The paper's solve options with this arm's tolerance and length scale.
  SolveOptions DefaultSolveOptions() const;
};

/// An arm model with the defaults scaled by LengthScale(manipulator).
ArmModel MakeArmModel(Manipulator manipulator, std::string length_unit = "");

}  // namespace densik

// A manipulator and its densities described in a densik.v1.Manipulator (GetManipulator,
// ListManipulators).
#pragma once

#include <string>

#include "densik/arm_model.h"
#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// Describes a manipulator, its settings (tolerance, sectors, L^2), its length unit and its
/// densities.
void FromManipulator(const Manipulator& manipulator, const ArmSettings& settings,
                     const std::string& length_unit, const SectionDensities& densities,
                     bool is_default, v1::Manipulator* out);

}  // namespace densik::wire

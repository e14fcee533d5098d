// A manipulator and its densities described in a densik.v1.Manipulator (GetManipulator,
// ListManipulators).
#pragma once

#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// Describes a manipulator and its densities.
void FromManipulator(const Manipulator& manipulator, const SectionDensities& densities,
                     bool is_default, v1::Manipulator* out);

}  // namespace densik::wire

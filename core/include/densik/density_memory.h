// What the density functions of a manipulator will take in memory, known before building
// them, so that a service can refuse a grid too fine for its memory instead of running out.
#pragma once

#include <cstddef>

#include "densik/density.h"
#include "densik/manipulator.h"

namespace densik {

/// An upper bound of SectionDensities::Build(manipulator, spec).memory_bytes(), computed in
/// milliseconds without building: the build's moves of mass are followed per orientation bin
/// as a convex bound of the cells that may hold mass (its support function, which turning
/// does not inflate), and each function is bounded by the box over its occupied bins times
/// their number, at two bytes a cell and bin. Mirror folding is ignored, so the bound is about
/// twice the actual size for mirror-symmetric arms (the paper's) and close to it otherwise.
/// Saturates at SIZE_MAX for grids beyond any memory.
/// @throws std::invalid_argument on a bad grid spec.
size_t EstimateDensityMemoryBytes(const Manipulator& manipulator, const DensityGridSpec& spec);

}  // namespace densik

// The arithmetic of a density grid that the density function and its build share.
#pragma once

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "densik/density_function.h"

namespace densik::internal {

inline void ValidateSpec(const DensityGridSpec& spec) {
  if (!(spec.cell_size > 0.0) || !std::isfinite(spec.cell_size)) {
    throw std::invalid_argument("density grid: cell_size must be positive and finite");
  }
  if (spec.orientation_bins < 1) {
    throw std::invalid_argument("density grid: orientation_bins must be >= 1");
  }
}

inline double BinWidth(const DensityGridSpec& spec) {
  return 2.0 * std::numbers::pi / spec.orientation_bins;
}

}  // namespace densik::internal

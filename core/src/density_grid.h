// The arithmetic of a density grid that the density function and its build share.
#pragma once

#include <cmath>
#include <cstdint>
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

// Fractions this close to a whole cell or bin are snapped to it, so that transforms which land
// exactly on a cell or bin centre (18-degree joints on 6-degree bins) do not smear a rounding
// error's worth of mass into the neighbouring bin, which would fill the empty teeth of the
// orientation comb. The build and its memory estimate must snap alike.
inline constexpr double kSnap = 1e-9;

// A whole number of cells (or bins) plus the fraction beyond it, in [0, 1).
template <typename Whole>
struct Split {
  Whole whole;
  double fraction;
};

template <typename Whole>
inline Split<Whole> SplitCoordinate(double u) {
  double whole = std::floor(u);
  double fraction = u - whole;
  if (fraction < kSnap) {
    fraction = 0.0;
  } else if (fraction > 1.0 - kSnap) {
    whole += 1.0;
    fraction = 0.0;
  }
  return {static_cast<Whole>(whole), fraction};
}

}  // namespace densik::internal

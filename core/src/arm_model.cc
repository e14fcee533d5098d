#include "densik/arm_model.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace densik {

double LengthScale(const Manipulator& manipulator) {
  double mean = 0.0;
  int count = 0;
  for (const Module& module : manipulator.modules()) {
    const double reach = module.Reach();
    if (reach == 0.0) continue;
    ++count;
    mean += (reach - mean) / count;  // adds exactly nothing when reach equals the mean
  }
  return count > 0 ? mean : 1.0;
}

ArmSettings ScaledArmSettings(double length_scale) {
  if (!(length_scale > 0.0) || !std::isfinite(length_scale)) {
    throw std::invalid_argument("arm settings: the length scale must be positive and finite");
  }
  const ArmSettings paper;
  ArmSettings scaled;
  scaled.density.cell_size = paper.density.cell_size * length_scale;
  scaled.density.orientation_bins = paper.density.orientation_bins;
  scaled.tolerance = paper.tolerance * length_scale;
  scaled.sectors.b_arm = paper.sectors.b_arm * length_scale;
  scaled.sectors.c_arm = paper.sectors.c_arm * length_scale;
  scaled.length_scale_squared = paper.length_scale_squared * length_scale * length_scale;
  return scaled;
}

SolveOptions ArmModel::DefaultSolveOptions() const {
  SolveOptions options;
  options.tolerance = settings.tolerance;
  options.length_scale_squared = settings.length_scale_squared;
  return options;
}

ArmModel MakeArmModel(Manipulator manipulator, std::string length_unit) {
  const ArmSettings settings = ScaledArmSettings(LengthScale(manipulator));
  return ArmModel{std::move(manipulator), settings, std::move(length_unit)};
}

}  // namespace densik

#include "densik/module.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace densik {

double Module::Reach() const {
  double reach = 0.0;
  for (const ModuleState& state : states) {
    reach = std::max(reach, state.transform.translation().norm());
    for (const Eigen::Vector2d& p : state.body) reach = std::max(reach, p.norm());
  }
  return reach;
}

bool Module::SameStatesAs(const Module& other, double tolerance) const {
  if (states.size() != other.states.size()) return false;
  for (size_t s = 0; s < states.size(); ++s) {
    const ModuleState& a = states[s];
    const ModuleState& b = other.states[s];
    if (std::abs(a.transform.x() - b.transform.x()) > tolerance ||
        std::abs(a.transform.y() - b.transform.y()) > tolerance ||
        std::abs(WrapAngle(a.transform.theta() - b.transform.theta())) > tolerance ||
        a.body.size() != b.body.size()) {
      return false;
    }
    for (size_t i = 0; i < a.body.size(); ++i) {
      if ((a.body[i] - b.body[i]).norm() > tolerance) return false;
    }
  }
  return true;
}

Module MakeRevoluteModule(int num_states, double step_radians, double length) {
  if (num_states < 1) throw std::invalid_argument("revolute module: num_states must be >= 1");
  if (!(length > 0.0) || !std::isfinite(length)) {
    throw std::invalid_argument("revolute module: length must be positive and finite");
  }
  if (!std::isfinite(step_radians)) {
    throw std::invalid_argument("revolute module: step must be finite");
  }
  Module module;
  std::ostringstream kind;
  kind << "revolute " << num_states << " x " << step_radians * 180.0 / std::numbers::pi
       << "deg, length " << length;
  module.kind = kind.str();
  const double middle = 0.5 * (num_states - 1);
  for (int s = 0; s < num_states; ++s) {
    const double angle = (s - middle) * step_radians;
    const Pose2 joint(0.0, 0.0, angle);
    ModuleState state;
    state.transform = joint * Pose2(length, 0.0, 0.0);
    state.body = {Eigen::Vector2d::Zero(), state.transform.translation()};
    module.states.push_back(std::move(state));
  }
  return module;
}

}  // namespace densik

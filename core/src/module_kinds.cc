#include "densik/module_kinds.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace densik {
namespace {

bool Finite(const Pose2& t) {
  return std::isfinite(t.x()) && std::isfinite(t.y()) && std::isfinite(t.theta());
}

// The default body: the straight segment from the proximal origin to the distal origin.
std::vector<Eigen::Vector2d> SegmentBody(const Pose2& transform) {
  return {Eigen::Vector2d::Zero(), transform.translation()};
}

ModuleState MakeState(const StateSpec& spec, const std::string& kind) {
  if (!Finite(spec.transform)) throw std::invalid_argument(kind + ": non-finite transform");
  ModuleState state;
  state.transform = spec.transform;
  if (!spec.body) {
    state.body = SegmentBody(spec.transform);
    return state;
  }
  if (spec.body->empty()) throw std::invalid_argument(kind + ": a body has no point");
  for (const Eigen::Vector2d& p : *spec.body) {
    if (!p.allFinite()) throw std::invalid_argument(kind + ": non-finite body point");
  }
  state.body = *spec.body;
  return state;
}

std::string Degrees(double radians) {
  std::ostringstream out;
  out << radians * 180.0 / std::numbers::pi;
  return out.str();
}

}  // namespace

Module MakeRevoluteModuleFromAngles(const std::vector<double>& angles_radians, double length) {
  if (angles_radians.empty()) throw std::invalid_argument("revolute module: needs an angle");
  if (!(length > 0.0) || !std::isfinite(length)) {
    throw std::invalid_argument("revolute module: length must be positive and finite");
  }
  Module module;
  std::ostringstream kind;
  kind << "revolute {";
  for (size_t s = 0; s < angles_radians.size(); ++s) {
    const double angle = angles_radians[s];
    if (!std::isfinite(angle)) throw std::invalid_argument("revolute module: non-finite angle");
    kind << (s ? ", " : "") << Degrees(angle);
    ModuleState state;
    // The same composition as the count-and-step module, so equal angles give equal states.
    state.transform = Pose2(0.0, 0.0, angle) * Pose2(length, 0.0, 0.0);
    state.body = SegmentBody(state.transform);
    module.states.push_back(std::move(state));
  }
  kind << "}deg, length " << length;
  module.kind = kind.str();
  return module;
}

Module MakePrismaticModule(double axis_radians, const std::vector<double>& extensions) {
  if (!std::isfinite(axis_radians)) {
    throw std::invalid_argument("prismatic module: non-finite axis");
  }
  return MakePrismaticModule(Eigen::Vector2d(std::cos(axis_radians), std::sin(axis_radians)),
                             extensions);
}

Module MakePrismaticModule(const Eigen::Vector2d& axis, const std::vector<double>& extensions) {
  if (!axis.allFinite() || axis.norm() == 0.0) {
    throw std::invalid_argument("prismatic module: the axis must be finite and non-zero");
  }
  if (extensions.empty()) throw std::invalid_argument("prismatic module: needs an extension");
  const Eigen::Vector2d direction = axis.normalized();
  Module module;
  std::ostringstream kind;
  kind << "prismatic along (" << direction.x() << ", " << direction.y() << "), extensions {";
  for (size_t s = 0; s < extensions.size(); ++s) {
    const double e = extensions[s];
    if (!(e >= 0.0) || !std::isfinite(e)) {
      throw std::invalid_argument("prismatic module: extensions must be >= 0 and finite");
    }
    kind << (s ? ", " : "") << e;
    ModuleState state;
    state.transform = Pose2(e * direction.x(), e * direction.y(), 0.0);
    state.body = SegmentBody(state.transform);
    module.states.push_back(std::move(state));
  }
  kind << "}";
  module.kind = kind.str();
  return module;
}

Module MakeFixedModule(const StateSpec& state) { return MakeCustomModule({state}, "fixed"); }

Module MakeBinaryModule(const StateSpec& first, const StateSpec& second) {
  return MakeCustomModule({first, second}, "binary");
}

Module MakeCustomModule(const std::vector<StateSpec>& states, std::string kind) {
  if (states.empty()) throw std::invalid_argument(kind + " module: needs a state");
  Module module;
  for (const StateSpec& spec : states) module.states.push_back(MakeState(spec, kind + " module"));
  module.kind = std::move(kind);
  return module;
}

}  // namespace densik

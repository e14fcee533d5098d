// A serial chain of discretely-actuated modules and its forward kinematics.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "densik/module.h"
#include "densik/se2.h"

namespace densik {

/// A planar serial manipulator: modules from base (index 0) to tip, each module's proximal
/// frame attached to the previous module's distal frame, the first to `base`.
class Manipulator {
 public:
  /// @throws std::invalid_argument when there is no module or a module has no state.
  Manipulator(std::string name, std::vector<Module> modules, Pose2 base = Pose2());

  const std::string& name() const { return name_; }
  const std::vector<Module>& modules() const { return modules_; }
  const Module& module(int i) const { return modules_[static_cast<size_t>(i)]; }
  int num_modules() const { return static_cast<int>(modules_.size()); }
  const Pose2& base() const { return base_; }
  /// True when every module has the same states as the first (eq. 7 applies).
  bool identical_modules() const { return identical_modules_; }
  /// Sum of the modules' reaches: no configuration ends farther than this from the base.
  /// Computed once (every served solve classifies its target against it).
  double Reach() const { return reach_; }

  /// True when `states` holds one valid state index per module.
  bool ValidStates(std::span<const int> states) const;

  /// Distal frame of every module, base first, in the world frame.
  /// @throws std::invalid_argument when `states` is not valid.
  std::vector<Pose2> ForwardKinematics(std::span<const int> states) const;
  /// As above, the first module attached to `base` instead of the manipulator's base.
  std::vector<Pose2> ForwardKinematics(std::span<const int> states, const Pose2& base) const;

  /// World-frame end-effector pose (the last module's distal frame).
  Pose2 EndEffector(std::span<const int> states) const;

 private:
  std::string name_;
  std::vector<Module> modules_;
  Pose2 base_;
  bool identical_modules_ = false;
  double reach_ = 0.0;
};

/// A 64-bit digest of everything the density functions depend on: every module's state
/// transforms and bodies, in order. Equal manipulators give equal fingerprints on every
/// platform; different ones differ with overwhelming probability. The name and base are not
/// included (densities are relative to the base).
uint64_t ModelFingerprint(const Manipulator& manipulator);

/// Name of the default manipulator.
inline constexpr const char* kPaperManipulatorName = "paper-17";

/// The paper's manipulator: `num_modules` identical unit-length revolute modules with 5 states
/// {-36, -18, 0, 18, 36} degrees, base at the origin facing +x. Named "paper-17" for 17
/// modules, "paper-P" otherwise.
Manipulator MakePaperManipulator(int num_modules = 17);

}  // namespace densik

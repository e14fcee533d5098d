// Safe reconfiguration: an order in which to switch the modules that differ between the
// present configuration and an answer, such that every intermediate configuration is
// collision-free and so is every switch's own motion.
//
// The motion of one switch (docs/DESIGN.md, "Safe reconfiguration"): the switching module's
// distal frame moves from state a to state b along the screw motion of the plane (a rotation
// about one fixed point by the difference of the two states' angles, or a translation when
// they are equal), carrying the rest of the chain rigidly. The module's own body moves with its
// distal frame when it is rigid in that frame (a revolute link); otherwise (a prismatic link)
// each body point moves in a straight line in the proximal frame. The motion is checked with
// the exact body-versus-cell test at samples so close that no body point moves more than a
// quarter of a grid cell from one sample to the next, and so is the chord each body point
// traces between samples: the bodies at two samples and the chords between them bound the
// strip swept in between, which is narrower than a cell, so that a cell the motion enters is
// found (up to the arc's bulge beyond its chord, below a thousandth of a cell).
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/sectors.h"

namespace densik {

/// One switch of a transition.
struct Switch {
  int module = 0;
  int from_state = 0;
  int to_state = 0;
  bool operator==(const Switch&) const = default;
};

/// What the planner established.
enum class TransitionStatus {
  /// `switches` is an order whose intermediate configurations and motions are collision-free.
  kSafe,
  /// No order of single switches is safe (proved): the start or the end collides, or every
  /// order meets a colliding configuration or motion.
  kNone,
  /// The budget ran out before an order was found or ruled out.
  kUndecided,
};

/// Bounds on one plan.
struct TransitionOptions {
  /// Most switch motions checked; 0 = no bound.
  int64_t max_motions = 4096;
  /// Wall-clock bound; 0 = none.
  std::chrono::nanoseconds time_budget{0};
};

struct Transition {
  TransitionStatus status = TransitionStatus::kUndecided;
  /// The order (kSafe only): switches applied one after the other, starting from `from`.
  std::vector<Switch> switches;
  /// Switch motions checked while planning.
  int64_t motions_checked = 0;
};

/// Plans the switches from `from` to `to` with the manipulator's first module attached to
/// `base`: a depth-first search over the sets of modules already switched (each set that leads
/// nowhere is remembered), the tip-side modules tried first.
/// @throws std::invalid_argument when either configuration is not valid for the manipulator.
Transition PlanTransition(const OccupancyGrid& grid, const Manipulator& manipulator,
                          std::span<const int> from, std::span<const int> to, const Pose2& base,
                          const TransitionOptions& options = {});

/// As above on the field's grid, the same verdicts sooner: bodies far from every occupied
/// cell are cleared by the field's distance map without tracing their cells. `field` nullptr:
/// free space (any order is safe).
Transition PlanTransition(const ObstacleField* field, const Manipulator& manipulator,
                          std::span<const int> from, std::span<const int> to, const Pose2& base,
                          const TransitionOptions& options = {});

/// Samples the motion of one switch is checked at (the end points excluded): the least count
/// such that no body point moves more than a quarter of `resolution` between samples.
int SwitchMotionSamples(const Manipulator& manipulator, std::span<const int> config, int module,
                        int to_state, double resolution);

/// The world-frame bodies of modules `module`..P-1 at fraction `t` in [0, 1] of switching
/// `module` from config[module] to `to_state` (one polyline per module), for tests and drawing.
std::vector<std::vector<Eigen::Vector2d>> SwitchMotionBodies(const Manipulator& manipulator,
                                                             std::span<const int> config,
                                                             int module, int to_state,
                                                             const Pose2& base, double t);

/// Whether the motion of switching `module` from config[module] to `to_state` enters an
/// occupied cell: the bodies at its SwitchMotionSamples (the end configurations not
/// included) and the chords their points trace from sample to sample (ends included).
bool SwitchMotionCollides(const OccupancyGrid& grid, const Manipulator& manipulator,
                          std::span<const int> config, int module, int to_state, const Pose2& base);

std::string_view TransitionStatusName(TransitionStatus status);

}  // namespace densik

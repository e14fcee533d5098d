#include "densik/transition.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_set>

#include <Eigen/LU>

#include "densik/collision.h"

namespace densik {

namespace {

using Clock = std::chrono::steady_clock;
using Points = std::vector<Eigen::Vector2d>;

const ModuleState& StateOf(const Manipulator& arm, int module, int state) {
  return arm.module(module).states[static_cast<size_t>(state)];
}

// Whether `body` moves with the module's distal frame from state a to state b.
bool RigidInDistalFrame(const ModuleState& a, const ModuleState& b) {
  if (a.body.size() != b.body.size()) return false;
  const Pose2 inv_a = a.transform.inverse();
  const Pose2 inv_b = b.transform.inverse();
  for (size_t j = 0; j < a.body.size(); ++j) {
    const Eigen::Vector2d pa = inv_a * a.body[j];
    const Eigen::Vector2d pb = inv_b * b.body[j];
    if ((pa - pb).norm() > 1e-9 * (1.0 + pa.norm())) return false;
  }
  return true;
}

// `points` lengthened to `size` by repeating its last point.
Points PaddedTo(const Points& points, size_t size) {
  Points out = points;
  out.resize(std::max(size, points.size()), points.back());
  return out;
}

// One switch's motion, with everything that does not depend on the fraction t precomputed.
class SwitchMotion {
 public:
  SwitchMotion(const Manipulator& arm, std::span<const int> config, int module, int to_state,
               const Pose2& base) {
    if (!arm.ValidStates(config) || module < 0 || module >= arm.num_modules() || to_state < 0 ||
        to_state >= static_cast<int>(arm.module(module).states.size())) {
      throw std::invalid_argument("switch motion: configuration, module or state not valid");
    }
    const std::vector<Pose2> frames = arm.ForwardKinematics(config, base);
    const ModuleState& a = StateOf(arm, module, config[static_cast<size_t>(module)]);
    const ModuleState& b = StateOf(arm, module, to_state);
    proximal_ = module == 0 ? base : frames[static_cast<size_t>(module - 1)];
    distal_a_ = frames[static_cast<size_t>(module)];
    SetScrew(a.transform, b.transform);
    rigid_ = RigidInDistalFrame(a, b);
    if (rigid_) {
      const Pose2 inv_a = a.transform.inverse();
      for (const Eigen::Vector2d& p : a.body) own_local_.push_back(inv_a * p);
    } else {
      own_from_ = PaddedTo(a.body, b.body.size());
      own_to_ = PaddedTo(b.body, a.body.size());
    }
    for (int j = module + 1; j < arm.num_modules(); ++j) {
      rest_frames_.push_back(distal_a_.Between(frames[static_cast<size_t>(j - 1)]));
      rest_bodies_.push_back(&StateOf(arm, j, config[static_cast<size_t>(j)]).body);
    }
  }

  // Interior samples for at most `step` of travel of any body point between samples.
  int Samples(double step) const {
    const double intervals = std::ceil(LongestPath() / step);
    if (!(intervals >= 1.0)) return 0;
    return static_cast<int>(std::min(intervals, 1e7)) - 1;
  }

  std::vector<Points> Bodies(double t) const {
    std::vector<Points> out;
    Bodies(t, &out);
    return out;
  }

  // The bodies at fraction t, written into `out` (its vectors reused: no allocation per sample).
  void Bodies(double t, std::vector<Points>* out) const {
    const Pose2 distal = distal_a_ * Screw(t);
    out->resize(rest_frames_.size() + 1);
    OwnBody(t, distal, &(*out)[0]);
    for (size_t k = 0; k < rest_frames_.size(); ++k) {
      const Pose2 frame = distal * rest_frames_[k];
      Points& world = (*out)[k + 1];
      world.clear();
      for (const Eigen::Vector2d& p : *rest_bodies_[k]) world.push_back(frame * p);
    }
  }

 private:
  // The screw motion taking the distal frame of state a to that of state b (in frame a): a
  // rotation by the difference of the two angles about the point it fixes, or a translation.
  void SetScrew(const Pose2& ta, const Pose2& tb) {
    const Pose2 delta = ta.Between(tb);
    angle_ = tb.theta() - ta.theta();
    shift_ = delta.translation();
    rotates_ = std::abs(angle_) > 1e-12;
    if (rotates_) {
      const Eigen::Matrix2d i_minus_r = Eigen::Matrix2d::Identity() - delta.rotation();
      centre_ = i_minus_r.inverse() * shift_;
    }
  }

  Pose2 Screw(double t) const {
    if (!rotates_) return Pose2(t * shift_.x(), t * shift_.y(), 0.0);
    const Pose2 turn(0.0, 0.0, t * angle_);
    const Eigen::Vector2d moved = centre_ - turn * centre_;
    return Pose2(moved.x(), moved.y(), t * angle_);
  }

  // The switching module's body in the world frame.
  void OwnBody(double t, const Pose2& distal, Points* world) const {
    world->clear();
    if (rigid_) {
      for (const Eigen::Vector2d& p : own_local_) world->push_back(distal * p);
      return;
    }
    for (size_t j = 0; j < own_from_.size(); ++j) {
      world->push_back(proximal_ * ((1.0 - t) * own_from_[j] + t * own_to_[j]));
    }
  }

  // Length of the longest path any body point travels during the switch.
  double LongestPath() const {
    double longest = 0.0;
    auto screw_path = [&](const Eigen::Vector2d& q) {
      return rotates_ ? std::abs(angle_) * (q - centre_).norm() : shift_.norm();
    };
    for (const Eigen::Vector2d& q : own_local_) longest = std::max(longest, screw_path(q));
    for (size_t j = 0; j < own_from_.size(); ++j) {
      longest = std::max(longest, (own_to_[j] - own_from_[j]).norm());
    }
    for (size_t k = 0; k < rest_frames_.size(); ++k) {
      for (const Eigen::Vector2d& p : *rest_bodies_[k]) {
        longest = std::max(longest, screw_path(rest_frames_[k] * p));
      }
    }
    return longest;
  }

  Pose2 proximal_;
  Pose2 distal_a_;
  double angle_ = 0.0;
  Eigen::Vector2d shift_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d centre_ = Eigen::Vector2d::Zero();
  bool rotates_ = false;
  bool rigid_ = true;
  Points own_local_;
  Points own_from_, own_to_;
  std::vector<Pose2> rest_frames_;
  std::vector<const Points*> rest_bodies_;
};

enum class MotionVerdict { kFree, kCollides, kCut };

// How far (length units) every point of `body` may move and stay clear of every occupied cell,
// by the field's distance map around the body's bounding circle; 0 when it is not cleared.
double BodySlack(const ObstacleField& field, const Points& body) {
  Eigen::Vector2d lo = body.front(), hi = body.front();
  for (const Eigen::Vector2d& p : body) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double slack =
      field.ClearRadiusCells(0.5 * (lo + hi)) * field.grid().resolution() - 0.5 * (hi - lo).norm();
  return slack > 0.0 ? slack : 0.0;
}

// The bodies at the samples of the motion and the chords their points trace from sample to
// sample; kCut when the deadline passes first. A body the distance map clears by a margin needs
// no test, and where it clears every body, the samples within that margin of travel are
// skipped: nothing there can collide.
MotionVerdict CheckMotion(const OccupancyGrid& grid, const ObstacleField* field,
                          const SwitchMotion& motion, Clock::time_point deadline) {
  const double step = 0.25 * grid.resolution();
  const int intervals = motion.Samples(step) + 1;
  std::vector<Points> previous = motion.Bodies(0.0);
  std::vector<Points> bodies;
  double slack = 0.0;  // least body slack at the last sample
  if (field != nullptr) {
    slack = std::numeric_limits<double>::infinity();
    for (const Points& body : previous) slack = std::min(slack, BodySlack(*field, body));
  }
  for (int k = 0, checks = 0; k < intervals;) {
    if (++checks % 64 == 0 && Clock::now() > deadline) return MotionVerdict::kCut;
    // Intervals covered by the clear region around the last sample (each moves a point <= step).
    const int covered = slack > step ? static_cast<int>(std::min(slack / step - 1e-9, 1e9)) : 0;
    const int next = std::min(intervals, k + std::max(1, covered));
    motion.Bodies(static_cast<double>(next) / intervals, &bodies);
    slack = std::numeric_limits<double>::infinity();
    for (size_t m = 0; m < bodies.size(); ++m) {
      const double body_slack = field != nullptr ? BodySlack(*field, bodies[m]) : 0.0;
      slack = std::min(slack, body_slack);
      if (next < intervals && body_slack == 0.0 && BodyCollides(grid, Pose2(), bodies[m])) {
        return MotionVerdict::kCollides;  // the end configuration is checked on its own
      }
      // A chord ends within `step` of its sample: cleared by either sample's margin. With the
      // bodies at both samples the chords bound the strip swept in between (narrower than a
      // cell), up to the arc's bulge beyond its chord, below a thousandth of a cell here.
      if (covered >= next - k || body_slack > step) continue;
      for (size_t j = 0; j < bodies[m].size(); ++j) {
        if (SegmentCollides(grid, previous[m][j], bodies[m][j])) return MotionVerdict::kCollides;
      }
    }
    std::swap(previous, bodies);
    k = next;
  }
  return MotionVerdict::kFree;
}

bool ConfigurationCollides(const OccupancyGrid& grid, const ObstacleField* field,
                           const Manipulator& arm, std::span<const int> config, const Pose2& base) {
  const std::vector<Pose2> frames = arm.ForwardKinematics(config, base);
  for (int i = 0; i < arm.num_modules(); ++i) {
    const Pose2& proximal = i == 0 ? base : frames[static_cast<size_t>(i - 1)];
    const int state = config[static_cast<size_t>(i)];
    const bool collides = field != nullptr
                              ? field->BodyCollides(i, state, proximal)
                              : BodyCollides(grid, proximal, StateOf(arm, i, state).body);
    if (collides) return true;
  }
  return false;
}

// The depth-first search over the sets of switched modules.
class Planner {
 public:
  Planner(const OccupancyGrid& grid, const ObstacleField* field, const Manipulator& arm,
          std::span<const int> from, std::span<const int> to, const Pose2& base,
          const TransitionOptions& options)
      : grid_(grid),
        field_(field),
        arm_(arm),
        to_(to.begin(), to.end()),
        base_(base),
        max_motions_(options.max_motions),
        deadline_(options.time_budget.count() > 0 ? Clock::now() + options.time_budget
                                                  : Clock::time_point::max()),
        config_(from.begin(), from.end()) {
    for (int i = arm.num_modules() - 1; i >= 0; --i) {
      if (from[static_cast<size_t>(i)] != to[static_cast<size_t>(i)]) differing_.push_back(i);
    }
    switched_.assign(differing_.size(), '0');
  }

  Transition Run() {
    Transition out;
    if (ConfigurationCollides(grid_, field_, arm_, config_, base_) ||
        ConfigurationCollides(grid_, field_, arm_, to_, base_)) {
      out.status = TransitionStatus::kNone;
      return out;
    }
    const bool found = Descend();
    out.motions_checked = motions_;
    out.status = found ? TransitionStatus::kSafe
                       : (cut_ ? TransitionStatus::kUndecided : TransitionStatus::kNone);
    if (found) out.switches = order_;
    return out;
  }

 private:
  bool OutOfBudget() const {
    return (max_motions_ > 0 && motions_ >= max_motions_) || Clock::now() > deadline_;
  }

  // Whether switching differing_[index] next is safe: its end configuration and its motion.
  bool SafeNext(size_t index) {
    const int module = differing_[index];
    const int state = to_[static_cast<size_t>(module)];
    std::vector<int> next = config_;
    next[static_cast<size_t>(module)] = state;
    if (ConfigurationCollides(grid_, field_, arm_, next, base_)) return false;
    ++motions_;
    const MotionVerdict verdict =
        CheckMotion(grid_, field_, SwitchMotion(arm_, config_, module, state, base_), deadline_);
    cut_ = cut_ || verdict == MotionVerdict::kCut;
    return verdict == MotionVerdict::kFree;
  }

  bool Descend() {
    if (order_.size() == differing_.size()) return true;
    if (dead_.count(switched_) != 0) return false;
    for (size_t index = 0; index < differing_.size(); ++index) {
      if (switched_[index] == '1') continue;
      if (OutOfBudget()) {
        cut_ = true;
        return false;
      }
      if (!SafeNext(index)) {
        if (cut_) return false;
        continue;
      }
      const size_t module = static_cast<size_t>(differing_[index]);
      order_.push_back({differing_[index], config_[module], to_[module]});
      config_[module] = to_[module];
      switched_[index] = '1';
      if (Descend()) return true;
      switched_[index] = '0';
      config_[module] = order_.back().from_state;
      order_.pop_back();
      if (cut_) return false;
    }
    dead_.insert(switched_);
    return false;
  }

  const OccupancyGrid& grid_;
  const ObstacleField* field_;  // nullptr: the grid alone
  const Manipulator& arm_;
  const std::vector<int> to_;
  const Pose2 base_;
  const int64_t max_motions_;
  const Clock::time_point deadline_;
  std::vector<int> config_;
  std::vector<int> differing_;  // modules to switch, tip first
  std::string switched_;        // '1' where differing_[i] is switched; the memo's key
  std::unordered_set<std::string> dead_;
  std::vector<Switch> order_;
  int64_t motions_ = 0;
  bool cut_ = false;
};

}  // namespace

Transition PlanTransition(const OccupancyGrid& grid, const Manipulator& manipulator,
                          std::span<const int> from, std::span<const int> to, const Pose2& base,
                          const TransitionOptions& options) {
  if (!manipulator.ValidStates(from) || !manipulator.ValidStates(to)) {
    throw std::invalid_argument("transition: a configuration is not valid for the manipulator");
  }
  return Planner(grid, nullptr, manipulator, from, to, base, options).Run();
}

Transition PlanTransition(const ObstacleField* field, const Manipulator& manipulator,
                          std::span<const int> from, std::span<const int> to, const Pose2& base,
                          const TransitionOptions& options) {
  // Nothing in it, free outside: the planner's free-space case without a special path.
  static const OccupancyGrid kFreeSpace(Eigen::Vector2d::Zero(), 1.0, 1, 1, {0}, false);
  if (field == nullptr) return PlanTransition(kFreeSpace, manipulator, from, to, base, options);
  if (!manipulator.ValidStates(from) || !manipulator.ValidStates(to) ||
      field->num_modules() != manipulator.num_modules()) {
    throw std::invalid_argument(
        "transition: a configuration or the field is not valid for the manipulator");
  }
  return Planner(field->grid(), field, manipulator, from, to, base, options).Run();
}

int SwitchMotionSamples(const Manipulator& manipulator, std::span<const int> config, int module,
                        int to_state, double resolution) {
  const Pose2 base = manipulator.base();
  return SwitchMotion(manipulator, config, module, to_state, base).Samples(0.25 * resolution);
}

std::vector<std::vector<Eigen::Vector2d>> SwitchMotionBodies(const Manipulator& manipulator,
                                                             std::span<const int> config,
                                                             int module, int to_state,
                                                             const Pose2& base, double t) {
  return SwitchMotion(manipulator, config, module, to_state, base).Bodies(t);
}

bool SwitchMotionCollides(const OccupancyGrid& grid, const Manipulator& manipulator,
                          std::span<const int> config, int module, int to_state,
                          const Pose2& base) {
  const SwitchMotion motion(manipulator, config, module, to_state, base);
  return CheckMotion(grid, nullptr, motion, Clock::time_point::max()) != MotionVerdict::kFree;
}

std::string_view TransitionStatusName(TransitionStatus status) {
  switch (status) {
    case TransitionStatus::kSafe:
      return "SAFE";
    case TransitionStatus::kNone:
      return "NONE";
    case TransitionStatus::kUndecided:
      return "UNDECIDED";
  }
  return "?";
}

}  // namespace densik
